#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string_view>
#include <utility>

#include <puppet/base/BinaryIO.hpp>
#include <puppet/base/Log.hpp>
#include <puppet/drivers/Gallery.hpp>
#include <puppet/drivers/MemoryFileSystem.hpp>

namespace puppet::drivers {

namespace {

constexpr std::string_view kComponent = "gallery";
constexpr std::string_view kMagic = "PPGALLRY";
constexpr std::uint32_t kVersion = 1;
constexpr std::string_view kQuarantine = "quarantine";
constexpr std::string_view kTempPrefix = ".tmp-";
constexpr std::size_t kMaxNameBytes = 256;
constexpr std::uint64_t kMaxRigBytes = 256ull << 20;
constexpr std::uint64_t kMaxThumbnailBytes = 16ull << 20;
constexpr std::array<std::uint8_t, 8> kPngSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

std::string sysText(int err) {
    char buf[128];
    const char* text = ::strerror_r(err, buf, sizeof buf);
    return text ? std::string(text) : "errno " + std::to_string(err);
}

bool isPng(std::span<const std::uint8_t> bytes) {
    return bytes.size() >= kPngSignature.size() &&
           std::equal(kPngSignature.begin(), kPngSignature.end(), bytes.begin());
}

// "entry-0000000042.ppg" -> 42.
std::optional<EntryId> parseFileName(std::string_view name) {
    constexpr std::string_view prefix = "entry-";
    constexpr std::string_view suffix = ".ppg";
    if (name.size() != prefix.size() + 10 + suffix.size() || !name.starts_with(prefix) ||
        !name.ends_with(suffix)) {
        return std::nullopt;
    }
    EntryId id = 0;
    for (const char c : name.substr(prefix.size(), 10)) {
        if (c < '0' || c > '9') {
            return std::nullopt;
        }
        id = id * 10 + static_cast<EntryId>(c - '0');
    }
    return id == 0 ? std::nullopt : std::optional<EntryId>(id);
}

}  // namespace

std::string Gallery::fileName(EntryId id) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "entry-%010llu.ppg", static_cast<unsigned long long>(id));
    return buf;
}

std::vector<std::uint8_t> Gallery::encode(const GalleryEntry& entry) {
    bin::Writer w;
    w.putString(entry.name);
    w.put<std::int64_t>(entry.createdUnixMs);
    w.putBytes(entry.rig);
    w.putBytes(entry.thumbnail);
    return bin::seal(kMagic, kVersion, w.bytes());
}

Result<GalleryEntry> Gallery::decode(std::span<const std::uint8_t> file) {
    auto opened = bin::open(file, kMagic, kVersion);
    if (!opened) {
        return tl::unexpected(opened.error());
    }
    bin::Reader r(opened->payload);
    GalleryEntry e;
    if (auto s = r.getString(e.name, kMaxNameBytes); !s) {
        return tl::unexpected(s.error());
    }
    if (auto s = r.get(e.createdUnixMs); !s) {
        return tl::unexpected(s.error());
    }
    if (auto s = r.getArray(e.rig, kMaxRigBytes); !s) {
        return tl::unexpected(s.error());
    }
    if (auto s = r.getArray(e.thumbnail, kMaxThumbnailBytes); !s) {
        return tl::unexpected(s.error());
    }
    if (!r.atEnd()) {
        return fail(Errc::ParseError,
                    std::to_string(r.remaining()) + " unexpected bytes after the thumbnail");
    }
    if (e.rig.empty()) {
        return fail(Errc::Corrupt, "the entry has an empty rig");
    }
    if (!isPng(e.thumbnail)) {
        return fail(Errc::Corrupt, "the thumbnail is not a PNG");
    }
    return e;
}

Result<std::unique_ptr<Gallery>> Gallery::open(FileSystem& fs, GalleryConfig config) {
    if (config.root.empty()) {
        return fail(Errc::InvalidArgument, "the gallery folder is not set");
    }
    if (config.maxEntries == 0) {
        return fail(Errc::InvalidArgument, "the gallery must hold at least one entry");
    }
    std::unique_ptr<Gallery> g(new Gallery(fs, std::move(config)));
    if (auto s = g->scan(); !s) {
        return tl::unexpected(s.error());
    }
    g->counted();
    return g;
}

