#pragma once

// The file-system calls the gallery makes, one virtual per system call, so a test can stop the
// world at any syscall boundary (a power cut) or run out of space. Failures carry errno (ENOSPC,
// EIO, ENOENT, ...) because the caller reacts to which one it is; the POSIX implementation maps
// each call to exactly one syscall sequence named in its comment.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <tl/expected.hpp>

namespace puppet::drivers {

// errno on failure.
template <class T>
using SysResult = tl::expected<T, int>;
using SysStatus = tl::expected<void, int>;

struct DirEntry {
    std::string name;
    bool isDirectory = false;
    std::uint64_t size = 0;  // bytes, files only
};

class FileSystem {
public:
    virtual ~FileSystem() = default;
    // open(O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644).
    virtual SysResult<int> openForWrite(const std::string& path) = 0;
    // write(): may write fewer bytes than asked (then the next call reports why, e.g. ENOSPC).
    virtual SysResult<std::size_t> write(int fd, std::span<const std::uint8_t> bytes) = 0;
    virtual SysStatus fsync(int fd) = 0;
    virtual SysStatus close(int fd) = 0;
    // rename(): atomic replacement of `to`.
    virtual SysStatus rename(const std::string& from, const std::string& to) = 0;
    virtual SysStatus unlink(const std::string& path) = 0;
    // mkdir(0755); EEXIST if it exists.
    virtual SysStatus makeDirectory(const std::string& path) = 0;
    // open(O_RDONLY | O_DIRECTORY) + fsync + close: makes the folder's entries durable.
    virtual SysStatus fsyncDirectory(const std::string& path) = 0;
    // open + fstat + read + close; EFBIG if the file is larger than maxBytes.
    virtual SysResult<std::vector<std::uint8_t>> readFile(const std::string& path,
                                                          std::uint64_t maxBytes) = 0;
    // opendir + readdir + fstatat, without "." and "..", sorted by name.
    virtual SysResult<std::vector<DirEntry>> listDirectory(const std::string& path) = 0;
};

// The real thing, over the process's file system.
std::unique_ptr<FileSystem> makePosixFileSystem();

// "a/b" from "a" and "b".
std::string joinPath(const std::string& folder, const std::string& name);

// How an atomic write ended when it did not fail.
struct AtomicWrite {
    // The folder's fsync failed after the rename: the new file is complete and in place, but a
    // power cut could still bring back the old one. errno of that failure, 0 when durable.
    int folderSyncError = 0;
};

// Writes `bytes` to folder/name durably and atomically: folder/tempName, write, fsync, close,
// rename over folder/name, fsync of the folder. On failure before the rename, the temporary file
// is removed (best effort) and folder/name is untouched.
SysResult<AtomicWrite> writeFileAtomically(FileSystem& fs, const std::string& folder,
                                           const std::string& name, const std::string& tempName,
                                           std::span<const std::uint8_t> bytes);

}  // namespace puppet::drivers
