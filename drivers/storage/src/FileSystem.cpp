#include <cerrno>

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

SysResult<AtomicWrite> writeFileAtomically(FileSystem& fs, const std::string& folder,
                                           const std::string& name, const std::string& tempName,
                                           std::span<const std::uint8_t> bytes) {
    const std::string temp = joinPath(folder, tempName);
    const std::string target = joinPath(folder, name);
    auto opened = fs.openForWrite(temp);
    if (!opened) {
        return tl::unexpected(opened.error());
    }
    const int fd = *opened;
    auto abandon = [&](int err, bool open) -> SysResult<AtomicWrite> {
        if (open) {
            (void)fs.close(fd);
        }
        (void)fs.unlink(temp);
        return tl::unexpected(err);
    };
    std::size_t done = 0;
    while (done < bytes.size()) {
        auto n = fs.write(fd, bytes.subspan(done));
        if (!n) {
            if (n.error() == EINTR) {
                continue;
            }
            return abandon(n.error(), true);
        }
        if (*n == 0) {
            return abandon(EIO, true);
        }
        done += *n;
    }
    if (auto s = fs.fsync(fd); !s) {
        return abandon(s.error(), true);
    }
    if (auto s = fs.close(fd); !s) {
        return abandon(s.error(), false);
    }
    if (auto s = fs.rename(temp, target); !s) {
        return abandon(s.error(), false);
    }
    // The new name is in place; only its durability is left. Failing here must not unlink
    // anything: `target` already holds the new, complete bytes.
    AtomicWrite out;
    if (auto s = fs.fsyncDirectory(folder); !s) {
        out.folderSyncError = s.error();
    }
    return out;
}

}  // namespace puppet::drivers
