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
            return fail(Errc::Corrupt, "damaged headers: no JPEG marker at byte " +
                                           std::to_string(pos));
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

}  // namespace

ImageFormat sniffImageFormat(std::span<const std::uint8_t> b) {
    if (b.size() >= 8 && std::equal(kPngSignature, kPngSignature + 8, b.begin())) {
        return ImageFormat::Png;
    }
    if (b.size() >= 2 && b[0] == 0xFF && b[1] == 0xD8) {  // SOI
        return ImageFormat::Jpeg;
    }
    return ImageFormat::Other;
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
