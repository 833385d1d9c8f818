#pragma once

// A hand-made 2.5D rig for the character tests: the synthetic stick figure of the retargeting
// tests with one thin quad (2 triangles) along each bone, the joints as shared vertices and ARAP
// handles, solid-colour textures and, optionally, a head layer with an enclosed, hide-on-back
// eye that translates between the keyviews (and, with `pupil`, a pupil enclosed in the eye).

#include <array>
#include <cstdint>
#include <vector>

#include <glm/geometric.hpp>
#include <opencv2/core.hpp>

#include <puppet/deform/Arap.hpp>
#include <puppet/rig/Rig.hpp>

#include "../retarget/Synthetic.hpp"

namespace puppet::scene::testing {

inline constexpr int kHeadSegment = 7;

struct StickOptions {
    bool parts = true;
    bool pupil = false;         // a third layer riding on the eye, enclosed in it
    bool orientedFeet = false;  // 4 variants (both feet oriented)
    double width = 12;          // quad width, px
};

inline cv::Mat4b solid(int w, int h, cv::Vec4b bgra) {
    return cv::Mat4b(h, w, bgra);
}

inline rig::Variant stickVariant(const std::array<glm::dvec2, kJointCount>& rest, double width,
                                 rig::FootKey feet) {
    rig::Variant v;
    v.feet = feet;
    v.textureFront = 0;
    v.textureBack = 1;
    rig::Mesh& m = v.mesh;
    std::array<std::uint32_t, kJointCount> vertexOf{};
    for (int j = 0; j < kJointCount; ++j) {
        if (j == index(Joint::Hip)) {
            vertexOf[static_cast<std::size_t>(j)] = vertexOf[0];  // root and hip share a vertex
            continue;
        }
        vertexOf[static_cast<std::size_t>(j)] = static_cast<std::uint32_t>(m.rest.size());
        m.rest.push_back(rest[static_cast<std::size_t>(j)]);
    }
    for (int j = 0; j < kJointCount; ++j) {
        m.handle[static_cast<std::size_t>(j)] =
            static_cast<std::int32_t>(vertexOf[static_cast<std::size_t>(j)]);
    }
    for (int j = 2; j < kJointCount; ++j) {  // every bone but root -> hip
        const auto ju = static_cast<std::size_t>(j);
        const auto p = static_cast<std::size_t>(kJointParent[ju]);
        const glm::dvec2 a = rest[p], b = rest[ju];
        const glm::dvec2 d = glm::normalize(b - a);
        const glm::dvec2 n(-d.y, d.x);
        const auto i0 = vertexOf[p], i1 = vertexOf[ju];
        const auto i2 = static_cast<std::uint32_t>(m.rest.size());
        m.rest.push_back(b + width * n);
        m.rest.push_back(a + width * n);
        m.triangles.push_back({i0, i1, i2});
        m.triangles.push_back({i0, i2, i2 + 1});
        for (int k = 0; k < 2; ++k) {
            m.triBone.push_back(static_cast<std::uint8_t>(j));
            m.triBoneDist.push_back(k == 0 ? 2.0f : 7.0f);
            m.triSeg.push_back(
                static_cast<std::int16_t>(j == index(Joint::Neck) ? kHeadSegment : -1));
        }
    }
    for (const auto& p : m.rest) {  // drawing px 400 x 500, root at (200, 250)
        m.uv.emplace_back(static_cast<float>((p.x + 200) / 400),
                          static_cast<float>((250 - p.y) / 500));
    }
    for (std::size_t j = 0; j < kJointCount; ++j) {
        if (j == static_cast<std::size_t>(index(Joint::Hip))) {
            continue;
        }
        v.handleVertices.push_back(vertexOf[j]);
        v.handleJoint.push_back(static_cast<std::int8_t>(j));
    }
    auto arap = deform::precompute(m.rest, m.triangles, v.handleVertices);
    if (arap) {
        v.arap = std::move(*arap);
    }
    return v;
}

inline rig::Rig stickRig(const StickOptions& o = {}) {
    rig::Rig r;
    r.name = "stick";
    r.imageSize = cv::Size(400, 500);
    r.rootPx = {200, 250};
    r.heightPx = 420;
    r.legLengthPx = std::hypot(5.0, 85.0) + std::hypot(5.0, 90.0);
    r.textures.push_back({solid(64, 64, {40, 80, 200, 255}), {0, 0}});       // 0 front
    r.textures.push_back({solid(64, 64, {90, 90, 90, 255}), {0, 0}});        // 1 back
    r.textures.push_back({solid(60, 50, {200, 200, 200, 255}), {170, 10}});  // 2 head layer
    r.textures.push_back({solid(10, 10, {0, 0, 0, 255}), {195, 30}});        // 3 eye
    if (o.parts && o.pupil) {
        r.textures.push_back({solid(4, 6, {0, 200, 250, 255}), {201, 32}});  // 4 pupil
    }
    rig::View v;
    v.side = Dir::Left;
    v.rootPx = r.rootPx;
    v.joints = retarget::testing::figureRest();
    v.limbs = retarget::testing::frontLimbs();
    if (o.orientedFeet) {
        for (Dir dl : {Dir::Left, Dir::Right}) {
            for (Dir dr : {Dir::Left, Dir::Right}) {
                v.variants.push_back(stickVariant(v.joints, o.width, {dl, dr}));
            }
        }
    } else {
        v.variants.push_back(stickVariant(v.joints, o.width, {}));
    }
    if (o.parts) {
        rig::PartLayer head;  // a static, masked group: the eye's clip reference
        head.partId = 1;
        head.texture = 2;
        head.anchor = {-0.5, 215.5};  // C of the head texture's centre
        head.attachSegment = kHeadSegment;
        head.depth = 0;
        v.parts.push_back(head);
        rig::PartLayer eye;
        eye.partId = 2;
        eye.parentLayer = 0;
        eye.maskedAncestor = 0;
        eye.texture = 3;
        eye.anchor = {-0.5, 215.5};  // the eye texture's centre: inside the neck quad
        eye.translate = annotation::Translate::Smooth;
        eye.enclosed = true;
        eye.hideOnBack = true;
        eye.drawn = true;
        eye.depth = 1;
        eye.keyLeft = glm::dmat3(1.0);
        eye.keyLeft[2][0] = -6;
        eye.keyRight = glm::dmat3(1.0);
        eye.keyRight[2][0] = 6;
        eye.attachSegment = kHeadSegment;
        v.parts.push_back(eye);
        if (o.pupil) {
            rig::PartLayer pupil;  // texture 4, on the eye's right half
            pupil.partId = 3;
            pupil.parentLayer = 1;
            pupil.maskedAncestor = 1;
            pupil.texture = 4;
            pupil.anchor = {-0.5, 215.5};
            pupil.enclosed = true;
            pupil.hideOnBack = true;
            pupil.drawn = true;
            pupil.depth = 2;
            pupil.keyLeft = glm::dmat3(1.0);
            pupil.keyRight = glm::dmat3(1.0);
            pupil.attachSegment = kHeadSegment;
            v.parts.push_back(pupil);
        }
    }
    r.views[0] = v;
    v.side = Dir::Right;
    r.views[1] = v;
    r.viewsShared = true;
    return r;
}

}  // namespace puppet::scene::testing
