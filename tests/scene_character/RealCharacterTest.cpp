// The whole per-character frame on real data: char1 of the predecessor, imported and rigged,
// playing the real clips under an orbiting camera: handles reached exactly every frame (D1),
// drawn bones at their rest lengths, every triangle drawn exactly once in group order (R13), and
// a draw list the renderer accepts; the projection planes turn at the limit of their stage-time
// rate where they are limited.

#include <array>
#include <cmath>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <puppet/annotation/ImportAd.hpp>
#include <puppet/motion/Bvh.hpp>
#include <puppet/motion/ClipBuilder.hpp>
#include <puppet/rig/Build.hpp>
#include <puppet/scene/Character.hpp>
#include <puppet/testing/TestData.hpp>

namespace puppet::scene {
namespace {

void playClip(const char* clipPath, double orbitRate, bool planesLimited) {
    PUPPET_REQUIRE_DATA(charDir, "animated-drawings/characters/char1");
    PUPPET_REQUIRE_DATA(bvhPath, clipPath);
    auto ann = annotation::importAnimatedDrawings(charDir);
    ASSERT_TRUE(ann) << ann.error().message;
    auto r = rig::build(*ann);
    ASSERT_TRUE(r) << r.error().message;
    auto model = CharacterModel::create(*r);
    ASSERT_TRUE(model) << model.error().message;
    auto bvh = motion::loadBvh(bvhPath);
    ASSERT_TRUE(bvh) << bvh.error().message;
    auto clip = motion::buildClip(*bvh);
    ASSERT_TRUE(clip) << clip.error().message;
    const auto binding = retarget::bindClip(*clip);
    ASSERT_TRUE(binding);
    Character c(*model);
    c.play(*clip, *binding);
    DrawList list;
    double worstHandle = 0, worstBone = 0, worstTurn = 0;
    int bad = 0, limited = 0;
    std::array<glm::dvec3, kLimbCount> prevNormal{};
    glm::dvec3 prevVc(0.0);
    const double maxTurn = retarget::PlaneParams{}.turnRate * clip->frameTime;
    for (std::uint32_t i = 0; i < clip->frameCount; ++i) {
        const double t = i * clip->frameTime;
        auto pose = c.advance(t);
        ASSERT_TRUE(pose);
        const double yaw = orbitRate * t;
        ASSERT_TRUE(
            c.update(pose->root + glm::dvec3(3.3 * std::sin(yaw), 0.95, 3.3 * std::cos(yaw))));
        const auto& f = c.frame();
        // The planes' history turns with the character plane (about the vertical, as the
        // camera orbits): a limited plane turns by the rate from where it was carried to.
        const double swing = std::atan2(glm::cross(prevVc, f.normal).y, glm::dot(prevVc, f.normal));
        const double cs = std::cos(swing), sn = std::sin(swing);
        for (std::size_t y = 0; y < kLimbCount; ++y) {
            if (f.plane[y].limited) {
                ++limited;
                const glm::dvec3& q = prevNormal[y];
                const glm::dvec3 carried(cs * q.x + sn * q.z, q.y, -sn * q.x + cs * q.z);
                const double turn = retarget::sphereDistance(f.plane[y].n, carried);
                worstTurn = std::max(worstTurn, std::abs(turn - maxTurn));
            }
            prevNormal[y] = f.plane[y].n;
        }
        prevVc = f.normal;
        const rig::Variant& v = c.variant();
        for (std::size_t h = 0; h < v.handleVertices.size(); ++h) {
            worstHandle = std::max(
                worstHandle, glm::length(c.vertices()[v.handleVertices[h]] -
                                         f.joints[static_cast<std::size_t>(v.handleJoint[h])]));
        }
        const auto& rest = c.view().joints;
        for (int j = 2; j < kJointCount; ++j) {
            const auto ju = static_cast<std::size_t>(j);
            const auto p = static_cast<std::size_t>(kJointParent[ju]);
            const double l = glm::length(rest[ju] - rest[p]);
            worstBone =
                std::max(worstBone, std::abs(glm::length(f.joints[ju] - f.joints[p]) - l) / l);
        }
        std::vector<int> seen(v.mesh.triangles.size(), 0);
        for (const auto tri : c.triangleOrder()) {
            ++seen[tri];
        }
        for (const int n : seen) {
            bad += n != 1 ? 1 : 0;
        }
        list.clear();
        ASSERT_TRUE(c.appendTo(list, glm::mat4(1.0f)));
        ASSERT_TRUE(validate(list)) << validate(list).error().message;
        ASSERT_EQ(list.indices.size(), 3 * v.mesh.triangles.size()) << "char1 has no parts";
    }
    EXPECT_LT(worstHandle, 1e-9 * r->heightPx);
    EXPECT_LT(worstBone, 1e-9);
    EXPECT_EQ(bad, 0);
    EXPECT_LT(worstTurn, 1e-9) << "a limited plane turns by the rate times the stage time step";
    if (planesLimited) {
        EXPECT_GT(limited, 0) << "the turn limit sees the stage time";
    }
    ::testing::Test::RecordProperty("worst_handle_px", std::to_string(worstHandle));
    ::testing::Test::RecordProperty("limited_plane_steps", std::to_string(limited));
}

TEST(RealCharacter, Char1Dab) {
    playClip("animated-drawings/bvh/fair1/dab.bvh", 0.8, false);
}
TEST(RealCharacter, Char1TurningWalk) {
    playClip("motion/fair-kids/8yr_old_walk.bvh", 0.0, true);
}

}  // namespace
}  // namespace puppet::scene