Status Gallery::scan() {
    const std::string& root = config_.root;
    if (auto s = fs_->makeDirectory(root); s) {
        // A new folder's own entry lives in its parent, which must be synced too, or a power
        // cut loses the folder with everything saved in it.
        const auto slash = root.find_last_of('/', root.size() > 1 ? root.size() - 2 : 0);
        const std::string parent = slash == std::string::npos ? "."
                                   : slash == 0               ? "/"
                                                              : root.substr(0, slash);
        if (auto synced = fs_->fsyncDirectory(parent); !synced) {
            return fail(Errc::IoError, "created the gallery folder " + root + " but cannot sync " +
                                           parent + ": " + sysText(synced.error()));
        }
    } else if (s.error() != EEXIST) {
        return fail(Errc::IoError,
                    "cannot create the gallery folder " + root + ": " + sysText(s.error()));
    }
    auto listed = fs_->listDirectory(root);
    if (!listed) {
        return fail(Errc::IoError,
                    "cannot list the gallery folder " + root + ": " + sysText(listed.error()));
    }
    bool removedTemp = false;
    for (const DirEntry& d : *listed) {
        if (d.isDirectory) {
            continue;
        }
        if (std::string_view(d.name).starts_with(kTempPrefix)) {
            // An interrupted save: its entry was never renamed into place.
            if (auto s = fs_->unlink(path(d.name)); s) {
                removedTemp = true;
                log::info(kComponent, "removed " + d.name + " left by an interrupted save");
            }
            continue;
        }
        const auto id = parseFileName(d.name);
        if (!id) {
            continue;  // not ours
        }
        nextId_ = std::max(nextId_, *id + 1);
        auto bytes = fs_->readFile(path(d.name), config_.maxEntryBytes);
        if (!bytes) {
            if (bytes.error() == EFBIG) {
                quarantine(d.name, "larger than the limit of " +
                                       std::to_string(config_.maxEntryBytes) + " bytes");
            } else {
                problems_.push_back(
                    GalleryProblem{d.name, "cannot be read: " + sysText(bytes.error()), false});
                log::warning(kComponent, d.name + " cannot be read: " + sysText(bytes.error()));
            }
            continue;
        }
        auto entry = decode(*bytes);
        if (!entry && entry.error().code == Errc::Unsupported) {
            keepUnread(d.name, entry.error().message);
            continue;
        }
        if (!entry) {
            quarantine(d.name, entry.error().message);
            continue;
        }
        items_.push_back(GalleryItem{*id, entry->name, entry->createdUnixMs, bytes->size()});
    }
    if (removedTemp) {
        (void)fs_->fsyncDirectory(root);
    }
    std::sort(items_.begin(), items_.end(),
              [](const GalleryItem& a, const GalleryItem& b) { return a.id > b.id; });
    enforceBounds(0);
    return {};
}

std::vector<GalleryItem> Gallery::items() const {
    const std::lock_guard lock(mutex_);
    return items_;
}

std::vector<GalleryProblem> Gallery::problems() const {
    const std::lock_guard lock(mutex_);
    return problems_;
}

std::uint64_t Gallery::totalBytes() const {
    const std::lock_guard lock(mutex_);
    return bytes();
}

std::uint64_t Gallery::bytes() const {
    std::uint64_t total = 0;
    for (const auto& item : items_) {
        total += item.fileBytes;
    }
    return total;
}

Status Gallery::validate(const GalleryEntry& entry) const {
    if (entry.name.size() > kMaxNameBytes) {
        return fail(Errc::InvalidArgument, "the name has " + std::to_string(entry.name.size()) +
                                               " bytes; at most " + std::to_string(kMaxNameBytes) +
                                               " are kept");
    }
    if (entry.rig.empty()) {
        return fail(Errc::InvalidArgument, "the rig is empty");
    }
    if (!isPng(entry.thumbnail)) {
        return fail(Errc::InvalidArgument, "the thumbnail is not a PNG (no PNG signature)");
    }
    if (entry.thumbnail.size() > kMaxThumbnailBytes) {
        return fail(Errc::TooLarge,
                    "the thumbnail has " + std::to_string(entry.thumbnail.size()) + " bytes");
    }
    return {};
}

Status Gallery::writeEntry(EntryId id, const std::vector<std::uint8_t>& bytes, const char* what) {
    if (bytes.size() > config_.maxEntryBytes) {
        return fail(Errc::TooLarge, std::string(what) + " has " + std::to_string(bytes.size()) +
                                        " bytes, above the gallery's limit of " +
                                        std::to_string(config_.maxEntryBytes));
    }
    const std::string name = fileName(id);
    const std::string temp = std::string(kTempPrefix) + std::to_string(++tempSerial_) + "-" + name;
    auto written = writeFileAtomically(*fs_, config_.root, name, temp, bytes);
    if (!written) {
        const std::string kept = std::to_string(items_.size()) + " saved entries are untouched";
        if (written.error() == ENOSPC || written.error() == EDQUOT) {  // no room, or no quota
            log::warning(kComponent, "disk full while writing " + name);
            return fail(Errc::IoError,
                        "the disk is full: " + std::string(what) + " was not saved (" + kept + ")");
        }
        return fail(Errc::IoError, "cannot write " + std::string(what) + " to " + config_.root +
                                       ": " + sysText(written.error()) + " (" + kept + ")");
    }
    if (written->folderSyncError != 0) {
        log::warning(kComponent, "saved " + name + " but the folder's fsync failed (" +
                                     sysText(written->folderSyncError) +
                                     "): a power cut now could lose it");
    }
    return {};
}

