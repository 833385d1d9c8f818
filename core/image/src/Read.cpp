#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/base/BinaryIO.hpp>
#include <puppet/base/ImageHeader.hpp>
#include <puppet/image/Read.hpp>

namespace puppet::image {
namespace {

Status checkSide(const std::filesystem::path& path, int w, int h, const DecodeLimits& limits) {
    if (w > limits.maxSide || h > limits.maxSide) {
        return fail(Errc::TooLarge, path.string() + ": " + std::to_string(w) + "x" +
                                        std::to_string(h) + " is larger than " +
                                        std::to_string(limits.maxSide) + " px on a side");
    }
    if (static_cast<std::uint64_t>(w) * static_cast<std::uint64_t>(h) > limits.maxPixels) {
        return fail(Errc::TooLarge, path.string() + ": " + std::to_string(w) + "x" +
                                        std::to_string(h) + " is more than " +
                                        std::to_string(limits.maxPixels / 1000000) +
                                        " megapixels (a smaller photo does as well)");
    }
    return {};
}

}  // namespace

Result<cv::Mat3b> toBgr(const cv::Mat& image) {
    if (image.empty()) {
        return fail(Errc::BadImage, "the image is empty");
    }
    cv::Mat m8;
    if (image.depth() == CV_8U) {
        m8 = image;
    } else if (image.depth() == CV_16U) {
        image.convertTo(m8, CV_8U, 1.0 / 257.0);
    } else {
        return fail(Errc::BadImage, "unsupported pixel depth (8 or 16 bits per channel)");
    }
    cv::Mat3b out;
    switch (m8.channels()) {
        case 1:
            cv::cvtColor(m8, out, cv::COLOR_GRAY2BGR);
            break;
        case 3:
            out = m8;
            break;
        case 4: {
            // Composite onto white: c' = a c + (1 - a) 255.
            out.create(m8.size());
            for (int y = 0; y < m8.rows; ++y) {
                const auto* s = m8.ptr<cv::Vec4b>(y);
                auto* d = out.ptr<cv::Vec3b>(y);
                for (int x = 0; x < m8.cols; ++x) {
                    const int a = s[x][3];
                    for (int c = 0; c < 3; ++c) {
                        d[x][c] = static_cast<std::uint8_t>((s[x][c] * a + 255 * (255 - a)) / 255);
                    }
                }
            }
            break;
        }
        default:
            return fail(Errc::BadImage,
                        "unsupported channel count " + std::to_string(m8.channels()));
    }
    return out;
}

namespace {

// The file's bytes, read by the caller, decoded (path names it in errors).
Result<cv::Mat> decodeBytes(const std::filesystem::path& path,
                            const std::vector<std::uint8_t>& bytes, int flags,
                            const DecodeLimits& limits) {
    // The size is checked before anything is decoded, so only formats whose header we read are
    // decoded: a few-KB BMP or TIFF can declare 32000 x 32000 px, and libjpeg decodes some
    // JPEGs whose headers we find damaged, at whatever size they claim.
    const auto size = encodedImageSize(bytes);
    if (!size) {
        if (size.error().code == Errc::Unsupported) {
            return fail(Errc::BadImage,
                        path.string() + ": not a PNG or JPEG image (convert it to one of those)");
        }
        return fail(Errc::BadImage, path.string() + ": " + size.error().message);
    }
    if (auto st = checkSide(path, size->width, size->height, limits); !st) {
        return tl::unexpected(st.error());
    }
    if (sniffImageFormat(bytes) == ImageFormat::Jpeg) {
        if (auto st = jpegComplete(bytes); !st) {
            return fail(Errc::BadImage, path.string() + ": " + st.error().message);
        }
    }
    cv::Mat img;
    try {
        img = cv::imdecode(bytes, flags);
    } catch (const cv::Exception& e) {
        return fail(Errc::BadImage, path.string() + ": cannot decode: " + e.what());
    }
    if (img.empty()) {
        return fail(
            Errc::BadImage,
            path.string() + ": cannot decode it as an image (not a photo or a damaged file)");
    }
    if (auto st = checkSide(path, img.cols, img.rows, limits); !st) {
        return tl::unexpected(st.error());
    }
    return img;
}

}  // namespace

Result<cv::Mat> decodeImageFile(const std::filesystem::path& path, int flags,
                                const DecodeLimits& limits) {
    auto bytes = bin::readFile(path, limits.maxFileBytes);
    if (!bytes) {
        return tl::unexpected(bytes.error());
    }
    return decodeBytes(path, *bytes, flags, limits);
}

Result<cv::Mat3b> decodeImage(const std::vector<std::uint8_t>& bytes,
                              const std::filesystem::path& path) {
    // A PNG with transparency: IMREAD_COLOR would drop it, and transparent pixels often hold
    // black, so it is read with IMREAD_UNCHANGED, which gives it 4 channels (OpenCV expands tRNS
    // to alpha for palette and RGB images; a grey image's tRNS is dropped), and composited.
    // Every other file is read with IMREAD_COLOR, which applies the EXIF orientation
    // (IMREAD_UNCHANGED would not).
    const int flags = pngHasTransparency(bytes) ? cv::IMREAD_UNCHANGED : cv::IMREAD_COLOR;
    auto decoded = decodeBytes(path, bytes, flags, DecodeLimits{});
    if (!decoded) {
        return tl::unexpected(decoded.error());
    }
    auto bgr = toBgr(*decoded);
    if (!bgr) {
        return fail(bgr.error().code, path.string() + ": " + bgr.error().message);
    }
    return bgr;
}

Result<cv::Mat3b> readImage(const std::filesystem::path& path) {
    auto bytes = bin::readFile(path, kMaxInputFileBytes);
    if (!bytes) {
        return tl::unexpected(bytes.error());
    }
    return decodeImage(*bytes, path);
}

}  // namespace puppet::image
