#include <atomic>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <unistd.h>
#include <zlib.h>

#include <puppet/base/BinaryIO.hpp>

namespace puppet::bin {

namespace {

void putU32(std::vector<std::uint8_t>& out, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) {
        out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    }
}
void putU64(std::vector<std::uint8_t>& out, std::uint64_t v) {
    for (int i = 0; i < 8; ++i) {
        out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    }
}
std::uint64_t getLe(std::span<const std::uint8_t> b, std::size_t at, int bytes) {
    std::uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) {
        v |= static_cast<std::uint64_t>(b[at + static_cast<std::size_t>(i)]) << (8 * i);
    }
    return v;
}

}  // namespace

std::uint32_t crc32(std::span<const std::uint8_t> bytes) {
    uLong crc = ::crc32(0L, Z_NULL, 0);
    // zlib takes uInt lengths: feed large buffers in pieces.
    std::size_t at = 0;
    while (at < bytes.size()) {
        const std::size_t n = std::min<std::size_t>(bytes.size() - at, 1u << 30);
        crc = ::crc32(crc, bytes.data() + at, static_cast<uInt>(n));
        at += n;
    }
    return static_cast<std::uint32_t>(crc);
}

Status Reader::getString(std::string& out, std::uint64_t maxLength) {
    std::vector<char> chars;
    if (auto s = getArray(chars, maxLength); !s) {
        return s;
    }
    out.assign(chars.begin(), chars.end());
    return {};
}

Status Reader::truncated(std::size_t wanted) const {
    return fail(Errc::Corrupt, "truncated: wanted " + std::to_string(wanted) + " bytes at byte " +
                                   std::to_string(pos_) + ", " +
                                   std::to_string(data_.size() - pos_) + " left");
}

std::vector<std::uint8_t> seal(std::string_view magic, std::uint32_t version,
                               std::span<const std::uint8_t> payload) {
    std::vector<std::uint8_t> out;
    out.reserve(kHeaderSize + payload.size());
    for (std::size_t i = 0; i < 8; ++i) {
        out.push_back(i < magic.size() ? static_cast<std::uint8_t>(magic[i]) : 0);
    }
    putU32(out, version);
    putU32(out, 0);
    putU64(out, payload.size());
    putU32(out, crc32(payload));
    putU32(out, 0);
    out.insert(out.end(), payload.begin(), payload.end());
    return out;
}

Result<Opened> open(std::span<const std::uint8_t> file, std::string_view magic,
                    std::uint32_t maxVersion) {
    if (file.size() < kHeaderSize) {
        return fail(Errc::Corrupt, "file of " + std::to_string(file.size()) +
                                       " bytes is shorter than its " + std::to_string(kHeaderSize) +
                                       "-byte header");
    }
    for (std::size_t i = 0; i < 8; ++i) {
        const auto want = i < magic.size() ? static_cast<std::uint8_t>(magic[i]) : 0;
        if (file[i] != want) {
            return fail(Errc::ParseError, "not a " + std::string(magic) + " file (bad magic)");
        }
    }
    Opened o;
    o.version = static_cast<std::uint32_t>(getLe(file, 8, 4));
    const std::uint64_t size = getLe(file, 16, 8);
    const auto crc = static_cast<std::uint32_t>(getLe(file, 24, 4));
    // The header is outside the checksum: a version of 0 or far beyond this build's is a
    // damaged header, not a newer file (which a caller may keep for the firmware that reads it).
    if (o.version == 0 || o.version > maxVersion + kMaxVersionsAhead) {
        return fail(Errc::Corrupt, std::string(magic) + " header is damaged (version " +
                                       std::to_string(o.version) + ")");
    }
    if (o.version > maxVersion) {
        return fail(Errc::Unsupported, std::string(magic) + " version " +
                                           std::to_string(o.version) +
                                           " is not supported (this build reads 1.." +
                                           std::to_string(maxVersion) + ")");
    }
    if (size != file.size() - kHeaderSize) {
        return fail(Errc::Corrupt, "payload size " + std::to_string(size) + " but the file holds " +
                                       std::to_string(file.size() - kHeaderSize) + " bytes");
    }
    o.payload = file.subspan(kHeaderSize);
    if (crc32(o.payload) != crc) {
        return fail(Errc::Corrupt, "checksum mismatch: the file is damaged");
    }
    return o;
}

