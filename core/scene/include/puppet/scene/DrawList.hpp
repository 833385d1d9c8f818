#pragma once

// What a frame draws, with no OpenGL in it: textured triangles in order, each command with its
// own transform and stencil use (spine-cpp's render commands). core/scene fills it, core/render
// draws it, tests inspect it. Its vectors keep their capacity across frames: after warm-up a
// frame allocates nothing.

#include <cstdint>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec4.hpp>

namespace puppet::scene {

// A texture the renderer uploads once and caches by key (a rig's texture, the floor, an icon).
struct TextureRef {
    std::uint64_t key = 0;              // stable for the lifetime of the pixels; never 0
    const std::uint8_t* pixels = nullptr;  // BGRA, straight alpha, rows top to bottom
    int width = 0;
    int height = 0;
    int stride = 0;  // bytes per row
};

struct Vertex {
    float x = 0, y = 0;  // model space of the command (character C coordinates for meshes)
    float u = 0, v = 0;  // texture coordinates, v down (row 0 at v = 0)
};

struct DrawCmd {
    std::uint32_t texture = 0;     // index into DrawList::textures
    std::uint32_t firstIndex = 0;  // into DrawList::indices (absolute vertex indices)
    std::uint32_t indexCount = 0;
    std::uint32_t transform = 0;   // index into DrawList::transforms
    std::uint8_t stencilWrite = 0; // non-zero: write this value where texture alpha >= 0.5,
                                   // no colour output
    std::uint8_t stencilTest = 0;  // non-zero: draw only where the stencil equals this value
    bool clearStencil = false;     // clear the stencil to 0 before this command
    float opacity = 1.0f;
    glm::vec4 tint{1.0f};          // multiplies the texture colour (premultiplied)
};

struct DrawList {
    glm::vec4 clearColor{1.0f, 1.0f, 1.0f, 1.0f};  // linear RGBA
    std::vector<TextureRef> textures;
    std::vector<Vertex> vertices;
    std::vector<std::uint32_t> indices;
    std::vector<glm::mat4> transforms;  // model -> clip space, one per group of commands
    std::vector<DrawCmd> commands;      // drawn in order, back to front

    void clear() {
        textures.clear();
        vertices.clear();
        indices.clear();
        transforms.clear();
        commands.clear();
    }
};

}  // namespace puppet::scene
