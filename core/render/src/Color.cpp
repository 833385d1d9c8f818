#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>

#include <puppet/render/Color.hpp>

namespace puppet::render {

namespace {

struct Tables {
    std::array<float, 256> decode{};
    std::array<std::uint8_t, 256 * 256> premultiply{};    // [alpha][c]
    std::array<std::uint8_t, 256 * 256> unpremultiply{};  // [alpha][c]
    Tables() {
        for (int i = 0; i < 256; ++i) {
            decode[static_cast<std::size_t>(i)] = srgbToLinear(static_cast<float>(i) / 255.0f);
        }
        for (int a = 0; a < 256; ++a) {
            for (int c = 0; c < 256; ++c) {
                const std::size_t at = static_cast<std::size_t>(a * 256 + c);
                const float lin = decode[static_cast<std::size_t>(c)];
                const float alpha = static_cast<float>(a) / 255.0f;
                premultiply[at] = linearToSrgb8(lin * alpha);
                unpremultiply[at] = a == 0 ? 0 : linearToSrgb8(std::min(1.0f, lin / alpha));
            }
        }
    }
};

const Tables& tables() {
    static const Tables t;
    return t;
}

}  // namespace

float srgbToLinear(float s) {
    s = std::clamp(s, 0.0f, 1.0f);
    return s <= 0.04045f ? s / 12.92f : std::pow((s + 0.055f) / 1.055f, 2.4f);
}

float srgbToLinear(std::uint8_t encoded) {
    return tables().decode[encoded];
}

float linearToSrgb(float l) {
    l = std::clamp(l, 0.0f, 1.0f);
    return l <= 0.0031308f ? l * 12.92f : 1.055f * std::pow(l, 1.0f / 2.4f) - 0.055f;
}

std::uint8_t linearToSrgb8(float linear) {
    return static_cast<std::uint8_t>(std::lround(linearToSrgb(linear) * 255.0f));
}

std::uint8_t premultiplySrgb(std::uint8_t c, std::uint8_t alpha) {
    return tables().premultiply[static_cast<std::size_t>(alpha) * 256 + c];
}

std::uint8_t unpremultiplySrgb(std::uint8_t c, std::uint8_t alpha) {
    return tables().unpremultiply[static_cast<std::size_t>(alpha) * 256 + c];
}

void premultiplyTexture(const scene::TextureRef& texture, std::span<std::uint8_t> out) {
    const auto w = static_cast<std::size_t>(texture.width);
    const auto h = static_cast<std::size_t>(texture.height);
    assert(out.size() == w * h * 4);
    const std::uint8_t* table = tables().premultiply.data();
    for (std::size_t y = 0; y < h; ++y) {
        const std::uint8_t* src = texture.pixels + y * static_cast<std::size_t>(texture.stride);
        std::uint8_t* dst = out.data() + y * w * 4;
        for (std::size_t x = 0; x < w; ++x, src += 4, dst += 4) {
            const std::uint8_t* row = table + std::size_t{src[3]} * 256;
            dst[0] = row[src[2]];
            dst[1] = row[src[1]];
            dst[2] = row[src[0]];
            dst[3] = src[3];
        }
    }
}

void halveRgba(std::span<const std::uint8_t> in, int width, int height,
               std::span<std::uint8_t> out) {
    const int ow = (width + 1) / 2, oh = (height + 1) / 2;
    assert(out.size() == static_cast<std::size_t>(ow) * static_cast<std::size_t>(oh) * 4);
    const auto& t = tables();
    auto px = [&](int x, int y) {
        x = std::min(x, width - 1);
        y = std::min(y, height - 1);
        return in.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                            static_cast<std::size_t>(x)) *
                               4;
    };
    for (int y = 0; y < oh; ++y) {
        for (int x = 0; x < ow; ++x) {
            const std::uint8_t* p[4] = {px(2 * x, 2 * y), px(2 * x + 1, 2 * y),
                                        px(2 * x, 2 * y + 1), px(2 * x + 1, 2 * y + 1)};
            std::uint8_t* d =
                out.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(ow) +
                              static_cast<std::size_t>(x)) *
                                 4;
            for (int c = 0; c < 3; ++c) {
                float sum = 0;
                for (const std::uint8_t* q : p) {
                    sum += t.decode[q[c]];
                }
                d[c] = linearToSrgb8(sum * 0.25f);
            }
            d[3] = static_cast<std::uint8_t>((p[0][3] + p[1][3] + p[2][3] + p[3][3] + 2) / 4);
        }
    }
}

}  // namespace puppet::render