Result<std::vector<std::uint8_t>> readFile(const std::filesystem::path& path,
                                           std::uint64_t maxBytes) {
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (std::filesystem::is_directory(status)) {
        return fail(Errc::InvalidArgument, path.string() + " is a folder, not a file");
    }
    if (!std::filesystem::is_regular_file(status)) {
        return fail(Errc::NotFound, path.string() + ": no such file");
    }
    const auto size = std::filesystem::file_size(path, ec);
    if (ec) {
        return fail(Errc::IoError, path.string() + ": " + ec.message());
    }
    if (size > maxBytes) {
        return fail(Errc::TooLarge, path.string() + ": " + std::to_string(size) +
                                        " bytes exceeds the limit of " + std::to_string(maxBytes));
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return fail(Errc::IoError, path.string() + ": cannot open");
    }
    std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
    in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
    if (in.gcount() != static_cast<std::streamsize>(size)) {
        return fail(Errc::IoError, path.string() + ": short read");
    }
    return bytes;
}

namespace {

std::string errnoText(int err) {
    return std::strerror(err);
}

// Closes on every path out.
struct Fd {
    int fd = -1;
    ~Fd() {
        if (fd >= 0) {
            ::close(fd);
        }
    }
};

}  // namespace

std::filesystem::path tempPathBeside(const std::filesystem::path& target) {
    static std::atomic<unsigned> counter{0};
    std::filesystem::path temp = target;
    temp.replace_filename("." + target.stem().string() + ".tmp-" + std::to_string(::getpid()) +
                          "-" + std::to_string(counter++) + target.extension().string());
    return temp;
}

Result<PendingFile> PendingFile::write(const std::filesystem::path& target,
                                       std::span<const std::uint8_t> bytes) {
    std::error_code ec;
    if (std::filesystem::is_directory(target, ec)) {
        return fail(Errc::InvalidArgument, target.string() + " is a folder");
    }
    const std::filesystem::path temp = tempPathBeside(target);
    Fd file;
    file.fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (file.fd < 0) {
        const int err = errno;
        return fail(err == ENOENT ? Errc::NotFound : Errc::IoError,
                    target.string() + ": cannot create a file beside it (" + errnoText(err) + ")");
    }
    PendingFile pending(target, temp);
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::write(file.fd, bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) {
            continue;
        }
        if (n <= 0) {
            const int err = n < 0 ? errno : ENOSPC;
            return fail(Errc::IoError, target.string() + ": write failed (" + errnoText(err) +
                                           "); the file was left as it was");
        }
        done += static_cast<std::size_t>(n);
    }
    if (::fsync(file.fd) != 0) {
        const int err = errno;
        return fail(Errc::IoError, target.string() + ": write failed (" + errnoText(err) +
                                       "); the file was left as it was");
    }
    const int fd = file.fd;
    file.fd = -1;
    if (::close(fd) != 0) {
        const int err = errno;
        return fail(Errc::IoError, target.string() + ": write failed (" + errnoText(err) +
                                       "); the file was left as it was");
    }
    return pending;
}

PendingFile::PendingFile(PendingFile&& other) noexcept
    : target_(std::move(other.target_)), temp_(std::move(other.temp_)) {
    other.temp_.clear();
}

PendingFile::~PendingFile() {
    if (!temp_.empty()) {
        std::error_code ec;
        std::filesystem::remove(temp_, ec);
    }
}

Status PendingFile::commit() {
    if (temp_.empty()) {
        return fail(Errc::InvalidArgument, target_.string() + ": nothing to commit");
    }
    std::error_code ec;
    std::filesystem::rename(temp_, target_, ec);
    if (ec) {
        return fail(Errc::IoError, target_.string() + ": cannot replace it (" + ec.message() + ")");
    }
    temp_.clear();
    // The rename is durable once the folder is synced; a failure here loses nothing written.
    std::filesystem::path folder = target_.parent_path();
    if (folder.empty()) {
        folder = ".";
    }
    Fd dir;
    dir.fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dir.fd >= 0) {
        (void)::fsync(dir.fd);
    }
    return {};
}

Status writeFile(const std::filesystem::path& path, std::span<const std::uint8_t> bytes) {
    auto pending = PendingFile::write(path, bytes);
    if (!pending) {
        return tl::unexpected(pending.error());
    }
    return pending->commit();
}

}  // namespace puppet::bin
