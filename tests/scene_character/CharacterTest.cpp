// The per-character frame (spec 3.7-3.10, D1 at the character level, R11-R13): variant, ARAP
// with the joints as exact handles, part layers riding on the deformed mesh, render order, the
// draw list, the back texture on back-facing frames (R3), and no allocation per frame. On a
// hand-made stick rig.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <iterator>
#include <limits>
#include <memory>
#include <new>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <puppet/scene/Character.hpp>
#include <puppet/scene/CharacterParts.hpp>
#include <puppet/testing/Allocations.hpp>

#include "StickRig.hpp"

namespace puppet::scene {
namespace {

using glm::dvec2;
using glm::dvec3;
using retarget::Group;
using retarget::testing::at;
using retarget::testing::PosePoints;
constexpr double kPi = std::numbers::pi;

std::vector<PosePoints> wavingMotion(int frames, double turn = 0.5) {
    std::vector<PosePoints> out;
    for (int i = 0; i < frames; ++i) {
        const double t = i / 60.0;
        PosePoints p = retarget::testing::tPose();
        retarget::testing::setChain(p, Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftHand,
                                    {1, std::sin(2 * t), 0.3 * std::cos(t)}, 0.3,
                                    {std::cos(3 * t), 1, std::sin(3 * t)}, 0.27);
        retarget::testing::setChain(p, Joint::RightHip, Joint::RightKnee, Joint::RightFoot,
                                    {0, -1, 0.5 * std::sin(4 * t)}, 0.45,
                                    {0, -1, -0.6 * std::max(0.0, std::sin(4 * t))}, 0.42);
        p[at(Joint::Neck)] += dvec3(0.05 * std::sin(t), 0, 0);
        out.push_back(retarget::testing::yawed(p, turn * t, p[at(Joint::Hip)]));
    }
    return out;
}

// The model borrows the rig: build it in place.
struct Fixture {
    explicit Fixture(const testing::StickOptions& o = {}, int frames = 240, double turn = 0.5)
        : rig(testing::stickRig(o)),
          model(*CharacterModel::create(rig)),
          clip(retarget::testing::clipFrom(wavingMotion(frames, turn))),
          binding(*retarget::bindClip(clip)) {}
    rig::Rig rig;
    CharacterModel model;
    motion::Clip clip;
    retarget::ClipBinding binding;
};

dvec3 orbit(double yaw, const dvec3& focus) {
    return focus + dvec3(3.3 * std::sin(yaw), 1.0, 3.3 * std::cos(yaw));
}

TEST(CharacterModel, RefusesBrokenRigs) {
    const auto expectError = [](rig::Rig r, const char* what) {
        const auto m = CharacterModel::create(r);
        ASSERT_FALSE(m) << what;
        EXPECT_NE(m.error().message.find(what), std::string::npos) << m.error().message;
    };
    rig::Rig r = testing::stickRig();
    r.views[1].variants[0].mesh.triangles[3][1] = 999;
    expectError(r, "indexes a missing vertex");
    r = testing::stickRig();
    r.views[0].variants[0].arap = deform::ArapData();
    expectError(r, "no ARAP factorization");
    r = testing::stickRig();
    r.views[0].variants[0].mesh.triBone.pop_back();
    expectError(r, "labels do not match");
    r = testing::stickRig();
    r.views[0].variants[0].handleJoint[2] = 40;
    expectError(r, "handle 2 is out of range");
    r = testing::stickRig();
    r.views[0].parts[1].maskedAncestor = 1;
    expectError(r, "part layer 1");
    r = testing::stickRig();
    r.views[0].variants[0].textureBack = 9;
    expectError(r, "texture missing");
    r = testing::stickRig();
    r.views[0].variants.clear();
    expectError(r, "1 to 4 expected");
    r = testing::stickRig();
    r.views[0].joints[at(Joint::LeftHand)] = r.views[0].joints[at(Joint::LeftElbow)];
    expectError(r, "left_hand has length 0");
    // A damaged rig whose triangles all cover the whole figure: its point-location grid would
    // hold triangles x cells entries (gigabytes at the rig file's limits).
    r = testing::stickRig();
    {
        auto& m = r.views[0].variants[0].mesh;
        const auto extreme = [&](auto key) {
            return static_cast<std::uint32_t>(
                std::min_element(m.rest.begin(), m.rest.end(),
                                 [&](auto a, auto b) { return key(a) < key(b); }) -
                m.rest.begin());
        };
        const std::uint32_t left = extreme([](glm::dvec2 p) { return p.x; });
        const std::uint32_t right = extreme([](glm::dvec2 p) { return -p.x; });
        const std::uint32_t top = extreme([](glm::dvec2 p) { return -p.y; });
        for (int k = 0; k < 2000; ++k) {
            m.triangles.push_back({left, right, top});
            m.triBone.push_back(m.triBone[0]);
            m.triBoneDist.push_back(m.triBoneDist[0]);
            m.triSeg.push_back(m.triSeg[0]);
        }
    }
    expectError(r, "triangles overlap");
    ASSERT_TRUE(CharacterModel::create(testing::stickRig()));
}

// D1 at the character level: every handle vertex lands on its joint's FK position; and the
// mesh variant follows the feet.
TEST(Character, HandlesAreReachedAndVariantsFollowTheFeet) {
    testing::StickOptions o;
    o.orientedFeet = true;
    Fixture fx(o);
    Character c(fx.model);
    c.play(fx.clip, fx.binding);
    std::set<int> variants;
    for (int i = 0; i < 240; ++i) {
        const double t = i / 60.0;
        ASSERT_TRUE(c.advance(t));
        ASSERT_TRUE(c.update(orbit(0.8 * t, {0, 0, 0})));
        const auto& f = c.frame();
        const rig::Variant& v = c.variant();
        EXPECT_EQ(v.feet.dl, f.feet[0]);
        EXPECT_EQ(v.feet.dr, f.feet[1]);
        variants.insert(f.variant);
        const auto verts = c.vertices();
        ASSERT_EQ(verts.size(), v.mesh.rest.size());
        for (std::size_t h = 0; h < v.handleVertices.size(); ++h) {
            const dvec2 target = f.joints[static_cast<std::size_t>(v.handleJoint[h])];
            EXPECT_LT(glm::length(verts[v.handleVertices[h]] - target), 1e-9 * 420)
                << "handle " << h << " frame " << i;
        }
        // The hip joint shares the root's vertex: it must sit on the root too.
        EXPECT_LT(glm::length(verts[static_cast<std::size_t>(v.mesh.handle[at(Joint::Hip)])] -
                              f.joints[at(Joint::Hip)]),
                  1e-9 * 420);
    }
    EXPECT_GE(variants.size(), 2u) << "the knees point both ways during the motion";
}

// R13: every triangle exactly once; groups in the frame's order; limbs proximal/distal by depth;
// inside a bone far ends first; parts right after their attachment group. R3: the body is drawn
// with the variant's back texture exactly on back-facing frames.
TEST(Character, TrianglesAndPartsFollowTheRenderOrder) {
    Fixture fx;
    Character c(fx.model);
    c.play(fx.clip, fx.binding);
    DrawList list;
    int backFrames = 0, frontFrames = 0;
    for (int i = 0; i < 240; ++i) {
        const double t = i / 60.0;
        ASSERT_TRUE(c.advance(t));
        ASSERT_TRUE(c.update(orbit(1.3 * t, {0, 0, 0})));
        const auto& f = c.frame();
        const auto order = c.triangleOrder();
        const rig::Mesh& mesh = c.variant().mesh;
        ASSERT_EQ(order.size(), mesh.triangles.size());
        std::vector<int> seen(mesh.triangles.size(), 0);
        for (auto tri : order) {
            ++seen[tri];
        }
        EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int n) { return n == 1; }));
        const auto& starts = c.groupStarts();
        const auto& limbs = c.view().limbs;
        for (std::size_t slot = 0; slot < retarget::kGroupCount; ++slot) {
            const Group g = f.order.groups[slot];
            std::vector<std::uint8_t> bones;
            for (auto k = starts[slot]; k < starts[slot + 1]; ++k) {
                const auto tri = order[k];
                const auto bone = static_cast<Joint>(mesh.triBone[tri]);
                bones.push_back(mesh.triBone[tri]);
                if (g == Group::Trunk) {
                    for (const auto& limb : limbs) {
                        EXPECT_NE(bone, limb[1]);
                        EXPECT_NE(bone, limb[2]);
                    }
                } else {
                    const auto& limb = limbs[static_cast<std::size_t>(retarget::groupLimb(g))];
                    EXPECT_TRUE(bone == limb[1] || bone == limb[2]);
                }
                if (k > starts[slot] && mesh.triBone[order[k - 1]] == mesh.triBone[tri]) {
                    EXPECT_GE(mesh.triBoneDist[order[k - 1]], mesh.triBoneDist[tri]);
                }
            }
            if (g != Group::Trunk && !bones.empty()) {
                const auto& limb = limbs[static_cast<std::size_t>(retarget::groupLimb(g))];
                const bool proxFirst =
                    f.order.proximalFirst[static_cast<std::size_t>(retarget::groupLimb(g))];
                EXPECT_EQ(static_cast<Joint>(bones.front()), proxFirst ? limb[1] : limb[2]);
                EXPECT_EQ(static_cast<Joint>(bones.back()), proxFirst ? limb[2] : limb[1]);
            }
        }
        list.clear();
        ASSERT_TRUE(c.appendTo(list, glm::mat4(1.0f)));
        ASSERT_TRUE(validate(list)) << validate(list).error().message;
        // Commands: body groups (ids kBodyId + group) in the frame's order; the eye right after
        // the group owning its triangle, after the stencil write of its head.
        std::vector<std::uint32_t> ids;
        for (const auto& cmd : list.commands) {
            ids.push_back(cmd.id);
        }
        const auto eye = std::find(ids.begin(), ids.end(), 3u);
        ASSERT_NE(eye, ids.end());
        const auto& eyeCmd = list.commands[static_cast<std::size_t>(eye - ids.begin())];
        const auto& ref = list.commands[static_cast<std::size_t>(eye - ids.begin()) - 1];
        EXPECT_EQ(ref.stencilWrite, 1);
        EXPECT_TRUE(ref.clearStencil);
        EXPECT_EQ(eyeCmd.stencilTest, 1);
        // Every group has triangles in the stick rig, so each gets one body command, in the
        // frame's group order.
        std::vector<std::uint32_t> bodyIds;
        std::copy_if(ids.begin(), ids.end(), std::back_inserter(bodyIds),
                     [](std::uint32_t id) { return id >= kBodyId; });
        std::vector<std::uint32_t> wantIds;
        for (const Group g : f.order.groups) {
            wantIds.push_back(kBodyId + static_cast<std::uint32_t>(g));
        }
        EXPECT_EQ(bodyIds, wantIds) << "frame " << i;
        // R3: the variant's back texture on back-facing frames, its front texture otherwise.
        const rig::Variant& variant = c.variant();
        const std::uint64_t bodyKey =
            fx.model.texture(f.back ? variant.textureBack : variant.textureFront).key;
        ASSERT_NE(fx.model.texture(variant.textureBack).key,
                  fx.model.texture(variant.textureFront).key);
        for (const auto& cmd : list.commands) {
            if (cmd.id >= kBodyId) {
                EXPECT_EQ(list.textures[cmd.texture].key, bodyKey)
                    << "frame " << i << (f.back ? " (back-facing)" : " (facing the camera)");
            }
        }
        (f.back ? backFrames : frontFrames) += 1;
        // The eye's anchor, (-0.5, 215.5) moved by at most 6 px, lies on the neck quad or past
        // it, where it falls back to the nearest head-segment triangle, which is the neck quad
        // too: the neck bone is the trunk's, so the trunk owns the eye.
        const auto owner = static_cast<int>(Group::Trunk);
        EXPECT_EQ(c.parts()[1].group, owner) << "frame " << i;
        const auto ownerCmd =
            std::find(ids.begin(), ids.end(), kBodyId + static_cast<std::uint32_t>(owner));
        ASSERT_NE(ownerCmd, ids.end());
        ASSERT_LT(ownerCmd, eye) << "frame " << i;  // the loop below walks from one to the other
        for (auto it = ownerCmd + 1; it != eye - 1; ++it) {
            EXPECT_LT(*it, kBodyId) << "no other group between the eye and its owner";
        }
        EXPECT_EQ(eyeCmd.visible, !f.back) << "hide-on-back";
        EXPECT_EQ(ref.visible, !f.back);
    }
    EXPECT_GT(backFrames, 20) << "the orbit shows the back";
    EXPECT_GT(frontFrames, 20) << "and the front";
}

