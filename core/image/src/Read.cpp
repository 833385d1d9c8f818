#include <fstream>
#include <string>
#include <system_error>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/image/Read.hpp>

namespace puppet::image {
namespace {

// A PNG with an alpha channel (IHDR colour type 4 or 6): IMREAD_COLOR would drop the alpha, and
// transparent pixels often hold black, so such files are read unchanged and composited. Every
// other file is read with IMREAD_COLOR, which applies the EXIF orientation (IMREAD_UNCHANGED
// would not).
bool isPngWithAlpha(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    unsigned char head[26] = {};
    in.read(reinterpret_cast<char*>(head), sizeof head);
    const bool png = in.gcount() == sizeof head && head[0] == 0x89 && head[1] == 'P' &&
                     head[2] == 'N' && head[3] == 'G';
    return png && (head[25] == 4 || head[25] == 6);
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

Result<cv::Mat3b> readImage(const std::filesystem::path& path) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
        return fail(Errc::NotFound, path.string() + ": no such file");
    }
    cv::Mat img;
    try {
        img = cv::imread(path.string(),
                         isPngWithAlpha(path) ? cv::IMREAD_UNCHANGED : cv::IMREAD_COLOR);
    } catch (const cv::Exception& e) {
        return fail(Errc::BadImage, path.string() + ": cannot decode: " + e.what());
    }
    if (img.empty()) {
        return fail(
            Errc::BadImage,
            path.string() + ": cannot decode it as an image (not a photo or a damaged file)");
    }
    if (img.cols > kMaxInputSide || img.rows > kMaxInputSide) {
        return fail(Errc::TooLarge, path.string() + ": " + std::to_string(img.cols) + "x" +
                                        std::to_string(img.rows) + " is larger than " +
                                        std::to_string(kMaxInputSide) + " px on a side");
    }
    auto bgr = toBgr(img);
    if (!bgr) {
        return fail(bgr.error().code, path.string() + ": " + bgr.error().message);
    }
    return bgr;
}

}  // namespace puppet::image
