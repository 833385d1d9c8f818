#pragma once

// Test harness for everything that draws: a headless display with a renderer ("canvas"),
// hand-made textures and draw lists, and golden-image comparison with a tolerance.
//
// Golden images live in tests/render/golden/<name>.png. A mismatch writes <name>.actual.png and
// <name>.diff.png into the test's working folder (the build tree) for a person to look at.
// PUPPET_UPDATE_GOLDEN=1 rewrites the goldens instead: only after reading the diff.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <glm/vec4.hpp>
#include <gtest/gtest.h>

#include <puppet/base/Result.hpp>
#include <puppet/display/Display.hpp>
#include <puppet/display/HeadlessDisplay.hpp>
#include <puppet/render/Renderer.hpp>
#include <puppet/scene/DrawList.hpp>

namespace puppet::testing {

class Canvas {
public:
    struct Options {
        int width = 128;
        int height = 96;
        int samples = 4;
        int glesMajor = 3;
        bool emulateGles2 = false;  // the renderer keeps to its OpenGL ES 2.0 path
        bool srgb = true;
        display::Rotation rotation = display::Rotation::R0;
    };
    static Result<std::unique_ptr<Canvas>> open(const Options& options);
    ~Canvas();

    // One frame: begin, draw, present, read back into image().
    Status draw(const scene::DrawList& list, render::Shading shading = render::Shading::Color);

    const display::Image& image() const { return image_; }
    // RGBA at pixel (x, y), y down.
    glm::ivec4 at(int x, int y) const;
    render::Renderer& renderer() { return *renderer_; }
    display::HeadlessDisplay& display() { return *display_; }
    int width() const { return display_->width(); }
    int height() const { return display_->height(); }

private:
    Canvas() = default;
    std::unique_ptr<display::HeadlessDisplay> display_;
    std::unique_ptr<render::Renderer> renderer_;
    display::Image image_;
};

// Opens a canvas or skips the test (no EGL on this machine).
#define PUPPET_REQUIRE_CANVAS(var, ...)                                           \
    auto var##Opened = ::puppet::testing::Canvas::open(__VA_ARGS__);              \
    if (!var##Opened) {                                                           \
        GTEST_SKIP() << "no headless OpenGL ES: " << var##Opened.error().message; \
    }                                                                             \
    ::puppet::testing::Canvas& var = **var##Opened

// A texture a test owns: BGRA straight alpha, sRGB.
struct OwnedTexture {
    std::vector<std::uint8_t> pixels;
    scene::TextureRef ref;
};
// Solid colour (sRGB bytes r, g, b and alpha).
OwnedTexture solidTexture(int w, int h, std::uint8_t r, std::uint8_t g, std::uint8_t b,
                          std::uint8_t a = 255);
// A disc filling the texture: inside (r, g, b, 255), outside transparent, 1-px soft rim.
OwnedTexture discTexture(int size, std::uint8_t r, std::uint8_t g, std::uint8_t b);
// Horizontal halves: left (r0, g0, b0), right (r1, g1, b1), opaque.
OwnedTexture splitTexture(int w, int h, glm::ivec3 left, glm::ivec3 right);

// Model -> clip for pixel coordinates (x right, y down) on a width x height canvas.
glm::mat4 pixelTransform(int width, int height);

// Appends an axis-aligned quad (pixel coords of the transform's model space) drawing the whole
// texture; returns the command index.
std::size_t addQuad(scene::DrawList& list, std::uint32_t texture, std::uint32_t transform, float x0,
                    float y0, float x1, float y1);

// Image files (PNG through OpenCV), RGBA.
Status writePng(const std::filesystem::path& file, const display::Image& image);
Result<display::Image> readPng(const std::filesystem::path& file);

struct Tolerance {
    int channel = 3;             // per-channel absolute difference that counts as equal
    double badFraction = 0.002;  // fraction of pixels allowed beyond `channel`
    int hardLimit = 64;          // no pixel may differ by more than this in any channel
};

// Compares `image` with tests/render/golden/<name>.png (see the header comment).
::testing::AssertionResult matchesGolden(const std::string& name, const display::Image& image,
                                         Tolerance tolerance = {});

}  // namespace puppet::testing
