#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include <puppet/render/Color.hpp>

namespace puppet::render {
namespace {

TEST(Color, SrgbTransferFunctionsRoundTripEveryByte) {
    for (int i = 0; i < 256; ++i) {
        const auto b = static_cast<std::uint8_t>(i);
        EXPECT_EQ(linearToSrgb8(srgbToLinear(b)), b);
    }
    EXPECT_FLOAT_EQ(srgbToLinear(std::uint8_t{0}), 0.0f);
    EXPECT_FLOAT_EQ(srgbToLinear(std::uint8_t{255}), 1.0f);
    EXPECT_NEAR(srgbToLinear(std::uint8_t{188}), 0.5f, 0.003f);  // mid-grey in linear light
}

TEST(Color, PremultipliesInLinearLight) {
    for (int c = 0; c < 256; c += 17) {
        const auto b = static_cast<std::uint8_t>(c);
        EXPECT_EQ(premultiplySrgb(b, 255), b) << "opaque pixels are unchanged";
        EXPECT_EQ(premultiplySrgb(b, 0), 0) << "transparent pixels become black";
    }
    // White at half alpha is linear 0.5, i.e. sRGB 188 (gamma-space premultiplying gives 128).
    EXPECT_NEAR(premultiplySrgb(255, 128), 188, 1);
    for (int a = 1; a < 256; a += 7) {
        int prev = -1;
        for (int c = 0; c < 256; ++c) {
            const int v =
                premultiplySrgb(static_cast<std::uint8_t>(c), static_cast<std::uint8_t>(a));
            EXPECT_GE(v, prev) << "monotonic in c";
            prev = v;
        }
    }
}

TEST(Color, UnpremultiplyInvertsPremultiplyForOpaqueEnoughPixels) {
    for (int a = 64; a < 256; a += 32) {
        for (int c = 0; c < 256; c += 5) {
            const auto p =
                premultiplySrgb(static_cast<std::uint8_t>(c), static_cast<std::uint8_t>(a));
            EXPECT_NEAR(unpremultiplySrgb(p, static_cast<std::uint8_t>(a)), c, 3)
                << "c " << c << " a " << a;
        }
    }
    EXPECT_EQ(unpremultiplySrgb(17, 0), 0);
}

TEST(Color, PremultiplyTextureSwizzlesBgraToRgbaAndHonoursStride) {
    // 2x2 BGRA with a padded stride of 12 bytes.
    const std::vector<std::uint8_t> px = {10, 20, 30, 255, 0,   0,   255, 0,   9, 9, 9, 9,
                                          0,  0,  0,  255, 255, 255, 255, 128, 9, 9, 9, 9};
    scene::TextureRef ref{1, px.data(), 2, 2, 12};
    std::vector<std::uint8_t> out(16);
    premultiplyTexture(ref, out);
    EXPECT_EQ(out[0], 30);
    EXPECT_EQ(out[1], 20);
    EXPECT_EQ(out[2], 10);
    EXPECT_EQ(out[3], 255);
    EXPECT_EQ(out[4], 0) << "transparent red becomes 0";
    EXPECT_EQ(out[7], 0);
    EXPECT_NEAR(out[12], 188, 1);
    EXPECT_EQ(out[15], 128);
}

TEST(Color, HalvingAveragesInLinearLight) {
    // A black/white checker halves to linear 0.5 grey (sRGB ~188), not to 128.
    std::vector<std::uint8_t> in = {0,   0,   0,   255, 255, 255, 255, 255,
                                    255, 255, 255, 255, 0,   0,   0,   255};
    std::vector<std::uint8_t> out(4);
    halveRgba(in, 2, 2, out);
    EXPECT_NEAR(out[0], 188, 1);
    EXPECT_EQ(out[3], 255);
    std::vector<std::uint8_t> odd(3 * 1 * 4, 255);
    std::vector<std::uint8_t> oddOut(2 * 1 * 4);
    halveRgba(odd, 3, 1, oddOut);
    EXPECT_EQ(oddOut[4], 255) << "odd edges clamp";
}

}  // namespace
}  // namespace puppet::render
