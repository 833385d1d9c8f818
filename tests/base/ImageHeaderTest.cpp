// The size an encoded PNG or JPEG declares, read from its header without decoding it.

#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include <puppet/base/ImageHeader.hpp>

namespace puppet {
namespace {

using Bytes = std::vector<std::uint8_t>;

void be16(Bytes& b, int v) {
    b.push_back(static_cast<std::uint8_t>(v >> 8));
    b.push_back(static_cast<std::uint8_t>(v));
}
void be32(Bytes& b, std::uint32_t v) {
    for (int s = 24; s >= 0; s -= 8) {
        b.push_back(static_cast<std::uint8_t>(v >> s));
    }
}

Bytes pngHeader(std::uint32_t w, std::uint32_t h) {
    Bytes b = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    be32(b, 13);
    be32(b, 0x49484452u);  // IHDR
    be32(b, w);
    be32(b, h);
    b.insert(b.end(), {8, 6, 0, 0, 0});
    be32(b, 0);  // CRC: not read
    return b;
}

// SOI, an APPn segment of appBytes payload, SOF0 of w x h, then SOS.
Bytes jpegHeader(int w, int h, int appBytes = 16) {
    Bytes b = {0xFF, 0xD8};
    // APP segments are at most 65533 bytes of payload each; split larger ones (as ICC profiles).
    for (int left = appBytes; left > 0;) {
        const int n = left > 65533 ? 65533 : left;
        b.insert(b.end(), {0xFF, 0xE2});
        be16(b, n + 2);
        b.insert(b.end(), static_cast<std::size_t>(n), 0x41);
        left -= n;
    }
    b.insert(b.end(), {0xFF, 0xC0});
    be16(b, 17);  // 8 + 3 components x 3
    b.push_back(8);
    be16(b, h);
    be16(b, w);
    b.push_back(3);
    for (std::uint8_t c = 1; c <= 3; ++c) {
        b.insert(b.end(), {c, 0x11, 0});
    }
    b.insert(b.end(), {0xFF, 0xDA});
    be16(b, 12);
    b.insert(b.end(), 10, 0);
    return b;
}

TEST(ImageHeader, ReadsThePngSize) {
    const auto s = encodedImageSize(pngHeader(640, 480));
    ASSERT_TRUE(s) << s.error().message;
    EXPECT_EQ(s->width, 640);
    EXPECT_EQ(s->height, 480);
    EXPECT_EQ(sniffImageFormat(pngHeader(1, 1)), ImageFormat::Png);
}

TEST(ImageHeader, ReadsTheJpegSizeAfterLargeProfileSegments) {
    const auto s = encodedImageSize(jpegHeader(30000, 20000, 200000));
    ASSERT_TRUE(s) << s.error().message;
    EXPECT_EQ(s->width, 30000);
    EXPECT_EQ(s->height, 20000);
}

TEST(ImageHeader, DamagedHeadersAreCorrupt) {
    auto zero = pngHeader(0, 10);
    EXPECT_EQ(encodedImageSize(zero).error().code, Errc::Corrupt);
    auto huge = pngHeader(0x80000000u, 10);
    EXPECT_EQ(encodedImageSize(huge).error().code, Errc::Corrupt);
    auto shortPng = pngHeader(10, 10);
    shortPng.resize(20);
    EXPECT_EQ(encodedImageSize(shortPng).error().code, Errc::Corrupt);

    auto truncated = jpegHeader(100, 100);
    truncated.resize(30);  // inside the SOF segment
    EXPECT_EQ(encodedImageSize(truncated).error().code, Errc::Corrupt);
    auto noMarker = jpegHeader(100, 100);
    noMarker[2] = 0x00;
    const auto r = encodedImageSize(noMarker);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, Errc::Corrupt);
    EXPECT_NE(r.error().message.find("damaged headers"), std::string::npos);
    // A scan before the frame header: no size to give.
    Bytes scanFirst = {0xFF, 0xD8, 0xFF, 0xDA, 0x00, 0x02, 0xFF, 0xC0};
    EXPECT_EQ(encodedImageSize(scanFirst).error().code, Errc::Corrupt);
    auto zeroSize = jpegHeader(0, 100);
    EXPECT_EQ(encodedImageSize(zeroSize).error().code, Errc::Corrupt);
}

TEST(ImageHeader, AJpegIsCompleteOnlyWithItsEndMarker) {
    // SOI, a segment, SOS, entropy data holding a stuffed 0xFF00 and a restart marker, EOI.
    Bytes jpg = jpegHeader(8, 8);
    jpg.insert(jpg.end(), {0x12, 0xFF, 0x00, 0x34, 0xFF, 0xD0, 0x56, 0xFF, 0xD9});
    EXPECT_TRUE(jpegComplete(jpg));
    for (std::size_t cut : {jpg.size() - 1, jpg.size() - 2, jpg.size() - 5}) {
        const Bytes shorter(jpg.begin(), jpg.begin() + static_cast<std::ptrdiff_t>(cut));
        const auto st = jpegComplete(shorter);
        ASSERT_FALSE(st) << cut;
        EXPECT_EQ(st.error().code, Errc::Corrupt);
    }
    // An EOI inside an APP segment (an EXIF thumbnail's) does not end the file.
    Bytes thumb = {0xFF, 0xD8, 0xFF, 0xE1, 0x00, 0x06, 0xFF, 0xD8, 0xFF, 0xD9};
    EXPECT_FALSE(jpegComplete(thumb));
    EXPECT_EQ(jpegComplete(pngHeader(4, 4)).error().code, Errc::Unsupported);
}

TEST(ImageHeader, OtherFormatsAreUnsupported) {
    const Bytes text = {'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd'};
    EXPECT_EQ(sniffImageFormat(text), ImageFormat::Other);
    EXPECT_EQ(encodedImageSize(text).error().code, Errc::Unsupported);
    EXPECT_EQ(encodedImageSize(Bytes{}).error().code, Errc::Unsupported);
}

}  // namespace
}  // namespace puppet