// R11: keyviews exact at pi/2 and 3 pi/2, the TRS midpoint at pi, continuous, monotone.
TEST(CharacterParts, KeyviewInterpolation) {
    glm::dmat3 left(1.0), right(1.0);
    left[2][0] = -6;
    left[2][1] = 1;
    right =
        glm::dmat3(glm::dvec3(std::cos(0.4) * 1.5, std::sin(0.4) * 1.5, 0),
                   glm::dvec3(-std::sin(0.4) * 0.8, std::cos(0.4) * 0.8, 0), glm::dvec3(6, -1, 1));
    using annotation::Translate;
    EXPECT_EQ(keyviewTransform(Translate::Smooth, left, right, kPi / 2, Dir::Left), left);
    EXPECT_EQ(keyviewTransform(Translate::Smooth, left, right, 3 * kPi / 2, Dir::Right), right);
    const glm::dmat3 mid = keyviewTransform(Translate::Smooth, left, right, kPi, Dir::Left);
    EXPECT_NEAR(mid[2][0], 0, 1e-12);
    EXPECT_NEAR(mid[2][1], 0, 1e-12);
    EXPECT_NEAR(std::atan2(mid[0][1], mid[0][0]), 0.2, 1e-12) << "half the rotation";
    EXPECT_NEAR(glm::length(glm::dvec2(mid[0][0], mid[0][1])), std::sqrt(1.5), 1e-12)
        << "geometric mean of the scales";
    EXPECT_EQ(keyviewTransform(Translate::None, left, right, 1.0, Dir::Left), glm::dmat3(1.0));
    // Continuity over the whole circle (including the view switches at 0 and pi) and monotone
    // motion of the translation on [pi/2, 3 pi/2].
    double prevX = -1e9;
    glm::dmat3 prev = keyviewTransform(Translate::Smooth, left, right, 0, Dir::Left);
    for (int i = 1; i <= 3600; ++i) {
        const double theta = 2 * kPi * i / 3600.0;
        const glm::dmat3 m = keyviewTransform(Translate::Smooth, left, right, theta, Dir::Left);
        for (int c = 0; c < 3; ++c) {
            for (int r = 0; r < 3; ++r) {
                EXPECT_NEAR(m[c][r], prev[c][r], 0.02);
            }
        }
        prev = m;
        if (theta >= kPi / 2 && theta <= 3 * kPi / 2) {
            EXPECT_GE(m[2][0], prevX);
            prevX = m[2][0];
        }
    }
    // Discrete: the view's own key.
    EXPECT_EQ(keyviewTransform(Translate::Discrete, left, right, 3.0, Dir::Left), left);
    EXPECT_EQ(keyviewTransform(Translate::Discrete, left, right, 3.0, Dir::Right), right);
    // The anchor-relative map.
    const glm::dmat3 a = anchoredMap(right, {10, 20});
    const dvec2 moved = apply(a, {10, 20});
    EXPECT_NEAR(moved.x, 16, 1e-12);
    EXPECT_NEAR(moved.y, 19, 1e-12);
}

