#pragma once

// Camera buffers to BGR. Decoding into a caller-owned cv::Mat reuses its memory when the size
// does not change, so the preview path allocates nothing per frame (beyond libjpeg's own work).

#include <cstdint>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include <puppet/base/Result.hpp>

namespace puppet::drivers {

enum class PixelFormat {
    Mjpeg,   // motion JPEG: one JPEG per buffer (UVC cameras may pad it with zeros)
    Yuyv,    // YUYV 4:2:2, BT.601 limited range (what UVC cameras send)
    Bgr24,   // bytes B, G, R (libcamera's RGB888)
    Rgb24,   // bytes R, G, B (libcamera's BGR888)
    Bgrx32,  // bytes B, G, R, X (libcamera's XRGB8888)
    Nv12,    // Y plane then interleaved UV, 4:2:0
};
const char* name(PixelFormat format);

// A JPEG must start with SOI (FF D8) and end with EOI (FF D9), allowing trailing zero padding;
// a frame cut short by the USB transfer fails here (Errc::Corrupt) before libjpeg sees it.
Status checkJpeg(std::span<const std::uint8_t> bytes);

// `stride` is bytes per row (0: tightly packed). MJPEG must decode to width x height when those
// are given (non-zero), else to at most kMaxFramePixels. Failures: Errc::Corrupt (bad data),
// Errc::InvalidArgument (sizes).
inline constexpr long long kMaxFramePixels = 64LL << 20;  // beyond any camera's still
Status decodeFrame(PixelFormat format, std::span<const std::uint8_t> bytes, int width, int height,
                   int stride, cv::Mat& bgr);

// BGR to YUYV with BT.601 limited-range coefficients (the inverse of what decodeFrame reads;
// for the fakes and tests). `bgr` must have an even width. `out` is resized to width*height*2.
void encodeYuyv(const cv::Mat& bgr, std::vector<std::uint8_t>& out);

}  // namespace puppet::drivers
