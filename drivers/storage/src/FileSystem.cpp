#include <cerrno>
#include <utility>

#include <puppet/drivers/FileSystem.hpp>

namespace puppet::drivers {

std::string joinPath(const std::string& folder, const std::string& name) {
    if (folder.empty()) {
        return name;
    }
    if (folder.back() == '/') {
        return folder + name;
    }
    return folder + "/" + name;
}

namespace {

// The temporary file of one atomic write: closed if still open and removed unless the write got
// as far as renaming it into place.
class TempFile {
public:
    TempFile(FileSystem& fs, std::string path, int fd) : fs_(fs), path_(std::move(path)), fd_(fd) {}
    TempFile(const TempFile&) = delete;
    TempFile& operator=(const TempFile&) = delete;
    ~TempFile() {
        if (fd_ >= 0) {
            (void)fs_.close(fd_);
        }
        if (!renamed_) {
            (void)fs_.unlink(path_);
        }
    }
    int fd() const { return fd_; }
    // close() gives the fd up whatever it returns (POSIX leaves it unspecified; Linux frees it).
    SysStatus close() { return fs_.close(std::exchange(fd_, -1)); }
    void renamed() { renamed_ = true; }

private:
    FileSystem& fs_;
    std::string path_;
    int fd_;
    bool renamed_ = false;
};

}  // namespace

SysResult<AtomicWrite> writeFileAtomically(FileSystem& fs, const std::string& folder,
                                           const std::string& name, const std::string& tempName,
                                           std::span<const std::uint8_t> bytes) {
    const std::string temp = joinPath(folder, tempName);
    const std::string target = joinPath(folder, name);
    auto opened = fs.openForWrite(temp);
    if (!opened) {
        return tl::unexpected(opened.error());
    }
    TempFile file(fs, temp, *opened);
    std::size_t done = 0;
    while (done < bytes.size()) {
        auto n = fs.write(file.fd(), bytes.subspan(done));
        if (!n) {
            if (n.error() == EINTR) {
                continue;
            }
            return tl::unexpected(n.error());
        }
        if (*n == 0) {
            return tl::unexpected(EIO);
        }
        done += *n;
    }
    if (auto s = fs.fsync(file.fd()); !s) {
        return tl::unexpected(s.error());
    }
    if (auto s = file.close(); !s) {
        return tl::unexpected(s.error());
    }
    if (auto s = fs.rename(temp, target); !s) {
        return tl::unexpected(s.error());
    }
    file.renamed();
    // The new name is in place; only its durability is left. Failing here must not unlink
    // anything: `target` already holds the new, complete bytes.
    AtomicWrite out;
    if (auto s = fs.fsyncDirectory(folder); !s) {
        out.folderSyncError = s.error();
    }
    return out;
}

}  // namespace puppet::drivers