TEST(CharacterParts, BarycentricsAndPolar) {
    double b[3];
    ASSERT_TRUE(barycentric({1, 1}, {0, 0}, {4, 0}, {0, 4}, b));
    EXPECT_NEAR(b[0], 0.5, 1e-15);
    EXPECT_NEAR(b[1], 0.25, 1e-15);
    EXPECT_NEAR(b[2], 0.25, 1e-15);
    closestBarycentric({5, 5}, {0, 0}, {4, 0}, {0, 4}, b);
    EXPECT_NEAR(b[1], 0.5, 1e-15);
    EXPECT_NEAR(b[2], 0.5, 1e-15);
    EXPECT_NEAR(b[0], 0, 1e-15);
    const double a = 0.7;
    const glm::dmat2 r(std::cos(a), std::sin(a), -std::sin(a), std::cos(a));
    const glm::dmat2 s(2.0, 0.3, 0.3, 0.5);  // symmetric positive: polar(R S) = R
    EXPECT_NEAR(polarAngle(r * s), a, 1e-12);
}

// The eye rides on the deformed neck: with the neck quad moved rigidly, the layer moves with it.
TEST(Character, PartsRideOnTheDeformedMesh) {
    Fixture fx;
    Character c(fx.model);
    c.play(fx.clip, fx.binding);
    for (int i = 0; i < 120; ++i) {
        const double t = i / 60.0;
        ASSERT_TRUE(c.advance(t));
        ASSERT_TRUE(c.update(orbit(0.9 * t, {0, 0, 0})));
        const auto& f = c.frame();
        const auto parts = c.parts();
        ASSERT_EQ(parts.size(), 2u);
        const PartState& eye = parts[1];
        const rig::Mesh& mesh = c.variant().mesh;
        ASSERT_GE(eye.triangle, 0);
        EXPECT_EQ(mesh.triBone[static_cast<std::size_t>(eye.triangle)], index(Joint::Neck))
            << "attached to the neck quad (directly or by the segment fallback)";
        // The neck quad is rigid between its two handles: the layer turns with the neck bone.
        const dvec2 bone = f.joints[at(Joint::Neck)] - f.joints[at(Joint::Torso)];
        const dvec2 rest = c.view().joints[at(Joint::Neck)] - c.view().joints[at(Joint::Torso)];
        const double turn = std::atan2(bone.y, bone.x) - std::atan2(rest.y, rest.x);
        EXPECT_NEAR(std::remainder(eye.rotation - turn, 2 * kPi), 0, 1e-9);
        // Its quad is the keyview-moved texture rectangle, rotated with the neck.
        const dvec2 e0 = eye.quad[1] - eye.quad[0];
        EXPECT_NEAR(glm::length(e0), 10, 1e-9);
        EXPECT_NEAR(std::remainder(std::atan2(e0.y, e0.x) - turn, 2 * kPi), 0, 1e-9);
        // The neck quad moves rigidly, so the layer's attach point is the moved anchor carried
        // by that rigid motion, on the mesh or (right keyview) past its outline.
        const dvec2 torsoRest = c.view().joints[at(Joint::Torso)];
        const dvec2 carried =
            f.joints[at(Joint::Torso)] +
            glm::dmat2(std::cos(turn), std::sin(turn), -std::sin(turn), std::cos(turn)) *
                (eye.anchor - torsoRest);
        EXPECT_LT(glm::length(eye.attach - carried), 1e-7) << "frame " << i;
        // Moved anchor = anchor + interpolated keyview translation.
        const double w = keyviewWeight(f.theta);
        EXPECT_NEAR(eye.anchor.x, -0.5 + (-6) * (1 - w) + 6 * w, 1e-9);
        EXPECT_EQ(eye.visible, !f.back);
    }
}

