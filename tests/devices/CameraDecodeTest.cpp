#include <cstdint>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/drivers/FrameDecode.hpp>
#include <puppet/testing/TestData.hpp>

namespace puppet::drivers {
namespace {

// A real photographed drawing at a camera's preview size.
cv::Mat realFrame(const std::filesystem::path& path, int width, int height) {
    cv::Mat img = cv::imread(path.string(), cv::IMREAD_COLOR);
    EXPECT_FALSE(img.empty()) << path;
    cv::Mat out;
    cv::resize(img, out, cv::Size(width, height), 0, 0, cv::INTER_AREA);
    return out;
}

TEST(CameraDecode, MjpegOfARealDrawingDecodesToItsSizeAndContent) {
    PUPPET_REQUIRE_DATA(photo, "animated-drawings/drawings/garlic.png");
    const cv::Mat frame = realFrame(photo, 1280, 720);
    std::vector<std::uint8_t> jpeg;
    ASSERT_TRUE(cv::imencode(".jpg", frame, jpeg, {cv::IMWRITE_JPEG_QUALITY, 90}));
    jpeg.resize(jpeg.size() + 13, 0);  // the zero padding UVC cameras add
    cv::Mat bgr;
    auto s = decodeFrame(PixelFormat::Mjpeg, jpeg, 1280, 720, 0, bgr);
    ASSERT_TRUE(s) << s.error().message;
    ASSERT_EQ(bgr.size(), frame.size());
    ASSERT_EQ(bgr.type(), CV_8UC3);
    EXPECT_GT(cv::PSNR(bgr, frame), 35.0);
}

TEST(CameraDecode, AnMjpegHeaderDeclaringBillionsOfPixelsIsRefusedNotThrown) {
    // With no negotiated size to compare, OpenCV's own limit threw out of the decoder.
    std::vector<std::uint8_t> jpeg;
    ASSERT_TRUE(cv::imencode(".jpg", cv::Mat3b(8, 8, cv::Vec3b(40, 80, 120)), jpeg));
    std::size_t sof = 0;
    for (std::size_t i = 0; i + 8 < jpeg.size(); ++i) {
        if (jpeg[i] == 0xff && jpeg[i + 1] == 0xc0) {
            sof = i;
            break;
        }
    }
    ASSERT_NE(sof, 0u) << "no baseline SOF in the encoded frame";
    for (std::size_t k : {sof + 5, sof + 7}) {  // height, width: 65500 each
        jpeg[k] = 0xff;
        jpeg[k + 1] = 0xdc;
    }
    cv::Mat bgr;
    Status st;
    EXPECT_NO_THROW(st = decodeFrame(PixelFormat::Mjpeg, jpeg, 0, 0, 0, bgr));
    EXPECT_FALSE(st);
    // Under OpenCV's limit but far beyond a camera (a 2.3 GB allocation): refused before it.
    for (std::size_t k : {sof + 5, sof + 7}) {  // 30000 x 30000
        jpeg[k] = 0x75;
        jpeg[k + 1] = 0x30;
    }
    EXPECT_NO_THROW(st = decodeFrame(PixelFormat::Mjpeg, jpeg, 0, 0, 0, bgr));
    ASSERT_FALSE(st);
    EXPECT_NE(st.error().message.find("more than a camera gives"), std::string::npos)
        << st.error().message;
}

TEST(CameraDecode, YuyvOfARealDrawingRoundTripsThroughBt601) {
    PUPPET_REQUIRE_DATA(photo, "animated-drawings/characters/char4/original_img.png");
    const cv::Mat frame = realFrame(photo, 640, 480);
    std::vector<std::uint8_t> yuyv;
    encodeYuyv(frame, yuyv);
    ASSERT_EQ(yuyv.size(), 640u * 480u * 2u);
    cv::Mat bgr;
    auto s = decodeFrame(PixelFormat::Yuyv, yuyv, 640, 480, 0, bgr);
    ASSERT_TRUE(s) << s.error().message;
    ASSERT_EQ(bgr.size(), frame.size());
    // 4:2:2 chroma loses some colour detail; luma is exact to rounding.
    EXPECT_GT(cv::PSNR(bgr, frame), 32.0);
    cv::Mat g1, g2;
    cv::cvtColor(bgr, g1, cv::COLOR_BGR2GRAY);
    cv::cvtColor(frame, g2, cv::COLOR_BGR2GRAY);
    EXPECT_LT(cv::norm(g1, g2, cv::NORM_L1) / static_cast<double>(g1.total()), 2.0);
}

TEST(CameraDecode, YuyvHonoursThePaddedStride) {
    cv::Mat frame(8, 6, CV_8UC3, cv::Scalar(30, 160, 220));
    std::vector<std::uint8_t> packed;
    encodeYuyv(frame, packed);
    const int stride = 6 * 2 + 4;
    std::vector<std::uint8_t> padded(static_cast<std::size_t>(stride) * 8, 0xee);
    for (int y = 0; y < 8; ++y) {
        std::copy_n(packed.begin() + y * 12, 12, padded.begin() + y * stride);
    }
    cv::Mat bgr;
    ASSERT_TRUE(decodeFrame(PixelFormat::Yuyv, padded, 6, 8, stride, bgr));
    EXPECT_LT(cv::norm(bgr, frame, cv::NORM_INF), 3.0);
    auto shortFrame =
        decodeFrame(PixelFormat::Yuyv, std::span(padded).first(100), 6, 8, stride, bgr);
    ASSERT_FALSE(shortFrame);
    EXPECT_EQ(shortFrame.error().code, Errc::Corrupt);
    EXPECT_FALSE(decodeFrame(PixelFormat::Yuyv, padded, 5, 8, 0, bgr));  // odd width
}

TEST(CameraDecode, TruncatedOrHeaderlessMjpegIsRejectedWithTheReason) {
    cv::Mat frame(120, 160, CV_8UC3, cv::Scalar(10, 200, 90));
    cv::circle(frame, {80, 60}, 30, cv::Scalar(0, 0, 255), -1);
    std::vector<std::uint8_t> jpeg;
    ASSERT_TRUE(cv::imencode(".jpg", frame, jpeg));
    cv::Mat bgr;
    auto truncated = decodeFrame(PixelFormat::Mjpeg, std::span(jpeg).first(jpeg.size() * 2 / 3),
                                 160, 120, 0, bgr);
    ASSERT_FALSE(truncated);
    EXPECT_NE(truncated.error().message.find("truncated"), std::string::npos);
    std::vector<std::uint8_t> noSoi(jpeg.begin() + 2, jpeg.end());
    auto headless = decodeFrame(PixelFormat::Mjpeg, noSoi, 160, 120, 0, bgr);
    ASSERT_FALSE(headless);
    EXPECT_NE(headless.error().message.find("SOI"), std::string::npos);
    // Headers destroyed in transfer: starts and ends right, but does not decode.
    std::vector<std::uint8_t> garbled = jpeg;
    std::fill_n(garbled.begin() + 2, 300, 0x5a);
    auto corrupt = decodeFrame(PixelFormat::Mjpeg, garbled, 160, 120, 0, bgr);
    ASSERT_FALSE(corrupt);
    EXPECT_EQ(corrupt.error().code, Errc::Corrupt);
    // A JPEG of another size than negotiated is refused.
    auto wrongSize = decodeFrame(PixelFormat::Mjpeg, jpeg, 320, 240, 0, bgr);
    ASSERT_FALSE(wrongSize);
    EXPECT_NE(wrongSize.error().message.find("160x120"), std::string::npos);
    // Headers intact but the tables damaged: libjpeg rejects it.
    std::vector<std::uint8_t> badTables = jpeg;
    for (std::size_t i = 2; i + 1 < badTables.size(); ++i) {
        if (badTables[i] == 0xFF && badTables[i + 1] == 0xDB) {  // DQT
            badTables[i + 4] = 0x7F;                             // precision/id out of range
            break;
        }
    }
    ASSERT_TRUE(decodeFrame(PixelFormat::Mjpeg, jpeg, 160, 120, 0, bgr));
    EXPECT_FALSE(decodeFrame(PixelFormat::Mjpeg, badTables, 160, 120, 0, bgr));
}

TEST(CameraDecode, FailedDecodeDoesNotPassOffTheLastFrame) {
    cv::Mat frame(60, 80, CV_8UC3, cv::Scalar(1, 2, 3));
    std::vector<std::uint8_t> jpeg;
    ASSERT_TRUE(cv::imencode(".jpg", frame, jpeg));
    cv::Mat bgr;
    ASSERT_TRUE(decodeFrame(PixelFormat::Mjpeg, jpeg, 80, 60, 0, bgr));
    // Everything between SOI and EOI lost: no header to read. OpenCV then leaves the output
    // holding the previous frame, which must not be taken for a decoded one.
    std::vector<std::uint8_t> garbled = jpeg;
    std::fill(garbled.begin() + 2, garbled.end() - 2, 0x5a);
    EXPECT_FALSE(decodeFrame(PixelFormat::Mjpeg, garbled, 80, 60, 0, bgr));
    EXPECT_FALSE(bgr.empty());
}

TEST(CameraDecode, PreviewDecodingReusesTheOutputBuffer) {
    cv::Mat frame(240, 320, CV_8UC3, cv::Scalar(50, 100, 150));
    std::vector<std::uint8_t> jpeg, yuyv;
    ASSERT_TRUE(cv::imencode(".jpg", frame, jpeg));
    encodeYuyv(frame, yuyv);
    cv::Mat bgr;
    ASSERT_TRUE(decodeFrame(PixelFormat::Mjpeg, jpeg, 320, 240, 0, bgr));
    const uchar* first = bgr.data;
    ASSERT_TRUE(decodeFrame(PixelFormat::Mjpeg, jpeg, 320, 240, 0, bgr));
    EXPECT_EQ(bgr.data, first);
    ASSERT_TRUE(decodeFrame(PixelFormat::Yuyv, yuyv, 320, 240, 0, bgr));
    EXPECT_EQ(bgr.data, first);
}

TEST(CameraDecode, RgbOrdersAndNv12) {
    const std::vector<std::uint8_t> bgr24 = {10, 20, 30, 40, 50, 60};
    cv::Mat out;
    ASSERT_TRUE(decodeFrame(PixelFormat::Bgr24, bgr24, 2, 1, 0, out));
    EXPECT_EQ(out.at<cv::Vec3b>(0, 1), cv::Vec3b(40, 50, 60));
    ASSERT_TRUE(decodeFrame(PixelFormat::Rgb24, bgr24, 2, 1, 0, out));
    EXPECT_EQ(out.at<cv::Vec3b>(0, 0), cv::Vec3b(30, 20, 10));
    const std::vector<std::uint8_t> bgrx = {1, 2, 3, 255, 4, 5, 6, 255};
    ASSERT_TRUE(decodeFrame(PixelFormat::Bgrx32, bgrx, 2, 1, 0, out));
    EXPECT_EQ(out.at<cv::Vec3b>(0, 1), cv::Vec3b(4, 5, 6));
    // Mid grey in NV12: Y 126, U = V = 128.
    std::vector<std::uint8_t> nv12(4 * 2 + 4, 128);
    std::fill_n(nv12.begin(), 8, 126);
    ASSERT_TRUE(decodeFrame(PixelFormat::Nv12, nv12, 4, 2, 0, out));
    const auto px = out.at<cv::Vec3b>(1, 3);
    EXPECT_NEAR(px[0], 128, 2);
    EXPECT_NEAR(px[1], 128, 2);
    EXPECT_NEAR(px[2], 128, 2);
    EXPECT_FALSE(decodeFrame(PixelFormat::Nv12, std::span(nv12).first(9), 4, 2, 0, out));
    EXPECT_FALSE(decodeFrame(PixelFormat::Bgr24, bgr24, 0, 1, 0, out));
}

}  // namespace
}  // namespace puppet::drivers
