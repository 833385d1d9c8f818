#pragma once

// Reading a photo or scan from a file: EXIF orientation applied (a phone photo taken upright
// reads upright), transparency composited onto white paper (a PNG's alpha channel, or its tRNS
// chunk: palette and RGB images with transparent entries), safety limits on size.

#include <cstdint>
#include <filesystem>
#include <vector>

#include <opencv2/core.hpp>

#include <puppet/base/Result.hpp>

namespace puppet::image {

inline constexpr int kMaxInputSide = 16384;  // px, after EXIF orientation
// 64 megapixels: the largest camera modules' stills; understanding works at about 1000 px, so
// more only costs memory (a 747 KB PNG can declare 256 Mpx, a gigabyte decoded).
inline constexpr std::uint64_t kMaxInputPixels = 64'000'000;
inline constexpr std::uintmax_t kMaxInputFileBytes = 256u << 20;  // an encoded photo

struct DecodeLimits {
    int maxSide = kMaxInputSide;
    std::uint64_t maxPixels = kMaxInputPixels;
    std::uintmax_t maxFileBytes = kMaxInputFileBytes;
};

// The file decoded by OpenCV with the given cv::IMREAD_ flags. It is refused before decoding
// when it is larger than maxFileBytes or its PNG or JPEG header declares more than maxSide px on
// a side or more than maxPixels (a damaged or hostile header would otherwise make the decoder
// allocate gigabytes), and a JPEG cut short is refused (it would decode smeared).
// Only PNG and JPEG are read: other formats' sizes are not known before decoding. Errors:
// NotFound, IoError, TooLarge, BadImage (not a PNG or JPEG, damaged headers, does not decode).
Result<cv::Mat> decodeImageFile(const std::filesystem::path& path, int flags,
                                const DecodeLimits& limits = {});

// 8-bit BGR in the file's displayed orientation. Errors: NotFound (no such file), BadImage (not
// a PNG or JPEG that decodes), TooLarge (over kMaxInputSide).
Result<cv::Mat3b> readImage(const std::filesystem::path& path);
// The same from a file's bytes already read (path names it in errors).
Result<cv::Mat3b> decodeImage(const std::vector<std::uint8_t>& bytes,
                              const std::filesystem::path& path);

// Any 8- or 16-bit image with 1, 3 or 4 channels as 8-bit BGR; alpha is composited onto white.
Result<cv::Mat3b> toBgr(const cv::Mat& image);

}  // namespace puppet::image