TEST(Character, APartMovedFarOffTheMeshIsHiddenNotACrash) {
    // A keyview that throws the eye 1e200 px away (or to a non-finite place): no triangle can
    // hold or be nearest to it, so the part is not drawn; the head and the rest still are.
    for (const double shift : {1e200, std::numeric_limits<double>::infinity()}) {
        rig::Rig r = testing::stickRig();
        for (auto& v : r.views) {
            v.parts[1].keyLeft[2][0] = shift;
            v.parts[1].keyRight[2][0] = shift;
        }
        auto model = CharacterModel::create(r);
        if (!model) {
            // Refused when the model is made: also fine, if the error says which part layer's
            // keyview is to blame (as the rig file does for a non-finite one).
            EXPECT_NE(model.error().message.find("part layer 1"), std::string::npos)
                << model.error().message;
            EXPECT_NE(model.error().message.find("keyview"), std::string::npos)
                << model.error().message;
            continue;
        }
        const motion::Clip clip = retarget::testing::clipFrom(wavingMotion(30, 0.5));
        const retarget::ClipBinding binding = *retarget::bindClip(clip);
        Character c(*model);
        c.play(clip, binding);
        for (int i = 0; i < 30; ++i) {
            ASSERT_TRUE(c.advance(i / 60.0));
            ASSERT_TRUE(c.update(orbit(0.2 * i, {0, 0, 0})));
            const auto parts = c.parts();
            ASSERT_EQ(parts.size(), 2u);
            EXPECT_FALSE(parts[1].visible) << "shift " << shift << ", frame " << i;
            EXPECT_GE(parts[0].triangle, 0);
        }
    }
}

