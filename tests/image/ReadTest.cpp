#include <filesystem>
#include <fstream>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <puppet/image/Read.hpp>
#include <puppet/testing/ScratchDir.hpp>
#include <puppet/testing/TestData.hpp>

namespace puppet::image {
namespace {

void writeBytes(const std::filesystem::path& p, const std::vector<std::uint8_t>& b) {
    std::ofstream(p, std::ios::binary)
        .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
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
    const puppet::testing::ScratchDir scratch("puppet-read");
    const auto path = scratch / "exif.jpg";
    const auto bytes = jpegWithOrientation6(img);
    writeBytes(path, bytes);
    const auto r = readImage(path);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->cols, 40);
    EXPECT_EQ(r->rows, 80);
    // Turned a quarter clockwise: the left (red) half is now on top.
    const cv::Vec3b top = (*r)(10, 20), bottom = (*r)(70, 20);
    EXPECT_GT(top[2], 200);
    EXPECT_LT(top[0], 60);
    EXPECT_GT(bottom[0], 200);
}

TEST(Read, TransparencyBecomesWhitePaper) {
    cv::Mat4b img(20, 20, cv::Vec4b(0, 0, 0, 0));
    img(cv::Rect(5, 5, 10, 10)).setTo(cv::Vec4b(10, 20, 30, 255));
    const puppet::testing::ScratchDir scratch("puppet-read");
    const auto path = scratch / "alpha.png";
    cv::imwrite(path.string(), img);
    const auto r = readImage(path);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ((*r)(0, 0), cv::Vec3b(255, 255, 255));
    EXPECT_EQ((*r)(10, 10), cv::Vec3b(10, 20, 30));
}

TEST(Read, BadFilesAreRefusedWithTheReason) {
    const auto missing = readImage("/nonexistent/photo.jpg");
    ASSERT_FALSE(missing);
    EXPECT_EQ(missing.error().code, Errc::NotFound);
    const puppet::testing::ScratchDir scratch("puppet-read");
    const auto path = scratch / "garbage.jpg";
    std::ofstream(path) << "this is not an image";
    const auto garbage = readImage(path);
    ASSERT_FALSE(garbage);
    EXPECT_EQ(garbage.error().code, Errc::BadImage);
    EXPECT_NE(garbage.error().message.find("not a PNG or JPEG"), std::string::npos)
        << garbage.error().message;
}

// readImage refuses `bytes` (written to a file called `name`) as BadImage, saying `why`.
void expectBadImage(const std::string& name, const std::vector<std::uint8_t>& bytes,
                    const std::string& why) {
    const puppet::testing::ScratchDir scratch("puppet-read");
    const auto path = scratch / name;
    writeBytes(path, bytes);
    const auto r = readImage(path);
    ASSERT_FALSE(r) << name;
    EXPECT_EQ(r.error().code, Errc::BadImage) << name;
    EXPECT_NE(r.error().message.find(why), std::string::npos) << r.error().message;
}

TEST(Read, OnlyFormatsWhoseSizeIsKnownBeforeDecodingAreDecoded) {
    // A BMP decodes fine in OpenCV, but its size is only known once decoded (an RLE BMP of a
    // few KB can declare 32000 x 32000 px): it is refused unread, with what to do.
    const cv::Mat3b img(16, 16, cv::Vec3b(10, 20, 30));
    std::vector<std::uint8_t> bmp;
    ASSERT_TRUE(cv::imencode(".bmp", img, bmp));
    expectBadImage("drawing.bmp", bmp, "convert it");
    // A JPEG whose markers are damaged (a stray byte after the start of image) is refused too:
    // libjpeg would decode it, at the size it claims.
    std::vector<std::uint8_t> jpg;
    ASSERT_TRUE(cv::imencode(".jpg", img, jpg));
    jpg.insert(jpg.begin() + 2, 0x00);
    expectBadImage("damaged.jpg", jpg, "damaged headers");
}

// Where a JPEG's SOF0 segment starts (walking the segments by their lengths); past the end
// when there is none.
std::size_t sofOffset(const std::vector<std::uint8_t>& jpg) {
    std::size_t sof = 2;
    while (sof + 9 < jpg.size() && !(jpg[sof] == 0xFF && jpg[sof + 1] == 0xC0)) {
        sof += 2 + static_cast<std::size_t>((jpg[sof + 2] << 8) | jpg[sof + 3]);
    }
    return sof;
}

TEST(Read, AHeaderClaimingAHugeImageIsRefusedBeforeDecoding) {
    // A small JPEG whose frame header is changed to claim 30000 x 30000 pixels: decoding it would
    // take 2.7 GB (libjpeg pads the missing data); the header alone is enough to refuse it.
    std::vector<std::uint8_t> jpg;
    cv::imencode(".jpg", cv::Mat3b(16, 16, cv::Vec3b(90, 90, 90)), jpg);
    const std::size_t sof = sofOffset(jpg);
    ASSERT_LT(sof + 9, jpg.size()) << "no SOF0 in OpenCV's JPEG";
    for (std::size_t at : {sof + 5, sof + 7}) {
        jpg[at] = 30000 >> 8;
        jpg[at + 1] = 30000 & 0xFF;
    }
    const puppet::testing::ScratchDir scratch("puppet-read");
    const auto path = scratch / "huge.jpg";
    writeBytes(path, jpg);
    const auto r = readImage(path);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, Errc::TooLarge);
    EXPECT_NE(r.error().message.find("30000x30000"), std::string::npos) << r.error().message;
    // The same limit for every caller: a folder's texture is refused at its own limit.
    const auto small = decodeImageFile(path, cv::IMREAD_UNCHANGED, {.maxSide = 8192});
    ASSERT_FALSE(small);
    EXPECT_EQ(small.error().code, Errc::TooLarge);
}