Result<EntryId> Gallery::save(const GalleryEntry& entry) {
    const std::lock_guard lock(mutex_);
    const Recount recount{this};
    if (auto s = validate(entry); !s) {
        return tl::unexpected(s.error());
    }
    const auto bytes = encode(entry);
    const EntryId id = nextId_;
    if (auto s = writeEntry(id, bytes, "the new character"); !s) {
        return tl::unexpected(s.error());
    }
    ++nextId_;
    items_.insert(items_.begin(), GalleryItem{id, entry.name, entry.createdUnixMs, bytes.size()});
    enforceBounds(id);
    return id;
}

Status Gallery::replace(EntryId id, const GalleryEntry& entry) {
    const std::lock_guard lock(mutex_);
    const Recount recount{this};
    const auto it = std::find_if(items_.begin(), items_.end(),
                                 [id](const GalleryItem& i) { return i.id == id; });
    if (it == items_.end()) {
        return fail(Errc::NotFound, "no gallery entry " + std::to_string(id));
    }
    if (auto s = validate(entry); !s) {
        return s;
    }
    const auto bytes = encode(entry);
    if (auto s = writeEntry(id, bytes, "the changed character"); !s) {
        return s;
    }
    *it = GalleryItem{id, entry.name, entry.createdUnixMs, bytes.size()};
    return {};
}

Status Gallery::remove(EntryId id) {
    const std::lock_guard lock(mutex_);
    const Recount recount{this};
    const auto it = std::find_if(items_.begin(), items_.end(),
                                 [id](const GalleryItem& i) { return i.id == id; });
    if (it == items_.end()) {
        return fail(Errc::NotFound, "no gallery entry " + std::to_string(id));
    }
    if (auto s = fs_->unlink(path(fileName(id))); !s && s.error() != ENOENT) {
        return fail(Errc::IoError, "cannot remove " + fileName(id) + ": " + sysText(s.error()));
    }
    items_.erase(it);
    (void)fs_->fsyncDirectory(config_.root);
    return {};
}

Result<GalleryEntry> Gallery::load(EntryId id) {
    const std::lock_guard lock(mutex_);
    const Recount recount{this};
    const auto it = std::find_if(items_.begin(), items_.end(),
                                 [id](const GalleryItem& i) { return i.id == id; });
    if (it == items_.end()) {
        return fail(Errc::NotFound, "no gallery entry " + std::to_string(id));
    }
    const std::string name = fileName(id);
    auto bytes = fs_->readFile(path(name), config_.maxEntryBytes);
    if (!bytes) {
        if (bytes.error() == ENOENT) {
            items_.erase(it);
            return fail(Errc::NotFound, name + " has disappeared from the gallery folder");
        }
        if (bytes.error() == EFBIG) {
            items_.erase(it);
            quarantine(name, "larger than the limit");
            return fail(Errc::Corrupt, name + " has grown beyond the limit; quarantined");
        }
        return fail(Errc::IoError, "cannot read " + name + ": " + sysText(bytes.error()));
    }
    auto entry = decode(*bytes);
    if (!entry && entry.error().code == Errc::Unsupported) {
        items_.erase(it);
        keepUnread(name, entry.error().message);
        return fail(Errc::Unsupported, name + ": " + entry.error().message + "; left in place");
    }
    if (!entry) {
        items_.erase(it);
        quarantine(name, entry.error().message);
        return fail(Errc::Corrupt, name + " is damaged (" + entry.error().message +
                                       "); it was moved to quarantine");
    }
    return entry;
}

void Gallery::keepUnread(const std::string& file, const std::string& reason) {
    // Not damaged: written by a newer firmware (a rollback). It stays where it is, untouched
    // and never counted against the bounds, for the newer firmware to show again.
    problems_.push_back(GalleryProblem{file, reason, false});
    unread_.push_back(file);
    log::warning(kComponent, file + " is from a newer firmware (" + reason + "); left in place");
}