TEST(Character, DrawListTransformMapsThePlaneToTheWorld) {
    Fixture fx;
    CharacterOptions o;
    o.start = {1.5, 0, -2};
    Character c(fx.model, o);
    c.play(fx.clip, fx.binding);
    ASSERT_TRUE(c.advance(0.5));
    ASSERT_TRUE(c.update({4, 1, 3}));
    const auto& f = c.frame();
    const glm::dmat4 m = c.modelMatrix();
    const glm::dvec4 origin = m * glm::dvec4(0, 0, 0, 1);
    EXPECT_NEAR(glm::length(dvec3(origin) - f.root), 0, 1e-12);
    const glm::dvec4 x = m * glm::dvec4(100, 50, 0, 1);
    EXPECT_NEAR(glm::length(dvec3(x) - (f.root + f.kappa * (100.0 * f.s + 50.0 * f.up))), 0, 1e-12);
    glm::mat4 vp(1.0f);
    vp[0][0] = 2.0f;
    DrawList list;
    ASSERT_TRUE(c.appendTo(list, vp));
    ASSERT_EQ(list.transforms.size(), 1u);
    const glm::mat4 expected = vp * glm::mat4(m);
    for (int col = 0; col < 4; ++col) {
        for (int row = 0; row < 4; ++row) {
            EXPECT_FLOAT_EQ(list.transforms[0][col][row], expected[col][row]);
        }
    }
    EXPECT_EQ(list.vertices.size(), c.vertices().size() + 8) << "mesh, eye quad, head quad";
    EXPECT_EQ(list.vertices[3].x, static_cast<float>(c.vertices()[3].x));
    // Two characters sharing the model share its textures.
    ASSERT_TRUE(c.appendTo(list, vp));
    EXPECT_EQ(list.textures.size(), 3u) << "front or back, head, eye";
    EXPECT_EQ(list.transforms.size(), 2u);
    EXPECT_TRUE(validate(list));
}

