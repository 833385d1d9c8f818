#pragma once

// Versioned, checksummed binary containers for the files the product keeps (clips, rigs, the
// gallery's entries). Layout, little-endian:
//   char magic[8] | u32 version | u32 reserved (0) | u64 payload size | u32 crc32(payload) | u32 0
//   payload
// A Reader never reads past its span and every count it reads is checked against a limit, so a
// corrupt file gives an Error, never a crash or an unbounded allocation.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include <puppet/base/Result.hpp>

namespace puppet::bin {

inline constexpr std::size_t kHeaderSize = 32;
// A version this far beyond the reader's is a damaged header rather than a newer file.
inline constexpr std::uint32_t kMaxVersionsAhead = 16;

std::uint32_t crc32(std::span<const std::uint8_t> bytes);

class Writer {
public:
    template <class T>
    requires std::is_trivially_copyable_v<T>
    void put(const T& value) {
        const auto* p = reinterpret_cast<const std::uint8_t*>(&value);
        buf_.insert(buf_.end(), p, p + sizeof(T));
    }
    // A u64 count followed by the elements.
    template <class T>
    requires std::is_trivially_copyable_v<T>
    void putArray(std::span<const T> values) {
        put<std::uint64_t>(values.size());
        const auto* p = reinterpret_cast<const std::uint8_t*>(values.data());
        buf_.insert(buf_.end(), p, p + values.size_bytes());
    }
    void putString(std::string_view s) { putArray(std::span<const char>(s.data(), s.size())); }
    void putBytes(std::span<const std::uint8_t> bytes) { putArray(bytes); }

    const std::vector<std::uint8_t>& bytes() const { return buf_; }

private:
    std::vector<std::uint8_t> buf_;
};

class Reader {
public:
    explicit Reader(std::span<const std::uint8_t> payload) : data_(payload) {}

    template <class T>
    requires std::is_trivially_copyable_v<T> Status get(T& value) {
        if (data_.size() - pos_ < sizeof(T)) {
            return truncated(sizeof(T));
        }
        std::memcpy(&value, data_.data() + pos_, sizeof(T));
        pos_ += sizeof(T);
        return {};
    }
    // Reads a count and the elements; refuses counts above maxCount.
    template <class T>
    requires std::is_trivially_copyable_v<T> Status getArray(std::vector<T>& out,
                                                             std::uint64_t maxCount) {
        std::uint64_t n = 0;
        if (auto s = get(n); !s) {
            return s;
        }
        if (n > maxCount) {
            return fail(Errc::TooLarge, "array of " + std::to_string(n) + " elements at byte " +
                                            std::to_string(pos_) + " exceeds the limit of " +
                                            std::to_string(maxCount));
        }
        if ((data_.size() - pos_) / sizeof(T) < n) {
            return truncated(static_cast<std::size_t>(n) * sizeof(T));
        }
        out.resize(static_cast<std::size_t>(n));
        std::memcpy(out.data(), data_.data() + pos_, static_cast<std::size_t>(n) * sizeof(T));
        pos_ += static_cast<std::size_t>(n) * sizeof(T);
        return {};
    }
    Status getString(std::string& out, std::uint64_t maxLength);

    std::size_t position() const { return pos_; }
    std::size_t remaining() const { return data_.size() - pos_; }
    bool atEnd() const { return pos_ == data_.size(); }

private:
    Status truncated(std::size_t wanted) const;

    std::span<const std::uint8_t> data_;
    std::size_t pos_ = 0;
};

// Header + payload, ready to be written to disk.
std::vector<std::uint8_t> seal(std::string_view magic, std::uint32_t version,
                               std::span<const std::uint8_t> payload);

struct Opened {
    std::uint32_t version = 0;
    std::span<const std::uint8_t> payload;  // borrows the file's bytes
};

// Checks magic, a version in [1, maxVersion], the payload size and its checksum.
Result<Opened> open(std::span<const std::uint8_t> file, std::string_view magic,
                    std::uint32_t maxVersion);

// Whole-file read with a size limit (for tools and loaders; not for the frame loop).
Result<std::vector<std::uint8_t>> readFile(const std::filesystem::path& path,
                                           std::uint64_t maxBytes);
// A fresh name for a file written beside `target` before it replaces it: ".STEM.tmp-PID-N.EXT"
// (hidden, the extension kept for whoever looks at it, unique within the process).
std::filesystem::path tempPathBeside(const std::filesystem::path& target);

// A file written in full beside its target under a temporary name (tempPathBeside) and
// fsynced; commit() renames it over the target (and fsyncs the folder), otherwise the destructor
// removes it. A crash, a full disk or a failed write therefore leaves the target as it was.
// Several files that belong together (an annotation folder) are all written first, then
// committed. For tools; the kiosk's gallery writes through drivers/storage.
class PendingFile {
public:
    static Result<PendingFile> write(const std::filesystem::path& target,
                                     std::span<const std::uint8_t> bytes);
    PendingFile(PendingFile&& other) noexcept;
    PendingFile& operator=(PendingFile&&) = delete;
    PendingFile(const PendingFile&) = delete;
    PendingFile& operator=(const PendingFile&) = delete;
    ~PendingFile();

    Status commit();
    const std::filesystem::path& target() const { return target_; }

private:
    PendingFile(std::filesystem::path target, std::filesystem::path temp)
        : target_(std::move(target)), temp_(std::move(temp)) {}
    std::filesystem::path target_;
    std::filesystem::path temp_;  // empty once committed or moved from
};

// PendingFile::write, then commit: the target is replaced whole or not at all.
Status writeFile(const std::filesystem::path& path, std::span<const std::uint8_t> bytes);

}  // namespace puppet::bin
