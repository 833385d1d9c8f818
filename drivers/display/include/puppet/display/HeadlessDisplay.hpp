#pragma once

// Headless OpenGL ES through EGL on Mesa's surfaceless platform (or EGL_EXT_platform_device):
// no window system, no DRM device. Frames are drawn into a framebuffer object (multisampled,
// sRGB, with stencil) and resolved into memory that read() copies out. Used by the tests, the
// `puppet render` exporter and the simulated board.

#include <memory>
#include <string>
#include <string_view>

#include <puppet/base/Result.hpp>
#include <puppet/display/Display.hpp>
#include <puppet/display/Rotation.hpp>

namespace puppet::display {

struct HeadlessConfig {
    Size size{1920, 1080};  // physical px
    Rotation rotation = Rotation::R0;
    int samples = 4;    // 0 or 1: single-sampled (exact ID renders); clamped to GL_MAX_SAMPLES
    int glesMajor = 3;  // 3 (falls back to 2) or 2 (an ES 2.0 context, or 2.0 formats on
                        // the 3.x context Mesa gives for it)
    bool srgb = true;   // sRGB colour buffer (OpenGL ES 3 only)
    double refreshHz = 60.0;  // reported only: headless frames are not paced
};

class HeadlessDisplay final : public Display {
public:
    static Result<std::unique_ptr<HeadlessDisplay>> open(const HeadlessConfig& config);
    ~HeadlessDisplay() override;

    std::string_view name() const override { return "headless"; }
    int width() const override;
    int height() const override;
    Rotation rotation() const override;
    double refreshHz() const override;
    Result<Frame> beginFrame() override;
    Status present() override;
    bool canRead() const override { return true; }
    // The last presented frame, physical orientation, rows top to bottom, RGBA8 (sRGB-encoded,
    // premultiplied alpha).
    Status read(Image& out) override;

    // Makes this display's context current (to create or destroy GL objects outside a frame).
    Status makeCurrent();
    const std::string& glVersion() const;
    int samples() const;  // as created

private:
    struct Impl;
    explicit HeadlessDisplay(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace puppet::display