TEST(Character, AblationsAndBadUse) {
    Fixture fx;
    Character c(fx.model);
    EXPECT_FALSE(c.advance(0)) << "no clip";
    c.play(fx.clip, fx.binding);
    EXPECT_FALSE(c.update({0, 1, 3})) << "update before advance";
    DrawList list;
    EXPECT_FALSE(c.appendTo(list, glm::mat4(1.0f))) << "append before update";
    EXPECT_FALSE(c.advance(std::nan("")));
    CharacterOptions o;
    o.retarget.viewDependent = false;
    Character flat(fx.model, o);
    flat.play(fx.clip, fx.binding);
    for (int i = 0; i < 60; ++i) {
        ASSERT_TRUE(flat.advance(i / 60.0));
        ASSERT_TRUE(flat.update(orbit(i * 0.1, {0, 0, 0})));
        EXPECT_FALSE(flat.frame().back);
        EXPECT_TRUE(flat.parts()[1].visible);
        EXPECT_NEAR(flat.parts()[1].anchor.x, -0.5, 1e-9)
            << "Smooth parts at the drawing (w = 1/2)";
    }
}

// Nothing is allocated per frame after warm-up, for one character or many sharing a model.
TEST(Character, NoAllocationPerFrame) {
    Fixture fx;
    std::vector<Character> chars;
    chars.reserve(8);
    for (int k = 0; k < 8; ++k) {
        CharacterOptions o;
        o.start = {k * 1.1 - 4, 0, 0};
        o.clipOffset = 0.37 * k;
        chars.emplace_back(fx.model, o);
        chars.back().play(fx.clip, fx.binding);
    }
    DrawList list;
    const auto frame = [&](int i) {
        list.clear();
        for (auto& c : chars) {
            const double t = i / 60.0;
            ASSERT_TRUE(c.advance(t));
            ASSERT_TRUE(c.update(orbit(0.7 * t, {0, 0, 0})));
            ASSERT_TRUE(c.appendTo(list, glm::mat4(1.0f)));
        }
    };
    for (int i = 0; i < 10; ++i) {
        frame(i);
    }
    {
        const puppet::testing::CountAllocations probe;
        auto p = std::make_unique<int>(1);
        EXPECT_EQ(probe.count(), 1u) << "the counter sees allocations";
    }
    const puppet::testing::CountAllocations count;
    for (int i = 10; i < 400; ++i) {
        frame(i);
    }
    EXPECT_EQ(count.count(), 0u);
}

}  // namespace
}  // namespace puppet::scene