std::size_t Gallery::removeUnread() {
    const std::lock_guard lock(mutex_);
    std::size_t removed = 0;
    for (const std::string& f : unread_) {
        if (auto s = fs_->unlink(path(f)); s || s.error() == ENOENT) {
            ++removed;
        } else {
            log::warning(kComponent, "cannot remove " + f + ": " + sysText(s.error()));
        }
    }
    unread_.clear();
    if (removed > 0) {
        (void)fs_->fsyncDirectory(config_.root);
    }
    return removed;
}

void Gallery::quarantine(const std::string& file, const std::string& reason) {
    const std::string folder = path(std::string(kQuarantine));
    if (auto s = fs_->makeDirectory(folder); !s && s.error() != EEXIST) {
        problems_.push_back(GalleryProblem{file, reason, false});
        log::error(kComponent, file + " is damaged (" + reason +
                                   ") and cannot be quarantined: " + sysText(s.error()));
        return;
    }
    std::string target = file;
    std::vector<DirEntry> present;
    if (auto listed = fs_->listDirectory(folder)) {
        present = std::move(*listed);
    }
    auto taken = [&](const std::string& n) {
        return std::any_of(present.begin(), present.end(),
                           [&](const DirEntry& d) { return d.name == n; });
    };
    for (int k = 1; taken(target); ++k) {
        target = file + "." + std::to_string(k);
    }
    if (auto s = fs_->rename(path(file), joinPath(folder, target)); !s) {
        problems_.push_back(GalleryProblem{file, reason, false});
        log::error(kComponent, file + " is damaged (" + reason +
                                   ") and cannot be quarantined: " + sysText(s.error()));
        return;
    }
    (void)fs_->fsyncDirectory(folder);
    (void)fs_->fsyncDirectory(config_.root);
    problems_.push_back(GalleryProblem{file, reason, true});
    log::warning(kComponent, file + " is damaged (" + reason + "); moved to " +
                                 std::string(kQuarantine) + "/" + target);
    present.push_back(DirEntry{target, false, 0});
    std::sort(present.begin(), present.end(),
              [](const DirEntry& a, const DirEntry& b) { return a.name < b.name; });
    std::size_t files = static_cast<std::size_t>(std::count_if(
        present.begin(), present.end(), [](const DirEntry& d) { return !d.isDirectory; }));
    for (const DirEntry& d : present) {
        if (files <= config_.maxQuarantined) {
            break;
        }
        if (!d.isDirectory && d.name != target && fs_->unlink(joinPath(folder, d.name))) {
            --files;
        }
    }
}

void Gallery::enforceBounds(EntryId keep) {
    bool removed = false;
    while (items_.size() > 1 &&
           (items_.size() > config_.maxEntries || bytes() > config_.maxTotalBytes)) {
        const GalleryItem oldest = items_.back();
        if (oldest.id == keep) {
            break;
        }
        if (auto s = fs_->unlink(path(fileName(oldest.id))); !s && s.error() != ENOENT) {
            log::warning(kComponent, "cannot remove the oldest entry " + fileName(oldest.id) +
                                         ": " + sysText(s.error()));
            break;
        }
        items_.pop_back();
        removed = true;
        // At open (keep 0) it is the bounds that changed, not a new save: staff should see it.
        log::write(keep == 0 ? log::Level::Warning : log::Level::Info, kComponent,
                   "removed the oldest entry " + fileName(oldest.id) + " (" + oldest.name +
                       ") to stay within the gallery's bounds (" +
                       std::to_string(config_.maxEntries) + " entries, " +
                       std::to_string(config_.maxTotalBytes) + " bytes)");
    }
    if (removed) {
        (void)fs_->fsyncDirectory(config_.root);
    }
}

OpenedGallery openGallery(const GalleryConfig& config) {
    OpenedGallery out;
    out.fs = makePosixFileSystem();
    auto g = Gallery::open(*out.fs, config);
    if (g) {
        out.gallery = std::move(*g);
        out.backend = "posix";
        return out;
    }
    out.failures.push_back("posix: " + g.error().message);
    log::warning(kComponent, "the gallery at " + config.root + " is unusable (" +
                                 g.error().message +
                                 "); keeping characters in memory until restart");
    out.fs = std::make_unique<MemoryFileSystem>();
    GalleryConfig memory = config;
    memory.root = "/gallery";
    auto m = Gallery::open(*out.fs, memory);
    if (m) {
        out.gallery = std::move(*m);
        out.backend = "memory";
    } else {
        out.failures.push_back("memory: " + m.error().message);
    }
    return out;
}

}  // namespace puppet::drivers
