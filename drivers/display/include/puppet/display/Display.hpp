#pragma once

// A display owns the frame loop (kmscube's drm->run(gbm, egl)): beginFrame() makes its GL
// context current with its framebuffer bound, the caller draws, present() shows the frame
// (a page flip on the board, a resolve into memory headless). Backends: DRM/KMS + GBM + EGL on
// the board, headless EGL (Mesa surfaceless) for tests and tools, and null, which draws nothing
// and always opens (the end of the fallback chain, so the kiosk always starts).

#include <cstdint>
#include <functional>
#include <string_view>
#include <vector>

#include <glm/mat4x4.hpp>

#include <puppet/base/Result.hpp>
#include <puppet/display/Rotation.hpp>

namespace puppet::display {

struct Frame {
    int width = 0;  // logical px: what the scene lays out (the panel's size after rotation)
    int height = 0;
    int framebufferWidth = 0;  // physical px of the bound framebuffer
    int framebufferHeight = 0;
    glm::mat4 clipTransform{1.0f};  // logical clip space -> the framebuffer's clip space
    bool drawable = true;           // false: no GL context (null display): skip drawing
    bool srgb = false;              // the framebuffer encodes sRGB on write
    int samples = 0;                // > 1: multisampled
    int stencilBits = 0;
    std::uint64_t number = 0;  // frames begun so far, from 1
};

// RGBA8 pixels, rows top to bottom, packed.
struct Image {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> rgba;
};

class Display {
public:
    virtual ~Display() = default;

    virtual std::string_view name() const = 0;
    virtual int width() const = 0;  // logical px
    virtual int height() const = 0;
    virtual Rotation rotation() const = 0;
    virtual double refreshHz() const = 0;

    // Waits for a pending flip if needed, makes the context current and binds the framebuffer.
    virtual Result<Frame> beginFrame() = 0;
    // Shows what was drawn since beginFrame().
    virtual Status present() = 0;

    // For one poll() loop over every device: readable when the display has events to
    // dispatch (page flips); -1 when it has none.
    virtual int pollFd() const { return -1; }
    virtual Status dispatch() { return {}; }

    // The last presented frame as the panel shows it (physical orientation), where the
    // backend can read it back (headless).
    virtual bool canRead() const { return false; }
    virtual Status read(Image& out);
};

// Runs frames until `draw` returns false or fails: beginFrame, draw, present.
using DrawFn = std::function<Result<bool>(const Frame&)>;
Status run(Display& display, const DrawFn& draw);

}  // namespace puppet::display
