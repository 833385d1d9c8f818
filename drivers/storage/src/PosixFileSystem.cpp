#include <algorithm>
#include <cerrno>
#include <dirent.h>
#include <fcntl.h>
#include <memory>
#include <sys/stat.h>
#include <unistd.h>

#include <puppet/drivers/FileSystem.hpp>

namespace puppet::drivers {

namespace {

class PosixFileSystem final : public FileSystem {
public:
    SysResult<int> openForWrite(const std::string& path) override {
        const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
        if (fd < 0) {
            return tl::unexpected(errno);
        }
        return fd;
    }

    SysResult<std::size_t> write(int fd, std::span<const std::uint8_t> bytes) override {
        for (;;) {
            const ssize_t n = ::write(fd, bytes.data(), bytes.size());
            if (n >= 0) {
                return static_cast<std::size_t>(n);
            }
            if (errno != EINTR) {
                return tl::unexpected(errno);
            }
        }
    }

    SysStatus fsync(int fd) override {
        if (::fsync(fd) != 0) {
            return tl::unexpected(errno);
        }
        return {};
    }

    SysStatus close(int fd) override {
        // Linux frees the fd even when close() fails: never retry.
        if (::close(fd) != 0 && errno != EINTR) {
            return tl::unexpected(errno);
        }
        return {};
    }

    SysStatus rename(const std::string& from, const std::string& to) override {
        if (::rename(from.c_str(), to.c_str()) != 0) {
            return tl::unexpected(errno);
        }
        return {};
    }

    SysStatus unlink(const std::string& path) override {
        if (::unlink(path.c_str()) != 0) {
            return tl::unexpected(errno);
        }
        return {};
    }

    SysStatus makeDirectory(const std::string& path) override {
        if (::mkdir(path.c_str(), 0755) != 0) {
            return tl::unexpected(errno);
        }
        return {};
    }

    SysStatus fsyncDirectory(const std::string& path) override {
        const int fd = ::open(path.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
        if (fd < 0) {
            return tl::unexpected(errno);
        }
        const int r = ::fsync(fd);
        const int err = errno;
        ::close(fd);
        if (r != 0) {
            return tl::unexpected(err);
        }
        return {};
    }

    SysResult<std::vector<std::uint8_t>> readFile(const std::string& path,
                                                  std::uint64_t maxBytes) override {
        const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
        if (fd < 0) {
            return tl::unexpected(errno);
        }
        auto fail = [fd](int err) -> SysResult<std::vector<std::uint8_t>> {
            ::close(fd);
            return tl::unexpected(err);
        };
        struct stat st {};
        if (::fstat(fd, &st) != 0) {
            return fail(errno);
        }
        if (st.st_size < 0 || static_cast<std::uint64_t>(st.st_size) > maxBytes) {
            return fail(EFBIG);
        }
        std::vector<std::uint8_t> out(static_cast<std::size_t>(st.st_size));
        std::size_t done = 0;
        while (done < out.size()) {
            const ssize_t n = ::read(fd, out.data() + done, out.size() - done);
            if (n < 0) {
                if (errno == EINTR) {
                    continue;
                }
                return fail(errno);
            }
            if (n == 0) {
                break;  // shrank while we read: return what is there
            }
            done += static_cast<std::size_t>(n);
        }
        out.resize(done);
        ::close(fd);
        return out;
    }

    SysResult<std::vector<DirEntry>> listDirectory(const std::string& path) override {
        DIR* dir = ::opendir(path.c_str());
        if (!dir) {
            return tl::unexpected(errno);
        }
        std::unique_ptr<DIR, int (*)(DIR*)> guard(dir, &::closedir);
        std::vector<DirEntry> out;
        for (;;) {
            // errno is cleared before each readdir: a skipped entry's failed fstatat must not
            // turn the end of the folder into an error.
            errno = 0;
            const dirent* e = ::readdir(dir);
            if (e == nullptr) {
                if (errno != 0) {
                    return tl::unexpected(errno);
                }
                break;
            }
            const std::string name = e->d_name;
            if (name == "." || name == "..") {
                continue;
            }
            struct stat st {};
            if (::fstatat(::dirfd(dir), e->d_name, &st, AT_SYMLINK_NOFOLLOW) != 0) {
                continue;  // vanished meanwhile
            }
            out.push_back(
                DirEntry{name, S_ISDIR(st.st_mode),
                         S_ISREG(st.st_mode) ? static_cast<std::uint64_t>(st.st_size) : 0});
        }
        std::sort(out.begin(), out.end(),
                  [](const DirEntry& a, const DirEntry& b) { return a.name < b.name; });
        return out;
    }
};

}  // namespace

std::unique_ptr<FileSystem> makePosixFileSystem() {
    return std::make_unique<PosixFileSystem>();
}

}  // namespace puppet::drivers
