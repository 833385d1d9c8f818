#pragma once

// What a frame draws, with no OpenGL in it: textured triangles in order, each command with its
// own transform and stencil use (spine-cpp's render commands). core/scene fills it, core/render
// draws it, tests inspect it. Its vectors keep their capacity across frames: after warm-up a
// frame allocates nothing.
//
// Colour rules (the renderer follows them exactly):
// - texture pixels are sRGB-encoded BGRA with straight alpha; the renderer premultiplies in
//   linear light once, at upload;
// - a command's fragment is texel (linear, premultiplied) * tint * opacity, blended "over"
//   (src + (1 - src.a) dst) in linear light, in list order, with no depth test.

#include <cstdint>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec4.hpp>

#include <puppet/base/Result.hpp>

namespace puppet::scene {

// A texture the renderer uploads once and caches by key (a rig's texture, the floor, a page).
struct TextureRef {
    // Take keys from newTextureKeys(): they are unique for the process's lifetime, so a rig
    // loaded at the address of an unloaded one can never hit the old one's cached texture.
    std::uint64_t key = 0;                 // never 0
    const std::uint8_t* pixels = nullptr;  // BGRA, straight alpha, sRGB, rows top to bottom.
                                           // Borrowed: read at the first draw that uses `key`
                                           // (and again only if the renderer evicted it).
    int width = 0;
    int height = 0;
    int stride = 0;       // bytes per row, >= 4 * width
    bool repeat = false;  // wrap (tiling) instead of clamping at the edges; use a power-of-two
                          // size for OpenGL ES 2.0 devices
};

struct Vertex {
    float x = 0, y = 0;  // model space of the command (character C coordinates for meshes)
    float u = 0, v = 0;  // texture coordinates, v down (row 0 at v = 0)
};

struct DrawCmd {
    std::uint32_t texture = 0;      // index into DrawList::textures
    std::uint32_t firstIndex = 0;   // into DrawList::indices (absolute vertex indices)
    std::uint32_t indexCount = 0;   // a multiple of 3 (triangles)
    std::uint32_t transform = 0;    // index into DrawList::transforms
    std::uint8_t stencilWrite = 0;  // non-zero: replace the stencil by this value where the
                                    // texture alpha >= 0.5; no colour output
    std::uint8_t stencilTest = 0;   // non-zero: draw only where the stencil equals this value
    bool clearStencil = false;      // clear the stencil to 0 before this command
    bool visible = true;            // false: skipped (a hidden part keeps its slot in the list)
    float opacity = 1.0f;
    glm::vec4 tint{1.0f};  // linear, premultiplied: multiplies the premultiplied texel
    std::uint32_t id = 0;  // who drew it (e.g. part id + 1); the colour of an ID render
};

// How much one frame may append at most (an actor's largest view and foot variant, every part
// and clip reference): reserving the sum once keeps later frames from allocating when a
// character turns to a larger mesh.
struct DrawSize {
    std::size_t textures = 0, vertices = 0, indices = 0, transforms = 0, commands = 0;
    DrawSize& operator+=(const DrawSize& o) {
        textures += o.textures;
        vertices += o.vertices;
        indices += o.indices;
        transforms += o.transforms;
        commands += o.commands;
        return *this;
    }
};

struct DrawList {
    glm::vec4 clearColor{1.0f, 1.0f, 1.0f, 1.0f};  // linear, premultiplied RGBA
    std::vector<TextureRef> textures;
    std::vector<Vertex> vertices;
    std::vector<std::uint32_t> indices;
    std::vector<glm::mat4> transforms;  // model -> clip space, one per group of commands
    std::vector<DrawCmd> commands;      // drawn in order, back to front

    // Grows the capacities to at least `size` (allocates only when they are smaller).
    void reserve(const DrawSize& size) {
        textures.reserve(size.textures);
        vertices.reserve(size.vertices);
        indices.reserve(size.indices);
        transforms.reserve(size.transforms);
        commands.reserve(size.commands);
    }

    void clear() {
        textures.clear();
        vertices.clear();
        indices.clear();
        transforms.clear();
        commands.clear();
    }

    // The index of `texture` in `textures`, appending it if its key is not there yet (several
    // characters sharing a rig share its textures).
    std::uint32_t addTexture(const TextureRef& texture) {
        for (std::size_t i = 0; i < textures.size(); ++i) {
            if (textures[i].key == texture.key) {
                return static_cast<std::uint32_t>(i);
            }
        }
        textures.push_back(texture);
        return static_cast<std::uint32_t>(textures.size() - 1);
    }

    std::uint32_t addTransform(const glm::mat4& modelToClip) {
        transforms.push_back(modelToClip);
        return static_cast<std::uint32_t>(transforms.size() - 1);
    }
};

// The first of `count` consecutive fresh texture keys (thread-safe, never 0, never reused).
std::uint64_t newTextureKeys(std::uint32_t count = 1);

// Checks every index and range of `list` (commands, textures, transforms, vertices) and that
// every number is finite, so that a bad list is refused with a message instead of reaching the
// GPU. O(commands + indices + vertices).
Status validate(const DrawList& list);

}  // namespace puppet::scene
