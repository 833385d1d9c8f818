#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>

#include <puppet/firmware/Painter.hpp>

namespace puppet::firmware {

namespace {

float linear(std::uint8_t c) {
    const float v = static_cast<float>(c) / 255.0f;
    return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}

}  // namespace

glm::vec4 tint(std::uint8_t r, std::uint8_t g, std::uint8_t b, float alpha) {
    return {linear(r) * alpha, linear(g) * alpha, linear(b) * alpha, alpha};
}

Rect fitRect(float width, float height, const Rect& r) {
    if (width <= 0 || height <= 0) {
        return r;
    }
    const float s = std::min(r.w / width, r.h / height);
    const float w = width * s, h = height * s;
    return {r.x + (r.w - w) / 2, r.y + (r.h - h) / 2, w, h};
}

void Painter::begin(scene::DrawList& list, int width, int height) {
    list_ = &list;
    width_ = width;
    height_ = height;
    // Pixels (x right, y down) -> clip space.
    glm::mat4 m(1.0f);
    m[0][0] = 2.0f / static_cast<float>(width);
    m[1][1] = -2.0f / static_cast<float>(height);
    m[3][0] = -1.0f;
    m[3][1] = 1.0f;
    transform_ = list.addTransform(m);
}

void Painter::emit(std::uint32_t texture, const scene::Vertex (&v)[4], const glm::vec4& t) {
    scene::DrawList& out = *list_;
    const auto base = static_cast<std::uint32_t>(out.vertices.size());
    for (const scene::Vertex& x : v) {
        out.vertices.push_back(x);
    }
    const auto first = static_cast<std::uint32_t>(out.indices.size());
    for (std::uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) {
        out.indices.push_back(base + i);
    }
    scene::DrawCmd cmd;
    cmd.texture = texture;
    cmd.transform = transform_;
    cmd.firstIndex = first;
    cmd.indexCount = 6;
    cmd.tint = t;
    out.commands.push_back(cmd);
}

void Painter::quad(const scene::TextureRef& tex, const Rect& r, const glm::vec4& t, glm::vec4 uv) {
    if (list_ == nullptr || t.a <= 0.0f || r.w <= 0 || r.h <= 0) {
        return;
    }
    const std::uint32_t ti = list_->addTexture(tex);
    const scene::Vertex v[4] = {{r.x, r.y, uv.x, uv.y},
                                {r.x + r.w, r.y, uv.z, uv.y},
                                {r.x + r.w, r.y + r.h, uv.z, uv.w},
                                {r.x, r.y + r.h, uv.x, uv.w}};
    emit(ti, v, t);
}

void Painter::rotated(const scene::TextureRef& tex, glm::vec2 c, float w, float h, float radians,
                      const glm::vec4& t) {
    if (list_ == nullptr || t.a <= 0.0f) {
        return;
    }
    const std::uint32_t ti = list_->addTexture(tex);
    const float cs = std::cos(radians), sn = std::sin(radians);
    auto at = [&](float dx, float dy, float u, float v) {
        return scene::Vertex{c.x + dx * cs - dy * sn, c.y + dx * sn + dy * cs, u, v};
    };
    const float hw = w / 2, hh = h / 2;
    const scene::Vertex v[4] = {at(-hw, -hh, 0, 0), at(hw, -hh, 1, 0), at(hw, hh, 1, 1),
                                at(-hw, hh, 0, 1)};
    emit(ti, v, t);
}

void Painter::line(const scene::TextureRef& white, glm::vec2 a, glm::vec2 b, float width,
                   const glm::vec4& t) {
    const glm::vec2 d = b - a;
    const float len = glm::length(d);
    if (list_ == nullptr || len <= 1e-3f || t.a <= 0.0f) {
        return;
    }
    const glm::vec2 n = glm::vec2(-d.y, d.x) / len * (width / 2);
    const std::uint32_t ti = list_->addTexture(white);
    const scene::Vertex v[4] = {{a.x + n.x, a.y + n.y, 0.5f, 0.5f},
                                {b.x + n.x, b.y + n.y, 0.5f, 0.5f},
                                {b.x - n.x, b.y - n.y, 0.5f, 0.5f},
                                {a.x - n.x, a.y - n.y, 0.5f, 0.5f}};
    emit(ti, v, t);
}

Rect Painter::fit(const scene::TextureRef& tex, const Rect& r, const glm::vec4& t) {
    const Rect f = fitRect(static_cast<float>(tex.width), static_cast<float>(tex.height), r);
    quad(tex, f, t);
    return f;
}

void Painter::outline(const scene::TextureRef& white, const glm::vec2 (&c)[4], float width,
                      const glm::vec4& t) {
    for (int i = 0; i < 4; ++i) {
        line(white, c[i], c[(i + 1) % 4], width, t);
    }
}

}  // namespace puppet::firmware
