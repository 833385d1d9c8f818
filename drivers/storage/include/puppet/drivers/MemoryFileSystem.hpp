#pragma once

// An in-memory FileSystem that models what survives a power cut, for tests and for a kiosk
// whose storage is unusable (nothing then survives a restart). Each file has its current bytes
// and its durable bytes (those at the last fsync); each folder has its current entries and its
// durable entries (those at the last fsync of the folder). A power cut keeps, per CrashModel:
//   SyncedOnly     durable entries, durable bytes (the least POSIX promises);
//   NamespaceKept  every rename/unlink/create, but only durable bytes (ext4 delayed allocation:
//                  the zero-length file after rename-without-fsync);
//   TornData       every namespace change, and files not fsynced since their last write keep
//                  their durable bytes plus half of what was written after (a torn write);
//   Everything     all current state (the cut came after the disk caught up).
// Faults on demand: cutPowerAfter(n) lets n more calls through and fails every later one with EIO
// (the machine is gone: nothing changes any more), setCapacity() gives ENOSPC with short writes,
// failNext() fails one call of one kind.

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <puppet/drivers/FileSystem.hpp>

namespace puppet::drivers {

class MemoryFileSystem final : public FileSystem {
public:
    enum class CrashModel { SyncedOnly, NamespaceKept, TornData, Everything };
    enum class Call {
        OpenForWrite,
        Write,
        Fsync,
        Close,
        Rename,
        Unlink,
        MakeDirectory,
        FsyncDirectory,
        ReadFile,
        ListDirectory
    };

    // The root folder "/" exists and is durable.
    MemoryFileSystem();

    SysResult<int> openForWrite(const std::string& path) override;
    SysResult<std::size_t> write(int fd, std::span<const std::uint8_t> bytes) override;
    SysStatus fsync(int fd) override;
    SysStatus close(int fd) override;
    SysStatus rename(const std::string& from, const std::string& to) override;
    SysStatus unlink(const std::string& path) override;
    SysStatus makeDirectory(const std::string& path) override;
    SysStatus fsyncDirectory(const std::string& path) override;
    SysResult<std::vector<std::uint8_t>> readFile(const std::string& path,
                                                  std::uint64_t maxBytes) override;
    SysResult<std::vector<DirEntry>> listDirectory(const std::string& path) override;

    // Every call so far (each is one syscall boundary).
    std::size_t calls() const { return calls_; }
    // Lets `n` more calls run; the ones after fail with EIO and change nothing.
    void cutPowerAfter(std::size_t n) { cutAt_ = calls_ + n; }
    bool powerCut() const { return cutAt_ && calls_ >= *cutAt_; }
    // The machine restarts: state reverts per `model`, open fds are gone, power is back.
    void powerCycle(CrashModel model);

    // Total bytes of file data the "disk" holds; writes beyond it are short, then ENOSPC.
    void setCapacity(std::optional<std::uint64_t> bytes) { capacity_ = bytes; }
    std::uint64_t usedBytes() const;
    // The next call of kind `call` fails with `err` (once).
    void failNext(Call call, int err) { failures_[call] = err; }

    // Direct access for tests (no call counted, no fault applied).
    std::optional<std::vector<std::uint8_t>> contents(const std::string& path) const;
    void setContents(const std::string& path, std::vector<std::uint8_t> bytes);  // durable
    bool exists(const std::string& path) const;

private:
    struct Inode {
        bool directory = false;
        std::vector<std::uint8_t> data;
        std::vector<std::uint8_t> durable;
        bool dirty = false;  // written since the last fsync
    };
    // path -> inode, for files and folders. "Durable" maps hold what the folders' last fsync
    // recorded, keyed by full path.
    using Names = std::map<std::string, int>;

    SysStatus enter(Call call);  // counts the call, applies power cut and one-shot failures
    static std::string parentOf(const std::string& path);
    bool folderExists(const std::string& path) const;

    std::map<int, Inode> inodes_;
    Names names_;
    Names durableNames_;
    std::map<int, int> fds_;  // fd -> inode
    int nextInode_ = 1;
    int nextFd_ = 100;
    std::size_t calls_ = 0;
    std::optional<std::size_t> cutAt_;
    std::optional<std::uint64_t> capacity_;
    std::map<Call, int> failures_;
};

}  // namespace puppet::drivers
