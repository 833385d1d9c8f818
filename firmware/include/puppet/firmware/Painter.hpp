#pragma once

// Screen-space drawing for the kiosk's interface on top of (or instead of) a stage: textured
// quads, rotated quads, lines and discs in logical display pixels (x right, y down), appended
// to a scene::DrawList. begin() adds one transform for the whole layer; after the list has
// warmed up nothing here allocates.

#include <cstdint>

#include <glm/vec2.hpp>
#include <glm/vec4.hpp>

#include <puppet/scene/DrawList.hpp>

namespace puppet::firmware {

// sRGB bytes -> the linear, premultiplied tint DrawCmd expects.
glm::vec4 tint(std::uint8_t r, std::uint8_t g, std::uint8_t b, float alpha = 1.0f);

struct Rect {
    float x = 0, y = 0, w = 0, h = 0;
    bool contains(float px, float py) const {
        return px >= x && px < x + w && py >= y && py < y + h;
    }
    glm::vec2 center() const { return {x + w / 2, y + h / 2}; }
};

class Painter {
public:
    // Starts a layer over a width x height screen: appends its transform to `list`.
    void begin(scene::DrawList& list, int width, int height);

    // The whole texture (or `uv` of it: u0, v0, u1, v1) stretched over `r`.
    void quad(const scene::TextureRef& tex, const Rect& r, const glm::vec4& tint,
              glm::vec4 uv = {0, 0, 1, 1});
    // A quad of size w x h centred at c, rotated by `radians` (clockwise on screen).
    void rotated(const scene::TextureRef& tex, glm::vec2 c, float w, float h, float radians,
                 const glm::vec4& tint);
    // A line of `width` px with flat ends (drawn with `white`).
    void line(const scene::TextureRef& white, glm::vec2 a, glm::vec2 b, float width,
              const glm::vec4& tint);
    // A texture fitted inside `r` keeping its aspect ratio; returns where it went.
    Rect fit(const scene::TextureRef& tex, const Rect& r, const glm::vec4& tint);
    // The four sides of a quadrilateral (a page outline).
    void outline(const scene::TextureRef& white, const glm::vec2 (&corners)[4], float width,
                 const glm::vec4& tint);

    int width() const { return width_; }
    int height() const { return height_; }

private:
    void emit(std::uint32_t texture, const scene::Vertex (&v)[4], const glm::vec4& tint);

    scene::DrawList* list_ = nullptr;
    std::uint32_t transform_ = 0;
    int width_ = 0, height_ = 0;
};

// Where a width x height image goes inside `r`, aspect kept, centred.
Rect fitRect(float width, float height, const Rect& r);

}  // namespace puppet::firmware
