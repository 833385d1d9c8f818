#include <filesystem>
#include <fstream>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <puppet/image/Read.hpp>
#include <puppet/testing/TestData.hpp>

namespace puppet::image {
namespace {

std::filesystem::path temp(const std::string& name) {
    return std::filesystem::temp_directory_path() /
           ("puppet-read-" + std::to_string(::getpid()) + "-" + name);
}

// A JPEG whose EXIF says "rotate 90 degrees clockwise to display" (orientation 6), as phones
// write them: the APP1 segment is spliced in after the start-of-image marker.
std::vector<std::uint8_t> jpegWithOrientation6(const cv::Mat3b& img) {
    std::vector<std::uint8_t> jpg;
    cv::imencode(".jpg", img, jpg, {cv::IMWRITE_JPEG_QUALITY, 95});
    const std::vector<std::uint8_t> app1 = {
        0xFF, 0xE1, 0x00, 0x22, 'E',  'x',  'i',  'f',  0,    0,           // APP1, length 34
        'M',  'M',  0x00, 0x2A, 0x00, 0x00, 0x00, 0x08,                    // TIFF, IFD0 at 8
        0x00, 0x01,                                                        // one entry
        0x01, 0x12, 0x00, 0x03, 0x00, 0x00, 0x00, 0x01, 0x00, 0x06, 0, 0,  // Orientation = 6
        0x00, 0x00, 0x00, 0x00};                                           // no next IFD
    jpg.insert(jpg.begin() + 2, app1.begin(), app1.end());
    return jpg;
}

TEST(Read, ExifOrientationIsApplied) {
    // 80 x 40: red left half, blue right half.
    cv::Mat3b img(40, 80, cv::Vec3b(0, 0, 255));
    img(cv::Rect(40, 0, 40, 40)).setTo(cv::Vec3b(255, 0, 0));
    const auto path = temp("exif.jpg");
    const auto bytes = jpegWithOrientation6(img);
    std::ofstream(path, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()),
               static_cast<std::streamsize>(bytes.size()));
    const auto r = readImage(path);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->cols, 40);
    EXPECT_EQ(r->rows, 80);
    // Turned a quarter clockwise: the left (red) half is now on top.
    const cv::Vec3b top = (*r)(10, 20), bottom = (*r)(70, 20);
    EXPECT_GT(top[2], 200);
    EXPECT_LT(top[0], 60);
    EXPECT_GT(bottom[0], 200);
    std::filesystem::remove(path);
}

TEST(Read, TransparencyBecomesWhitePaper) {
    cv::Mat4b img(20, 20, cv::Vec4b(0, 0, 0, 0));
    img(cv::Rect(5, 5, 10, 10)).setTo(cv::Vec4b(10, 20, 30, 255));
    const auto path = temp("alpha.png");
    cv::imwrite(path.string(), img);
    const auto r = readImage(path);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ((*r)(0, 0), cv::Vec3b(255, 255, 255));
    EXPECT_EQ((*r)(10, 10), cv::Vec3b(10, 20, 30));
    std::filesystem::remove(path);
}

TEST(Read, BadFilesAreRefusedWithTheReason) {
    const auto missing = readImage("/nonexistent/photo.jpg");
    ASSERT_FALSE(missing);
    EXPECT_EQ(missing.error().code, Errc::NotFound);
    const auto path = temp("garbage.jpg");
    std::ofstream(path) << "this is not an image";
    const auto garbage = readImage(path);
    ASSERT_FALSE(garbage);
    EXPECT_EQ(garbage.error().code, Errc::BadImage);
    EXPECT_NE(garbage.error().message.find("cannot decode"), std::string::npos);
    std::filesystem::remove(path);
}

TEST(Read, PhoneJpegFromTheDataIsUpright) {
    PUPPET_REQUIRE_DATA(photo, "animated-drawings/characters/char4/original_img.png");
    const auto r = readImage(photo);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->size(), cv::Size(3024, 4032)) << "stored 4032 x 3024 with EXIF orientation 6";
}

}  // namespace
}  // namespace puppet::image
