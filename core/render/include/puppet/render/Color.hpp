#pragma once

// Colour conversions of the renderer, on the CPU (used at texture upload and by the tests and
// the exporters): sRGB transfer functions (IEC 61966-2-1) and premultiplication in linear light.

#include <cstdint>
#include <span>

#include <puppet/scene/DrawList.hpp>

namespace puppet::render {

float srgbToLinear(std::uint8_t encoded);  // [0, 1]
float srgbToLinear(float encoded);         // [0, 1] -> [0, 1]
float linearToSrgb(float linear);          // [0, 1] -> [0, 1]
std::uint8_t linearToSrgb8(float linear);  // rounded

// One channel: the sRGB encoding of (linear(c) * alpha), exact to rounding (a 64 KiB table).
std::uint8_t premultiplySrgb(std::uint8_t c, std::uint8_t alpha);
// The inverse for export: straight sRGB from a premultiplied sRGB-encoded channel (0 when
// alpha is 0).
std::uint8_t unpremultiplySrgb(std::uint8_t c, std::uint8_t alpha);

// texture (BGRA, straight, sRGB) -> out (RGBA, premultiplied in linear light, sRGB-encoded,
// rows packed, width * height * 4 bytes). `out` must have exactly that size.
void premultiplyTexture(const scene::TextureRef& texture, std::span<std::uint8_t> out);

// Halves a packed RGBA premultiplied image (2x2 box filter in linear light; odd edges clamp).
// out: ((w + 1) / 2) * ((h + 1) / 2) * 4 bytes.
void halveRgba(std::span<const std::uint8_t> in, int width, int height,
               std::span<std::uint8_t> out);

}  // namespace puppet::render
