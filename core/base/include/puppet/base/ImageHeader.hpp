#pragma once

// The pixel size an encoded image declares in its header, read before decoding it, so that a
// damaged or hostile file claiming 60000 x 60000 pixels is refused before a decoder allocates
// gigabytes for it. PNG (IHDR) and JPEG (the SOF segment, after any EXIF or ICC segments).

#include <cstdint>
#include <span>

#include <puppet/base/Result.hpp>

namespace puppet {

enum class ImageFormat { Png, Jpeg, Other };

struct ImageSize {
    int width = 0;
    int height = 0;
};

// Png or Jpeg from the signature; Other for anything else (or too short to tell).
ImageFormat sniffImageFormat(std::span<const std::uint8_t> bytes);

// A PNG with transparency: an alpha channel (IHDR colour type 4 or 6), or a tRNS chunk before
// the image data (a palette or RGB image with transparent entries, as drawing apps export).
// False for anything else, a damaged chunk list included.
bool pngHasTransparency(std::span<const std::uint8_t> bytes);

// The size from a PNG's or JPEG's header. Errors: Unsupported (another format), Corrupt (a PNG
// or JPEG whose headers are damaged or give no size). Allocates only to report an error.
Result<ImageSize> encodedImageSize(std::span<const std::uint8_t> bytes);

// Whether a JPEG's data reaches its end-of-image marker: a file cut short (a copy or a transfer
// that stopped) decodes without an error into a picture whose lower part is smeared. Errors:
// Unsupported (not a JPEG), Corrupt (cut short, or damaged markers).
Status jpegComplete(std::span<const std::uint8_t> bytes);

}  // namespace puppet
