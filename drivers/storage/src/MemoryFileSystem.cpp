#include <algorithm>
#include <cerrno>

#include <puppet/drivers/MemoryFileSystem.hpp>

namespace puppet::drivers {

MemoryFileSystem::MemoryFileSystem() {
    inodes_[0].directory = true;
    names_["/"] = 0;
    durableNames_["/"] = 0;
}

std::string MemoryFileSystem::parentOf(const std::string& path) {
    const auto slash = path.find_last_of('/');
    if (slash == std::string::npos || slash == 0) {
        return "/";
    }
    return path.substr(0, slash);
}

bool MemoryFileSystem::folderExists(const std::string& path) const {
    const auto it = names_.find(path);
    return it != names_.end() && inodes_.at(it->second).directory;
}

SysStatus MemoryFileSystem::enter(Call call) {
    if (powerCut()) {
        return tl::unexpected(EIO);
    }
    ++calls_;
    if (const auto it = failures_.find(call); it != failures_.end()) {
        const int err = it->second;
        failures_.erase(it);
        return tl::unexpected(err);
    }
    return {};
}

SysResult<int> MemoryFileSystem::openForWrite(const std::string& path) {
    if (auto s = enter(Call::OpenForWrite); !s) {
        return tl::unexpected(s.error());
    }
    if (!folderExists(parentOf(path))) {
        return tl::unexpected(ENOENT);
    }
    int inode = 0;
    if (const auto it = names_.find(path); it != names_.end()) {
        inode = it->second;
        Inode& node = inodes_.at(inode);
        if (node.directory) {
            return tl::unexpected(EISDIR);
        }
        node.data.clear();
        node.dirty = true;
    } else {
        inode = nextInode_++;
        inodes_[inode] = Inode{};
        inodes_[inode].dirty = true;
        names_[path] = inode;
    }
    const int fd = nextFd_++;
    fds_[fd] = inode;
    return fd;
}

SysResult<std::size_t> MemoryFileSystem::write(int fd, std::span<const std::uint8_t> bytes) {
    if (auto s = enter(Call::Write); !s) {
        return tl::unexpected(s.error());
    }
    const auto it = fds_.find(fd);
    if (it == fds_.end()) {
        return tl::unexpected(EBADF);
    }
    std::size_t n = bytes.size();
    if (capacity_) {
        const std::uint64_t used = usedBytes();
        const std::uint64_t room = used >= *capacity_ ? 0 : *capacity_ - used;
        if (room == 0 && n > 0) {
            return tl::unexpected(ENOSPC);
        }
        n = static_cast<std::size_t>(std::min<std::uint64_t>(n, room));
    }
    Inode& node = inodes_.at(it->second);
    node.data.insert(node.data.end(), bytes.begin(),
                     bytes.begin() + static_cast<std::ptrdiff_t>(n));
    node.dirty = true;
    return n;
}

SysStatus MemoryFileSystem::fsync(int fd) {
    if (auto s = enter(Call::Fsync); !s) {
        return s;
    }
    const auto it = fds_.find(fd);
    if (it == fds_.end()) {
        return tl::unexpected(EBADF);
    }
    Inode& node = inodes_.at(it->second);
    node.durable = node.data;
    node.dirty = false;
    return {};
}

SysStatus MemoryFileSystem::close(int fd) {
    if (auto s = enter(Call::Close); !s) {
        return s;
    }
    if (fds_.erase(fd) == 0) {
        return tl::unexpected(EBADF);
    }
    return {};
}

SysStatus MemoryFileSystem::rename(const std::string& from, const std::string& to) {
    if (auto s = enter(Call::Rename); !s) {
        return s;
    }
    const auto it = names_.find(from);
    if (it == names_.end()) {
        return tl::unexpected(ENOENT);
    }
    if (!folderExists(parentOf(to))) {
        return tl::unexpected(ENOENT);
    }
    if (inodes_.at(it->second).directory) {
        return tl::unexpected(EINVAL);  // folder renames are not modelled
    }
    if (const auto dst = names_.find(to);
        dst != names_.end() && inodes_.at(dst->second).directory) {
        return tl::unexpected(EISDIR);
    }
    const int inode = it->second;
    names_.erase(it);
    names_[to] = inode;
    return {};
}

SysStatus MemoryFileSystem::unlink(const std::string& path) {
    if (auto s = enter(Call::Unlink); !s) {
        return s;
    }
    const auto it = names_.find(path);
    if (it == names_.end()) {
        return tl::unexpected(ENOENT);
    }
    if (inodes_.at(it->second).directory) {
        return tl::unexpected(EISDIR);
    }
    names_.erase(it);
    return {};
}

SysStatus MemoryFileSystem::makeDirectory(const std::string& path) {
    if (auto s = enter(Call::MakeDirectory); !s) {
        return s;
    }
    if (names_.count(path) != 0) {
        return tl::unexpected(EEXIST);
    }
    if (!folderExists(parentOf(path))) {
        return tl::unexpected(ENOENT);
    }
    const int inode = nextInode_++;
    inodes_[inode].directory = true;
    names_[path] = inode;
    return {};
}

SysStatus MemoryFileSystem::fsyncDirectory(const std::string& path) {
    if (auto s = enter(Call::FsyncDirectory); !s) {
        return s;
    }
    if (!folderExists(path)) {
        return tl::unexpected(names_.count(path) ? ENOTDIR : ENOENT);
    }
    std::erase_if(durableNames_,
                  [&](const auto& kv) { return kv.first != "/" && parentOf(kv.first) == path; });
    for (const auto& [name, inode] : names_) {
        if (name != "/" && parentOf(name) == path) {
            durableNames_[name] = inode;
        }
    }
    return {};
}

SysResult<std::vector<std::uint8_t>> MemoryFileSystem::readFile(const std::string& path,
                                                                std::uint64_t maxBytes) {
    if (auto s = enter(Call::ReadFile); !s) {
        return tl::unexpected(s.error());
    }
    const auto it = names_.find(path);
    if (it == names_.end()) {
        return tl::unexpected(ENOENT);
    }
    const Inode& node = inodes_.at(it->second);
    if (node.directory) {
        return tl::unexpected(EISDIR);
    }
    if (node.data.size() > maxBytes) {
        return tl::unexpected(EFBIG);
    }
    return node.data;
}

SysResult<std::vector<DirEntry>> MemoryFileSystem::listDirectory(const std::string& path) {
    if (auto s = enter(Call::ListDirectory); !s) {
        return tl::unexpected(s.error());
    }
    if (!folderExists(path)) {
        return tl::unexpected(names_.count(path) ? ENOTDIR : ENOENT);
    }
    std::vector<DirEntry> out;
    for (const auto& [name, inode] : names_) {
        if (name != "/" && parentOf(name) == path) {
            const Inode& node = inodes_.at(inode);
            const auto slash = name.find_last_of('/');
            out.push_back(DirEntry{name.substr(slash + 1), node.directory,
                                   node.directory ? 0 : node.data.size()});
        }
    }
    std::sort(out.begin(), out.end(),
              [](const DirEntry& a, const DirEntry& b) { return a.name < b.name; });
    return out;
}

void MemoryFileSystem::powerCycle(CrashModel model) {
    if (model == CrashModel::SyncedOnly) {
        names_ = durableNames_;
        // An entry whose folder's own entry did not survive is unreachable.
        bool changed = true;
        while (changed) {
            changed = false;
            for (auto it = names_.begin(); it != names_.end();) {
                if (it->first != "/" && !folderExists(parentOf(it->first))) {
                    it = names_.erase(it);
                    changed = true;
                } else {
                    ++it;
                }
            }
        }
    }
    for (auto& [id, node] : inodes_) {
        if (node.directory) {
            continue;
        }
        switch (model) {
            case CrashModel::SyncedOnly:
            case CrashModel::NamespaceKept:
                node.data = node.durable;
                break;
            case CrashModel::TornData:
                if (node.dirty) {
                    node.data.resize(node.data.size() / 2);
                }
                break;
            case CrashModel::Everything:
                break;
        }
        node.durable = node.data;
        node.dirty = false;
    }
    durableNames_ = names_;
    fds_.clear();
    cutAt_.reset();
    failures_.clear();
}

std::uint64_t MemoryFileSystem::usedBytes() const {
    std::set<int> live;
    for (const auto& [name, inode] : names_) {
        live.insert(inode);
    }
    for (const auto& [fd, inode] : fds_) {
        live.insert(inode);
    }
    std::uint64_t total = 0;
    for (const int inode : live) {
        total += inodes_.at(inode).data.size();
    }
    return total;
}

std::optional<std::vector<std::uint8_t>> MemoryFileSystem::contents(const std::string& path) const {
    const auto it = names_.find(path);
    if (it == names_.end() || inodes_.at(it->second).directory) {
        return std::nullopt;
    }
    return inodes_.at(it->second).data;
}

void MemoryFileSystem::setContents(const std::string& path, std::vector<std::uint8_t> bytes) {
    int inode = 0;
    if (const auto it = names_.find(path); it != names_.end()) {
        inode = it->second;
    } else {
        inode = nextInode_++;
        names_[path] = inode;
    }
    durableNames_[path] = inode;
    Inode& node = inodes_[inode];
    node.data = std::move(bytes);
    node.durable = node.data;
    node.dirty = false;
}

bool MemoryFileSystem::exists(const std::string& path) const {
    return names_.count(path) != 0;
}

}  // namespace puppet::drivers
