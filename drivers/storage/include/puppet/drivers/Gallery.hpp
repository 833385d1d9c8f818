#pragma once

// The gallery of recent characters. One entry is one file, so it is replaced atomically as a
// whole: <root>/entry-<sequence>.ppg, a puppet::bin container (magic "PPGALLRY", version 1,
// crc32 over the payload) holding
//   string name | i64 created (Unix ms) | bytes rig (the rig serializer's blob, opaque here) |
//   bytes thumbnail (PNG)
// Age is the sequence number in the file name (a kiosk without an RTC may have a wrong wall
// clock); the gallery keeps at most maxEntries / maxTotalBytes and removes the oldest first.
// Writes go through writeFileAtomically(); leftover temporary files (".tmp-*") from a power cut
// are removed on open; an entry whose checksum or layout is wrong is moved to
// <root>/quarantine/ and reported in problems(), never shown. A full disk (ENOSPC) fails the
// save and leaves every saved entry as it was.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include <puppet/base/Result.hpp>
#include <puppet/drivers/FileSystem.hpp>

namespace puppet::drivers {

struct GalleryConfig {
    std::string root = "/var/lib/paper-puppet/gallery";  // created if missing (parent must exist)
    std::size_t maxEntries = 48;
    std::uint64_t maxTotalBytes = 512ull << 20;
    std::uint64_t maxEntryBytes = 64ull << 20;  // larger files are refused on save and on load
    std::size_t maxQuarantined = 16;            // older quarantined files are deleted
};

struct GalleryEntry {
    std::string name;  // the child's name for the character, at most 256 bytes of UTF-8
    std::int64_t createdUnixMs = 0;
    std::vector<std::uint8_t> rig;        // the rig file, opaque
    std::vector<std::uint8_t> thumbnail;  // a PNG
};

using EntryId = std::uint64_t;  // the sequence number; larger is newer

struct GalleryItem {
    EntryId id = 0;
    std::string name;
    std::int64_t createdUnixMs = 0;
    std::uint64_t fileBytes = 0;
};

struct GalleryProblem {
    std::string file;          // the name it had in the gallery folder
    std::string reason;        // what was wrong
    bool quarantined = false;  // moved to quarantine/ (false: a newer firmware's entry, left in
                               // place, or one that could not even be moved)
};

class Gallery {
public:
    // Borrows `fs` for the gallery's lifetime. Creates the root folder if needed, removes
    // temporary files, checks every entry (quarantining bad ones) and enforces the bounds.
    static Result<std::unique_ptr<Gallery>> open(FileSystem& fs, GalleryConfig config);

    // One gallery may be used from two threads (the kiosk's worker saves and loads while its
    // loop asks how many entries there are): every member locks, and size() never waits.
    // Newest first (a copy: a load() may drop a broken entry meanwhile).
    std::vector<GalleryItem> items() const;
    std::size_t size() const { return count_.load(); }
    std::uint64_t totalBytes() const;

    // Saves a new entry (the newest), then removes the oldest beyond the bounds. On failure no
    // saved entry changed.
    Result<EntryId> save(const GalleryEntry& entry);
    // Atomically replaces an existing entry's contents (a renamed character): after a power cut
    // the entry is either the old or the new one.
    Status replace(EntryId id, const GalleryEntry& entry);
    Status remove(EntryId id);
    // Removes the entries left in place as a newer firmware's (problems() lists them): a staff
    // clear means every child's drawing. Returns how many went.
    std::size_t removeUnread();
    // Reads and checks one entry. A corrupt one is quarantined and reported (Errc::Corrupt).
    Result<GalleryEntry> load(EntryId id);

    // Entries found broken since open() (quarantined), with reasons.
    std::vector<GalleryProblem> problems() const;

    // The container layout, for tools and tests.
    static std::vector<std::uint8_t> encode(const GalleryEntry& entry);
    static Result<GalleryEntry> decode(std::span<const std::uint8_t> file);
    static std::string fileName(EntryId id);

private:
    Gallery(FileSystem& fs, GalleryConfig config) : fs_(&fs), config_(std::move(config)) {}
    Status scan();
    Status validate(const GalleryEntry& entry) const;
    Status writeEntry(EntryId id, const std::vector<std::uint8_t>& bytes, const char* what);
    void keepUnread(const std::string& file, const std::string& reason);
    std::vector<std::string> unread_;  // files of a newer firmware, left in place
    void quarantine(const std::string& file, const std::string& reason);
    void enforceBounds(EntryId keep);
    std::string path(const std::string& name) const { return joinPath(config_.root, name); }
    std::uint64_t bytes() const;  // with the lock held
    void counted() { count_ = items_.size(); }
    struct Recount {  // keeps size() right on every way out of a member that changes items_
        Gallery* g;
        ~Recount() { g->counted(); }
    };

    FileSystem* fs_;
    GalleryConfig config_;
    std::vector<GalleryItem> items_;  // newest first
    std::vector<GalleryProblem> problems_;
    EntryId nextId_ = 1;
    std::uint64_t tempSerial_ = 0;
    mutable std::mutex mutex_;
    std::atomic<std::size_t> count_{0};
};

// The kiosk's gallery: on the POSIX file system at config.root, or, when that is unusable, in
// memory (nothing survives a restart; `failures` says why).
struct OpenedGallery {
    std::unique_ptr<FileSystem> fs;
    std::unique_ptr<Gallery> gallery;
    std::string backend;  // "posix" or "memory"
    std::vector<std::string> failures;
};
OpenedGallery openGallery(const GalleryConfig& config);

}  // namespace puppet::drivers