namespace puppet::scene {
namespace {

// Story mode: the page sits where the drawing's rest pose covers its own footprint.
TEST(Character, StoryPageUnderTheRestPose) {
    rig::Rig r = testing::stickRig();
    Fixture plain;
    EXPECT_EQ(Character(plain.model).storyPage(), nullptr) << "no background, no page";
    r.background = 0;
    auto model = CharacterModel::create(r);
    ASSERT_TRUE(model);
    CharacterOptions o;
    o.start = {2, 0, 0};
    Character c(*model, o);
    const StoryPage* page = c.storyPage();
    ASSERT_NE(page, nullptr);
    const double kappa = 1.0 / r.heightPx;
    const double rootY = kappa * model->figure().groundPx;
    // Drawing px x in [-0.5, 399.5], y in [-0.5, 499.5]; the root pixel (200, 250) at the start.
    EXPECT_NEAR(page->worldMin.x, 2 + kappa * (-200.5), 1e-12);
    EXPECT_NEAR(page->worldMax.x, 2 + kappa * 199.5, 1e-12);
    EXPECT_NEAR(page->worldMax.y, rootY + kappa * 250.5, 1e-12);
    EXPECT_NEAR(page->worldMin.y, rootY - kappa * 249.5, 1e-12);
    EXPECT_EQ(page->texture.key, model->texture(0).key);
    // The character's first frame stands on that spot.
    const motion::Clip clip = retarget::testing::clipFrom({retarget::testing::tPose()});
    const auto binding = *retarget::bindClip(clip);
    c.play(clip, binding);
    const auto pose = c.advance(0);
    ASSERT_TRUE(pose);
    EXPECT_NEAR(pose->root.x, 2, 1e-12);
    EXPECT_NEAR(pose->root.y, rootY, 1e-12);
    EXPECT_NEAR(pose->lift, 0, 1e-12);
}

}  // namespace
}  // namespace puppet::scene

namespace puppet::scene {
namespace {

// Spec 3.9.4 with a segment as the reference: its triangles and its child segments' go into the
// stencil.
TEST(Character, SegmentEnclosureCoversChildSegments) {
    rig::Rig r = testing::stickRig();
    r.segments = {{testing::kHeadSegment, -1}, {8, testing::kHeadSegment}, {9, -1}};
    std::size_t expected = 0;
    for (auto& view : r.views) {
        auto& mesh = view.variants[0].mesh;
        int neck = 0;
        expected = 0;
        for (std::size_t t = 0; t < mesh.triSeg.size(); ++t) {
            if (mesh.triSeg[t] == testing::kHeadSegment && neck++ == 1) {
                mesh.triSeg[t] = 8;  // a child segment of the head
            } else if (mesh.triBone[t] == index(Joint::Torso)) {
                mesh.triSeg[t] = 9;  // another segment: not in the reference
            }
            expected += r.segmentWithin(mesh.triSeg[t], testing::kHeadSegment) ? 1u : 0u;
        }
        view.parts[1].maskedAncestor = -1;
        view.parts[1].enclosingSegment = testing::kHeadSegment;
    }
    ASSERT_EQ(expected, 2u);
    auto model = CharacterModel::create(r);
    ASSERT_TRUE(model);
    const motion::Clip clip = retarget::testing::clipFrom({retarget::testing::tPose()});
    const auto binding = *retarget::bindClip(clip);
    Character c(*model);
    c.play(clip, binding);
    ASSERT_TRUE(c.advance(0));
    ASSERT_TRUE(c.update({0, 1, 3}));
    DrawList list;
    ASSERT_TRUE(c.appendTo(list, glm::mat4(1.0f)));
    int refs = 0;
    for (const auto& cmd : list.commands) {
        if (cmd.stencilWrite) {
            ++refs;
            EXPECT_EQ(cmd.indexCount, 3 * expected);
            EXPECT_EQ(cmd.texture, list.commands.front().texture) << "the body texture";
        }
    }
    EXPECT_EQ(refs, 1);
}

}  // namespace
}  // namespace puppet::scene