TEST(Read, AJpegCutShortIsRefused) {
    // The first half of a photo decodes without an error, its lower half smeared from the last
    // row: a copy or a transfer that stopped. Data after the end marker (phones append some)
    // is fine.
    cv::Mat3b img(240, 320);
    cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(256));
    std::vector<std::uint8_t> jpg;
    ASSERT_TRUE(cv::imencode(".jpg", img, jpg));
    std::vector<std::uint8_t> half(jpg.begin(),
                                   jpg.begin() + static_cast<std::ptrdiff_t>(jpg.size() / 2));
    expectBadImage("half.jpg", half, "cut short");
    std::vector<std::uint8_t> appended = jpg;
    appended.insert(appended.end(), {'M', 'o', 't', 'i', 'o', 'n', 0xFF, 0xD8, 0x00});
    const puppet::testing::ScratchDir scratch("puppet-read");
    const auto path = scratch / "appended.jpg";
    writeBytes(path, appended);
    const auto r = readImage(path);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->size(), img.size());
}

TEST(Read, MoreThanTheMegapixelLimitIsRefusedBeforeDecoding) {
    // 10000 x 9000 is within the side limit but 90 megapixels.
    std::vector<std::uint8_t> jpg;
    cv::imencode(".jpg", cv::Mat3b(16, 16, cv::Vec3b(90, 90, 90)), jpg);
    const std::size_t sof = sofOffset(jpg);
    ASSERT_LT(sof + 9, jpg.size());
    jpg[sof + 5] = 9000 >> 8;
    jpg[sof + 6] = 9000 & 0xFF;
    jpg[sof + 7] = 10000 >> 8;
    jpg[sof + 8] = 10000 & 0xFF;
    const puppet::testing::ScratchDir scratch("puppet-read");
    const auto path = scratch / "90mpx.jpg";
    writeBytes(path, jpg);
    const auto r = readImage(path);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, Errc::TooLarge);
    EXPECT_NE(r.error().message.find("megapixels"), std::string::npos) << r.error().message;
}

TEST(Read, AFileOverTheByteLimitIsRefusedUnread) {
    const puppet::testing::ScratchDir scratch("puppet-read");
    const auto path = scratch / "big.png";
    std::vector<std::uint8_t> png;
    cv::imencode(".png", cv::Mat3b(64, 64, cv::Vec3b(1, 2, 3)), png);
    writeBytes(path, png);
    const auto r = decodeImageFile(path, cv::IMREAD_COLOR, {.maxFileBytes = png.size() - 1});
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, Errc::TooLarge);
    const auto ok = decodeImageFile(path, cv::IMREAD_COLOR, {.maxFileBytes = png.size()});
    ASSERT_TRUE(ok) << ok.error().message;
    EXPECT_EQ(ok->size(), cv::Size(64, 64));
}

TEST(Read, PhoneJpegFromTheDataIsUpright) {
    PUPPET_REQUIRE_DATA(photo, "animated-drawings/characters/char4/original_img.png");
    const auto r = readImage(photo);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->size(), cv::Size(3024, 4032)) << "stored 4032 x 3024 with EXIF orientation 6";
}

}  // namespace
}  // namespace puppet::image
