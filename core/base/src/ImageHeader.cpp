#include <algorithm>
#include <optional>
#include <string>

#include <puppet/base/ImageHeader.hpp>

namespace puppet {
namespace {

constexpr std::uint8_t kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

std::uint32_t be32(std::span<const std::uint8_t> b, std::size_t at) {
    return (std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) |
           (std::uint32_t{b[at + 2]} << 8) | std::uint32_t{b[at + 3]};
}

int be16(std::span<const std::uint8_t> b, std::size_t at) {
    return (b[at] << 8) | b[at + 1];
}

Result<ImageSize> pngSize(std::span<const std::uint8_t> b) {
    // Signature, then the IHDR chunk: length 13, type, width, height (big-endian).
    if (b.size() < 24 || be32(b, 12) != 0x49484452u /* IHDR */) {
        return fail(Errc::Corrupt, "a PNG without an IHDR header");
    }
    const std::uint32_t w = be32(b, 16), h = be32(b, 20);
    // The format caps both at 2^31 - 1.
    if (w == 0 || h == 0 || w > 0x7fffffffu || h > 0x7fffffffu) {
        return fail(Errc::Corrupt, "a PNG header with no valid size");
    }
    return ImageSize{static_cast<int>(w), static_cast<int>(h)};
}

// Walks the segments up to the start of scan; the size is the SOF segment's.
Result<ImageSize> jpegSize(std::span<const std::uint8_t> b) {
    std::size_t pos = 2;
    std::optional<ImageSize> size;
    while (pos + 4 <= b.size()) {
        if (b[pos] != 0xFF) {
            return fail(Errc::Corrupt,
                        "damaged headers: no JPEG marker at byte " + std::to_string(pos));
        }
        const std::uint8_t marker = b[pos + 1];
        if (marker == 0xFF) {
            ++pos;  // fill byte
            continue;
        }
        if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8)) {
            pos += 2;  // markers without a length
            continue;
        }
        if (marker == 0xDA) {
            if (!size) {
                return fail(Errc::Corrupt, "a JPEG scan before any SOF segment");
            }
            return *size;
        }
        const auto len = static_cast<std::size_t>(be16(b, pos + 2));
        if (len < 2 || pos + 2 + len > b.size()) {
            return fail(Errc::Corrupt, "a JPEG header segment past the data's end");
        }
        // SOF0..SOF15 except DHT (C4), JPG (C8) and DAC (CC).
        const bool sof =
            marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
        if (sof) {
            if (len < 8) {
                return fail(Errc::Corrupt, "a JPEG SOF segment too short");
            }
            const int h = be16(b, pos + 5);
            const int w = be16(b, pos + 7);
            if (w == 0 || h == 0 || b[pos + 9] == 0) {
                return fail(Errc::Corrupt, "a JPEG SOF segment with no size");
            }
            size = ImageSize{w, h};
        }
        pos += 2 + len;
    }
    return fail(Errc::Corrupt, "a JPEG without a start of scan");
}

// The length of the segment at `pos` (its marker at pos + 1), or 0 when it runs past the end.
std::size_t segmentLength(std::span<const std::uint8_t> b, std::size_t pos) {
    if (pos + 4 > b.size()) {
        return 0;
    }
    const auto len = static_cast<std::size_t>(be16(b, pos + 2));
    return len >= 2 && pos + 2 + len <= b.size() ? len : 0;
}

}  // namespace

Status jpegComplete(std::span<const std::uint8_t> b) {
    if (sniffImageFormat(b) != ImageFormat::Jpeg) {
        return fail(Errc::Unsupported, "not a JPEG");
    }
    // Segments are skipped by their length (an EXIF thumbnail's own markers stay inside its
    // APP1); entropy-coded data runs to the next marker that is not a stuffed 0xFF00 or a
    // restart. Whatever follows the EOI (a phone's appended data) is not looked at.
    std::size_t pos = 2;
    bool inScan = false;
    while (pos + 1 < b.size()) {
        if (b[pos] != 0xFF) {
            if (!inScan) {
                return fail(Errc::Corrupt,
                            "damaged JPEG: no marker at byte " + std::to_string(pos));
            }
            ++pos;
            continue;
        }
        const std::uint8_t m = b[pos + 1];
        if (m == 0xD9) {
            return {};
        }
        if (m == 0xFF) {
            ++pos;  // fill byte
            continue;
        }
        if (m == 0x00 || m == 0x01 || (m >= 0xD0 && m <= 0xD8)) {
            if (!inScan && m == 0x00) {
                return fail(Errc::Corrupt, "damaged JPEG: a stuffed byte outside a scan");
            }
            pos += 2;  // stuffed data, TEM, restarts
            continue;
        }
        const std::size_t len = segmentLength(b, pos);
        if (len == 0) {
            break;
        }
        pos += 2 + len;
        inScan = m == 0xDA;
    }
    return fail(Errc::Corrupt, "the JPEG is cut short: it ends before its end-of-image marker (" +
                                   std::to_string(b.size()) + " bytes)");
}

ImageFormat sniffImageFormat(std::span<const std::uint8_t> b) {
    if (b.size() >= 8 && std::equal(kPngSignature, kPngSignature + 8, b.begin())) {
        return ImageFormat::Png;
    }
    if (b.size() >= 2 && b[0] == 0xFF && b[1] == 0xD8) {  // SOI
        return ImageFormat::Jpeg;
    }
    return ImageFormat::Other;
}

bool pngHasTransparency(std::span<const std::uint8_t> head) {
    if (sniffImageFormat(head) != ImageFormat::Png || head.size() < 26) {
        return false;
    }
    if (head[25] == 4 || head[25] == 6) {
        return true;
    }
    // Chunks: u32 length, 4-byte type, data, u32 CRC; the first is IHDR at byte 8.
    for (std::size_t at = 8; at + 12 <= head.size();) {
        const std::uint32_t length = be32(head, at);
        const auto type = head.subspan(at + 4, 4);
        const auto is = [&](const char* t) {
            return std::equal(type.begin(), type.end(), t);
        };
        if (is("tRNS")) {
            return true;
        }
        if (is("IDAT") || is("IEND") || length > head.size() - at - 12) {
            return false;
        }
        at += 12 + std::size_t{length};
    }
    return false;
}

Result<ImageSize> encodedImageSize(std::span<const std::uint8_t> bytes) {
    switch (sniffImageFormat(bytes)) {
        case ImageFormat::Png:
            return pngSize(bytes);
        case ImageFormat::Jpeg:
            return jpegSize(bytes);
        case ImageFormat::Other:
            break;
    }
    return fail(Errc::Unsupported, "neither a PNG nor a JPEG");
}

}  // namespace puppet
