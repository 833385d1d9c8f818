#include <algorithm>
#include <cmath>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/base/ImageHeader.hpp>
#include <puppet/drivers/FrameDecode.hpp>

namespace puppet::drivers {

const char* name(PixelFormat format) {
    switch (format) {
        case PixelFormat::Mjpeg:
            return "MJPEG";
        case PixelFormat::Yuyv:
            return "YUYV";
        case PixelFormat::Bgr24:
            return "BGR24";
        case PixelFormat::Rgb24:
            return "RGB24";
        case PixelFormat::Bgrx32:
            return "BGRX32";
        case PixelFormat::Nv12:
            return "NV12";
    }
    return "unknown";
}

Status checkJpeg(std::span<const std::uint8_t> bytes) {
    if (bytes.size() < 4 || bytes[0] != 0xFF || bytes[1] != 0xD8) {
        return fail(Errc::Corrupt, "the MJPEG frame (" + std::to_string(bytes.size()) +
                                       " bytes) does not start with a JPEG SOI marker");
    }
    std::size_t end = bytes.size();
    while (end > 2 && bytes[end - 1] == 0) {
        --end;
    }
    if (end < 4 || bytes[end - 2] != 0xFF || bytes[end - 1] != 0xD9) {
        return fail(Errc::Corrupt, "the MJPEG frame (" + std::to_string(bytes.size()) +
                                       " bytes) is truncated: no EOI marker at its end");
    }
    return {};
}

namespace {

// A pattern no decoded photo row reproduces, written into the last row before decoding:
// OpenCV 4.6 leaves its output untouched when libjpeg rejects the headers and does not say so.
constexpr std::uint8_t kSentinel[3] = {0x13, 0xEC, 0x5A};

void markLastRow(cv::Mat& bgr) {
    auto* row = bgr.ptr<std::uint8_t>(bgr.rows - 1);
    for (int i = 0; i < bgr.cols * 3; ++i) {
        row[i] = kSentinel[i % 3];
    }
}

bool lastRowMarked(const cv::Mat& bgr) {
    const auto* row = bgr.ptr<std::uint8_t>(bgr.rows - 1);
    for (int i = 0; i < bgr.cols * 3; ++i) {
        if (row[i] != kSentinel[i % 3]) {
            return false;
        }
    }
    return true;
}

}  // namespace

Status decodeFrame(PixelFormat format, std::span<const std::uint8_t> bytes, int width, int height,
                   int stride, cv::Mat& bgr) {
    if (width < 0 || height < 0 || (format != PixelFormat::Mjpeg && (width == 0 || height == 0))) {
        return fail(Errc::InvalidArgument, "frame size " + std::to_string(width) + "x" +
                                               std::to_string(height) + " for " + name(format));
    }
    auto needBytes = [&](int bytesPerPixelRow, int rows, int minStride) -> Status {
        const int s = stride > 0 ? stride : minStride;
        if (s < minStride) {
            return fail(Errc::InvalidArgument, std::string(name(format)) + " stride " +
                                                   std::to_string(s) + " below " +
                                                   std::to_string(minStride));
        }
        const auto need = static_cast<std::size_t>(s) * static_cast<std::size_t>(rows - 1) +
                          static_cast<std::size_t>(bytesPerPixelRow);
        if (bytes.size() < need) {
            return fail(Errc::Corrupt, std::string(name(format)) + " frame has " +
                                           std::to_string(bytes.size()) + " bytes, " +
                                           std::to_string(need) + " needed for " +
                                           std::to_string(width) + "x" + std::to_string(height));
        }
        return {};
    };
    // OpenCV's headers take non-const data; nothing below writes through them.
    auto* data = const_cast<std::uint8_t*>(bytes.data());
    auto step = [&](int minStride) {
        return static_cast<std::size_t>(stride > 0 ? stride : minStride);
    };
    switch (format) {
        case PixelFormat::Mjpeg: {
            if (auto s = checkJpeg(bytes); !s) {
                return s;
            }
            const auto size = encodedImageSize(bytes);
            if (!size) {
                return fail(Errc::Corrupt, "the MJPEG frame: " + size.error().message);
            }
            const auto [w, h] = *size;
            if (static_cast<long long>(w) * h > kMaxFramePixels) {
                return fail(Errc::Corrupt, "the MJPEG frame declares " + std::to_string(w) + "x" +
                                               std::to_string(h) + " px, more than a camera gives");
            }
            if ((width > 0 && w != width) || (height > 0 && h != height)) {
                return fail(Errc::Corrupt, "the MJPEG frame is " + std::to_string(w) + "x" +
                                               std::to_string(h) + ", not the negotiated " +
                                               std::to_string(width) + "x" +
                                               std::to_string(height));
            }
            const bool reused = bgr.rows == h && bgr.cols == w && bgr.type() == CV_8UC3;
            if (reused) {
                markLastRow(bgr);
            }
            const cv::Mat buf(1, static_cast<int>(bytes.size()), CV_8UC1, data);
            try {
                cv::imdecode(buf, cv::IMREAD_COLOR, &bgr);
            } catch (const cv::Exception& e) {
                // A header OpenCV refuses (more pixels than it decodes): a damaged frame, not a
                // reason to stop the kiosk (found by mjpeg_fuzzer).
                return fail(Errc::Corrupt,
                            std::string("the MJPEG frame does not decode: ") + e.what());
            }
            if (bgr.empty() || bgr.rows != h || bgr.cols != w || (reused && lastRowMarked(bgr))) {
                return fail(Errc::Corrupt, "the MJPEG frame (" + std::to_string(bytes.size()) +
                                               " bytes) does not decode");
            }
            return {};
        }
        case PixelFormat::Yuyv: {
            if (width % 2 != 0) {
                return fail(Errc::InvalidArgument,
                            "YUYV needs an even width, not " + std::to_string(width));
            }
            if (auto s = needBytes(width * 2, height, width * 2); !s) {
                return s;
            }
            const cv::Mat src(height, width, CV_8UC2, data, step(width * 2));
            cv::cvtColor(src, bgr, cv::COLOR_YUV2BGR_YUYV);
            return {};
        }
        case PixelFormat::Bgr24:
        case PixelFormat::Rgb24: {
            if (auto s = needBytes(width * 3, height, width * 3); !s) {
                return s;
            }
            const cv::Mat src(height, width, CV_8UC3, data, step(width * 3));
            if (format == PixelFormat::Bgr24) {
                src.copyTo(bgr);
            } else {
                cv::cvtColor(src, bgr, cv::COLOR_RGB2BGR);
            }
            return {};
        }
        case PixelFormat::Bgrx32: {
            if (auto s = needBytes(width * 4, height, width * 4); !s) {
                return s;
            }
            const cv::Mat src(height, width, CV_8UC4, data, step(width * 4));
            cv::cvtColor(src, bgr, cv::COLOR_BGRA2BGR);
            return {};
        }
        case PixelFormat::Nv12: {
            if (width % 2 != 0 || height % 2 != 0) {
                return fail(Errc::InvalidArgument, "NV12 needs even sizes");
            }
            if (auto s = needBytes(width, height * 3 / 2, width); !s) {
                return s;
            }
            const cv::Mat src(height * 3 / 2, width, CV_8UC1, data, step(width));
            cv::cvtColor(src, bgr, cv::COLOR_YUV2BGR_NV12);
            return {};
        }
    }
    return fail(Errc::Unsupported, "unknown pixel format");
}

void encodeYuyv(const cv::Mat& bgr, std::vector<std::uint8_t>& out) {
    CV_Assert(bgr.type() == CV_8UC3 && bgr.cols % 2 == 0);
    out.resize(static_cast<std::size_t>(bgr.cols) * static_cast<std::size_t>(bgr.rows) * 2);
    auto clamp8 = [](double v) {
        return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    };
    std::uint8_t* o = out.data();
    for (int y = 0; y < bgr.rows; ++y) {
        const auto* row = bgr.ptr<cv::Vec3b>(y);
        for (int x = 0; x < bgr.cols; x += 2) {
            double yv[2];
            double u = 0;
            double v = 0;
            for (int k = 0; k < 2; ++k) {
                const double b = row[x + k][0];
                const double g = row[x + k][1];
                const double r = row[x + k][2];
                yv[k] = 16 + 0.2568 * r + 0.5041 * g + 0.0979 * b;
                u += 128 - 0.1482 * r - 0.2910 * g + 0.4392 * b;
                v += 128 + 0.4392 * r - 0.3678 * g - 0.0714 * b;
            }
            *o++ = clamp8(yv[0]);
            *o++ = clamp8(u / 2);
            *o++ = clamp8(yv[1]);
            *o++ = clamp8(v / 2);
        }
    }
}

}  // namespace puppet::drivers
