#pragma once

// Draws a scene::DrawList with OpenGL ES 2.0 or 3.0 into the bound framebuffer.
// - Commands in list order, "over" blending of premultiplied colour in linear light (sRGB
//   framebuffers), no depth test; stencil writes and tests for enclosed parts (spec 3.9.4);
//   hidden commands skipped; consecutive compatible commands merged into one draw call.
// - Textures are premultiplied and uploaded as sRGB once, cached by TextureRef::key (bounded by
//   a byte budget, least recently used first out), with mipmaps.
// - Smooth edges come from the framebuffer's multisampling (the display asks for 4x): stencil
//   masks then use alpha-to-coverage, so clipped edges are anti-aliased too.
// A Renderer lives in one GL context: create, use and destroy it with that context current.
// draw() allocates nothing once its buffers have grown to the largest list seen.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include <glm/mat4x4.hpp>

#include <puppet/base/Result.hpp>
#include <puppet/scene/DrawList.hpp>

namespace puppet::render {

// The framebuffer currently bound for drawing, as its owner (the display) describes it.
struct RenderTarget {
    int width = 0;  // px
    int height = 0;
    glm::mat4 clipTransform{1.0f};  // applied after each command's transform (panel rotation,
                                    // a y flip for top-down readback)
    bool srgb = true;  // writes are sRGB-encoded by the GPU (blending in linear light); false:
                       // the shader encodes and blending happens on encoded values
    int samples = 0;   // > 1: multisampled
    int stencilBits = 8;
};

enum class Shading {
    Color,  // the picture
    Ids,    // each command's DrawCmd::id as an opaque colour (R = bits 0-7, G = 8-15,
            // B = 16-23) where its texture alpha >= 0.5; no blending (for tests of coverage)
};

struct RendererOptions {
    std::size_t textureBudgetBytes = std::size_t{256} << 20;  // resident texture memory
    bool mipmaps = true;
    // EXT_texture_filter_anisotropic samples (1: off). Off by default: on llvmpipe 4x costs a
    // 1080p stage frame about four times its time (tests/bench/render).
    float maxAnisotropy = 1.0f;
    bool emulateGles2 = false;  // treat a 3.x context as OpenGL ES 2.0 (tests the 2.0 path)
};

struct Capabilities {
    int glesMajor = 2;
    int glesMinor = 0;
    bool srgbTextures = false;  // GLES 3 or EXT_sRGB
    bool mipmapSrgb = false;    // glGenerateMipmap on sRGB textures (GLES 3)
    bool anisotropic = false;
    int maxTextureSize = 0;
    std::string renderer;  // GL_RENDERER
    std::string version;   // GL_VERSION
};

struct FrameStats {
    std::uint32_t commands = 0;   // in the list
    std::uint32_t drawCalls = 0;  // glDrawElements issued
    std::uint32_t triangles = 0;
    std::uint32_t skipped = 0;  // hidden or fully transparent commands
    std::uint32_t stencilClears = 0;
    std::uint32_t uploads = 0;      // textures uploaded this frame
    std::uint32_t evictions = 0;    // textures evicted after this frame
    bool stencilMissing = false;    // stencil commands drawn unclipped: no stencil buffer
    std::size_t residentBytes = 0;  // texture memory after the frame
    std::size_t residentTextures = 0;
};

class Renderer {
public:
    // Compiles the shaders and queries the context; fails without 32-bit index support.
    static Result<std::unique_ptr<Renderer>> create(const RendererOptions& options = {});
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    // Clears the target to list.clearColor (and the stencil to 0), then draws the list.
    // Refuses an invalid list (scene::validate) before any GL call.
    Status draw(const scene::DrawList& list, const RenderTarget& target,
                Shading shading = Shading::Color);

    void evict(std::uint64_t key);  // drop one cached texture (its pixels are going away)
    // The pixels behind `key` changed (a camera preview): the next draw uploads them again,
    // into the same GPU texture when the size is unchanged (no allocation), else a new one.
    void refresh(std::uint64_t key);
    void evictAll();
    // The context cannot be made current any more (a display that failed): every GL object is
    // let go without a GL call (they go with their context) and the renderer holds nothing;
    // destroying it then makes no GL call either. Draw after this is refused.
    void abandon();

    const FrameStats& stats() const;
    const Capabilities& capabilities() const;
    bool cached(std::uint64_t key) const;

private:
    struct Impl;
    explicit Renderer(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace puppet::render