namespace puppet::scene {
namespace {

// Characters are stage actors: the stage advances them, then each appends itself.
TEST(Character, PlaysOnAStage) {
    Fixture fx;
    std::vector<std::unique_ptr<Character>> cast;
    StageOptions so;
    so.camera.kind = CameraRig::Kind::Orbit;
    so.camera.orbitSeconds = 4;
    Stage stage(so);
    for (std::size_t k = 0; k < 3; ++k) {
        CharacterOptions o;
        o.start = Stage::spot(k, 3);
        cast.push_back(std::make_unique<Character>(fx.model, o));
        cast.back()->play(fx.clip, fx.binding);
        stage.add(*cast.back());
    }
    DrawList list;
    for (int i = 0; i < 120; ++i) {
        ASSERT_TRUE(stage.frame(i / 60.0, 320, 240, list));
        ASSERT_TRUE(validate(list));
        int bodies = 0;
        for (const auto& cmd : list.commands) {
            bodies += cmd.id >= kBodyId && cmd.id < kBodyId + retarget::kGroupCount ? 1 : 0;
        }
        EXPECT_EQ(bodies, 3 * retarget::kGroupCount);
        // The retargeting saw the stage camera.
        const dvec3 toCam = stage.camera().position - cast[0]->frame().root;
        EXPECT_NEAR(glm::dot(glm::normalize(dvec3(toCam.x, 0, toCam.z)), cast[0]->frame().normal),
                    1, 1e-9);
    }
}

TEST(Character, TheStageReservesTheLargestFrameOfEveryCharacterAtOnce) {
    // Views and foot variants are meshed apart and differ in size: the first turn to a larger
    // one must not reallocate the draw list inside a frame.
    Fixture fx;
    std::vector<std::unique_ptr<Character>> cast;
    Stage stage{StageOptions{}};
    DrawSize want;
    for (int k = 0; k < 3; ++k) {
        cast.push_back(std::make_unique<Character>(fx.model));
        cast.back()->play(fx.clip, fx.binding);
        stage.add(*cast.back());
        want += cast.back()->drawSize();
    }
    std::size_t largest = 0;
    for (const auto& view : fx.rig.views) {
        for (const auto& v : view.variants) {
            largest = std::max(largest, v.mesh.rest.size());
        }
    }
    EXPECT_GE(cast[0]->drawSize().vertices, largest);
    DrawList list;
    ASSERT_TRUE(stage.frame(0, 320, 240, list));
    EXPECT_GE(list.vertices.capacity(), want.vertices);
    EXPECT_GE(list.indices.capacity(), want.indices);
    EXPECT_GE(list.commands.capacity(), want.commands);
    const auto* data = list.vertices.data();
    for (int i = 1; i < 60; ++i) {
        ASSERT_TRUE(stage.frame(i / 30.0, 320, 240, list));
    }
    EXPECT_EQ(list.vertices.data(), data) << "the vertices were reallocated";
}

TEST(Character, ACharacterOffTheStageIsLeftOutNotTheWholeFrame) {
    // A root past float range (a clip whose loops carried it away) made a transform of inf: the
    // renderer refused the whole draw list, every character with it, and the Stage saw no failure.
    Fixture fx;
    StageOptions so;
    so.skipFailingActors = true;
    Stage stage(so);
    std::vector<std::unique_ptr<Character>> cast;
    for (const dvec3 start : {dvec3(0.0), dvec3(1e39, 0, 0), dvec3(std::nan(""), 0, 0)}) {
        CharacterOptions o;
        o.start = start;
        cast.push_back(std::make_unique<Character>(fx.model, o));
        cast.back()->play(fx.clip, fx.binding);
        stage.add(*cast.back());
    }
    DrawList list;
    for (int i = 0; i < 10; ++i) {
        ASSERT_TRUE(stage.frame(i / 60.0, 320, 240, list));
        ASSERT_TRUE(validate(list)) << validate(list).error().message;
        ASSERT_EQ(stage.failures().size(), 2u);
        EXPECT_NE(stage.failures()[0].error.message.find("left the stage"), std::string::npos)
            << stage.failures()[0].error.message;
        int bodies = 0;
        for (const auto& cmd : list.commands) {
            bodies += cmd.id >= kBodyId && cmd.id < kBodyId + retarget::kGroupCount ? 1 : 0;
        }
        EXPECT_EQ(bodies, retarget::kGroupCount) << "the character on the stage is drawn";
    }
}

}  // namespace
}  // namespace puppet::scene
