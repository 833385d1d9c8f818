// PNG transparency given by a tRNS chunk (palette and RGB images, as drawing apps export them)
// reads like an alpha channel: composited onto white paper.

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <puppet/base/BinaryIO.hpp>
#include <puppet/image/Read.hpp>
#include <puppet/testing/ScratchDir.hpp>

namespace puppet::image {
namespace {

using Bytes = std::vector<std::uint8_t>;

void put32(Bytes& b, std::uint32_t v) {
    for (int s = 24; s >= 0; s -= 8) {
        b.push_back(static_cast<std::uint8_t>(v >> s));
    }
}

void chunk(Bytes& png, const char* type, const Bytes& data) {
    put32(png, static_cast<std::uint32_t>(data.size()));
    Bytes typed(type, type + 4);
    typed.insert(typed.end(), data.begin(), data.end());
    png.insert(png.end(), typed.begin(), typed.end());
    put32(png, bin::crc32(typed));
}

// A zlib stream of stored (uncompressed) deflate blocks.
Bytes zlibStored(const Bytes& raw) {
    Bytes z{0x78, 0x01};
    std::size_t at = 0;
    do {
        const std::size_t n = std::min<std::size_t>(65535, raw.size() - at);
        z.push_back(at + n == raw.size() ? 1 : 0);
        z.push_back(static_cast<std::uint8_t>(n & 0xFF));
        z.push_back(static_cast<std::uint8_t>(n >> 8));
        z.push_back(static_cast<std::uint8_t>(~n & 0xFF));
        z.push_back(static_cast<std::uint8_t>((~n >> 8) & 0xFF));
        z.insert(z.end(), raw.begin() + static_cast<std::ptrdiff_t>(at),
                 raw.begin() + static_cast<std::ptrdiff_t>(at + n));
        at += n;
    } while (at < raw.size());
    std::uint32_t a = 1, b = 0;
    for (const std::uint8_t v : raw) {
        a = (a + v) % 65521;
        b = (b + a) % 65521;
    }
    put32(z, b << 16 | a);
    return z;
}

// An 8-bit PNG of colour type `colourType` (2 RGB, 3 palette) whose rows are `rows` (each
// `bytesPerPixel` x `width` bytes, no filter byte), with `plte` and `trns` chunks when not empty.
Bytes png(int colourType, int width, const std::vector<Bytes>& rows, const Bytes& plte,
          const Bytes& trns) {
    Bytes out{0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
    Bytes ihdr;
    put32(ihdr, static_cast<std::uint32_t>(width));
    put32(ihdr, static_cast<std::uint32_t>(rows.size()));
    ihdr.insert(ihdr.end(), {8, static_cast<std::uint8_t>(colourType), 0, 0, 0});
    chunk(out, "IHDR", ihdr);
    if (!plte.empty()) {
        chunk(out, "PLTE", plte);
    }
    if (!trns.empty()) {
        chunk(out, "tRNS", trns);
    }
    Bytes raw;
    for (const Bytes& r : rows) {
        raw.push_back(0);  // filter: none
        raw.insert(raw.end(), r.begin(), r.end());
    }
    chunk(out, "IDAT", zlibStored(raw));
    chunk(out, "IEND", {});
    return out;
}

// 24 x 16: transparent black, with an opaque (R 200, G 30, B 40) square at x, y 8..15 x 4..11.
bool inSquare(int x, int y) {
    return x >= 8 && x < 16 && y >= 4 && y < 12;
}
constexpr int kW = 24, kH = 16;

Bytes paletteWithTrns() {
    std::vector<Bytes> rows;
    for (int y = 0; y < kH; ++y) {
        Bytes r;
        for (int x = 0; x < kW; ++x) {
            r.push_back(inSquare(x, y) ? 1 : 0);
        }
        rows.push_back(r);
    }
    // Entry 0 black and fully transparent, entry 1 the opaque ink.
    return png(3, kW, rows, {0, 0, 0, 200, 30, 40}, {0, 255});
}

Bytes rgbWithTrns() {
    std::vector<Bytes> rows;
    for (int y = 0; y < kH; ++y) {
        Bytes r;
        for (int x = 0; x < kW; ++x) {
            const bool in = inSquare(x, y);
            r.insert(r.end(), {static_cast<std::uint8_t>(in ? 200 : 0),
                               static_cast<std::uint8_t>(in ? 30 : 0),
                               static_cast<std::uint8_t>(in ? 40 : 0)});
        }
        rows.push_back(r);
    }
    // Black (16 bits per channel) is the transparent colour.
    return png(2, kW, rows, {}, {0, 0, 0, 0, 0, 0});
}

void expectOnWhitePaper(const Bytes& bytes, const std::string& what) {
    const auto r = decodeImage(bytes, what + ".png");
    ASSERT_TRUE(r) << what << ": " << r.error().message;
    ASSERT_EQ(r->size(), cv::Size(kW, kH)) << what;
    EXPECT_EQ((*r)(0, 0), cv::Vec3b(255, 255, 255)) << what << ": the transparent background";
    EXPECT_EQ((*r)(kH - 1, kW - 1), cv::Vec3b(255, 255, 255)) << what;
    EXPECT_EQ((*r)(8, 12), cv::Vec3b(40, 30, 200)) << what << ": the opaque ink (BGR)";
}

TEST(Read, APaletteWithTransparentEntriesIsCompositedOntoWhite) {
    const Bytes bytes = paletteWithTrns();
    // What OpenCV gives for it unchanged: four channels, tRNS expanded to alpha.
    const cv::Mat raw = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(raw.channels(), 4);
    EXPECT_EQ(raw.at<cv::Vec4b>(0, 0)[3], 0);
    expectOnWhitePaper(bytes, "palette");
}

TEST(Read, AnRgbImageWithATransparentColourIsCompositedOntoWhite) {
    const Bytes bytes = rgbWithTrns();
    const cv::Mat raw = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(raw.channels(), 4);
    expectOnWhitePaper(bytes, "rgb");
}

TEST(Read, APaletteWithoutTransparencyKeepsItsColours) {
    std::vector<Bytes> rows(kH, Bytes(kW, 0));
    const auto r = decodeImage(png(3, kW, rows, {0, 0, 0}, {}), "opaque.png");
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ((*r)(0, 0), cv::Vec3b(0, 0, 0)) << "black paper stays black";
}

TEST(Read, TransparencyIsFoundInTheFileToo) {
    const puppet::testing::ScratchDir scratch("puppet-png-trns");
    const auto path = scratch / "palette.png";
    const Bytes bytes = paletteWithTrns();
    std::ofstream(path, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()),
               static_cast<std::streamsize>(bytes.size()));
    const auto r = readImage(path);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ((*r)(0, 0), cv::Vec3b(255, 255, 255));
}

}  // namespace
}  // namespace puppet::image
