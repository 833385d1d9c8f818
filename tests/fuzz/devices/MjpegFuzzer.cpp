// A camera buffer of any bytes, read as MJPEG or YUYV, decodes or fails with a reason.
#include <cstddef>
#include <cstdint>
#include <span>

#include <opencv2/core.hpp>

#include <puppet/drivers/FrameDecode.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace puppet::drivers;
    cv::Mat bgr;
    const auto bytes = std::span(data, size);
    if (decodeFrame(PixelFormat::Mjpeg, bytes, 0, 0, 0, bgr)) {
        if (bgr.empty() || bgr.type() != CV_8UC3) {
            __builtin_trap();
        }
    }
    (void)decodeFrame(PixelFormat::Yuyv, bytes, 16, 8, 0, bgr);
    (void)decodeFrame(PixelFormat::Nv12, bytes, 16, 8, 20, bgr);
    return 0;
}
