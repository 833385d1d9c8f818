#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <puppet/motion/ClipBuilder.hpp>
#include <puppet/motion/ClipFile.hpp>
#include <puppet/testing/ScratchDir.hpp>

#include "Synthetic.hpp"

namespace puppet::motion {
namespace {

using testing::conventionNames;
using testing::Names;
using testing::Options;
using testing::syntheticBvh;

Clip build(const std::string& text, const MappingFile* file = nullptr) {
    auto b = parseBvh(text);
    EXPECT_TRUE(b) << (b ? "" : b.error().message);
    if (!b) {
        return {};
    }
    BuildOptions options;
    options.mapping = file;
    options.name = "test";
    auto c = buildClip(*b, options);
    EXPECT_TRUE(c) << (c ? "" : c.error().message);
    return c ? *c : Clip{};
}

glm::vec3 at(const Clip& c, std::uint32_t f, Joint j) {
    return c.frame(f)[static_cast<std::size_t>(index(j))];
}

const Names& fair() {
    static const Names n = conventionNames().front();
    return n;
}

TEST(ClipBuilder, NormalizesToMetresYUpFacingPlusZOnTheGround) {
    const Clip c = build(syntheticBvh(fair()));
    ASSERT_EQ(c.frameCount, 12u);
    ASSERT_EQ(c.points.size(), 12u * kClipPoints);
    EXPECT_DOUBLE_EQ(c.frameTime, 0.0333333);
    EXPECT_EQ(c.info.name, "test");
    EXPECT_EQ(c.info.convention, "fair");
    EXPECT_EQ(c.info.upAxis, 'Y');
    EXPECT_FALSE(c.info.upNegative);
    EXPECT_EQ(c.info.unitName, "cm");
    EXPECT_DOUBLE_EQ(c.info.unitScale, 0.01);
    EXPECT_TRUE(c.hasToes);
    // Hips above the origin at frame 0, lowest foot point on the ground.
    EXPECT_NEAR(at(c, 0, Joint::Hip).x, 0, 1e-6);
    EXPECT_NEAR(at(c, 0, Joint::Hip).z, 0, 1e-6);
    float lowest = 1e9f;
    for (int k : {index(Joint::LeftFoot), index(Joint::RightFoot), kLeftToe, kRightToe}) {
        lowest = std::min(lowest, c.frame(0)[static_cast<std::size_t>(k)].y);
    }
    EXPECT_NEAR(lowest, 0, 1e-6);
    // Metres: thigh 0.42 m, shin 0.40 m.
    EXPECT_NEAR(glm::distance(at(c, 0, Joint::LeftHip), at(c, 0, Joint::LeftKnee)), 0.42, 1e-5);
    EXPECT_NEAR(glm::distance(at(c, 5, Joint::RightKnee), at(c, 5, Joint::RightFoot)), 0.40, 1e-5);
    // Up and facing: the neck above the hips, the chest normal along +Z, the figure's left at +X.
    EXPECT_GT(at(c, 0, Joint::Neck).y, at(c, 0, Joint::Hip).y + 0.4f);
    const glm::vec3 hips = at(c, 0, Joint::Hip);
    glm::vec3 n =
        glm::cross(at(c, 0, Joint::LeftShoulder) - hips, at(c, 0, Joint::RightShoulder) - hips);
    n.y = 0;
    n = glm::normalize(n);
    EXPECT_NEAR(n.z, 1, 1e-5);
    EXPECT_GT(at(c, 0, Joint::LeftShoulder).x, 0.1f);
    EXPECT_LT(at(c, 0, Joint::RightHip).x, -0.05f);
    // The toes point forward.
    EXPECT_GT(c.frame(0)[kLeftToe].z - at(c, 0, Joint::LeftFoot).z, 0.1f);
    // Height estimated from bones: 1.6 m figure.
    EXPECT_NEAR(c.info.heightMetres, 1.65, 0.15);
    EXPECT_EQ(c.info.sourceJoints, 27);
    EXPECT_EQ(c.info.sourceEndSites, 7);
    EXPECT_EQ(c.info.mapping[static_cast<std::size_t>(index(Joint::LeftElbow))], "LeftForeArm");
    EXPECT_EQ(c.info.toeMapping[1], "LeftToeBase");
    EXPECT_NEAR(c.info.turnDegrees, 0, 1);
}

TEST(ClipBuilder, UnitsUpAxisAndStartingYawDoNotChangeTheClip) {
    const Clip reference = build(syntheticBvh(fair()));
    struct Variant {
        double unitsPerMetre;
        bool zUp;
        double yaw;
        const char* unit;
    };
    for (const Variant v : {Variant{1, false, 0, "m"}, Variant{10, true, 0, "dm"},
                            Variant{1 / 0.0254, true, 130, "in"}, Variant{1000, false, -75, "mm"},
                            Variant{100, true, 200, "cm"}}) {
        SCOPED_TRACE(v.unit);
        Options o;
        o.unitsPerMetre = v.unitsPerMetre;
        o.zUp = v.zUp;
        o.startYaw = v.yaw;
        const Clip c = build(syntheticBvh(fair(), o));
        EXPECT_EQ(c.info.unitName, v.unit);
        EXPECT_EQ(c.info.upAxis, v.zUp ? 'Z' : 'Y');
        ASSERT_EQ(c.points.size(), reference.points.size());
        float worst = 0;
        for (std::size_t i = 0; i < c.points.size(); ++i) {
            worst = std::max(worst, glm::distance(c.points[i], reference.points[i]));
        }
        EXPECT_LT(worst, 1e-4f);
    }
}

TEST(ClipBuilder, MeasuresTheTurnOfTheHips) {
    Options o;
    o.frames = 13;
    o.yawPerFrame = 30;  // a full turn to the left, CCW seen from above
    Clip c = build(syntheticBvh(fair(), o));
    EXPECT_NEAR(c.info.turnDegrees, 360, 1);
    EXPECT_NEAR(c.info.maxTurnDegrees, 360, 1);
    o.yawPerFrame = -60;
    o.zUp = true;  // Z-up: the yaw is a Zrotation there, the same turn
    c = build(syntheticBvh(fair(), o));
    EXPECT_NEAR(c.info.turnDegrees, -720, 1);
    // Turn around and back.
    o.yaws = {0, 30, 60, 90, 120, 150, 180, 150, 120, 90, 60, 30, 0};
    c = build(syntheticBvh(fair(), o));
    EXPECT_NEAR(c.info.turnDegrees, 0, 1);
    EXPECT_NEAR(c.info.maxTurnDegrees, 180, 1);
    // measureTurn works on any clip.
    EXPECT_NEAR(measureTurn(c).furthest, 180, 1);
}

TEST(ClipBuilder, TheToesSettleWhichWayIsForward) {
    // Left and right names swapped: the chest normal points backward, the toes do not.
    Names mirrored = fair();
    mirrored.side = {"Right", "Left"};
    const Clip c = build(syntheticBvh(mirrored));
    EXPECT_GT(c.frame(0)[kLeftToe].z - at(c, 0, Joint::LeftFoot).z, 0.1f);
    EXPECT_GT(c.frame(0)[kRightToe].z - at(c, 0, Joint::RightFoot).z, 0.1f);
}

TEST(ClipBuilder, WithoutToesTheToePointsAreTheAnkles) {
    const Names biovision = conventionNames()[7];
    ASSERT_EQ(biovision.convention, "biovision");
    ASSERT_TRUE(biovision.toe.empty());
    const Clip c = build(syntheticBvh(biovision));
    EXPECT_FALSE(c.hasToes);
    for (std::uint32_t f = 0; f < c.frameCount; ++f) {
        EXPECT_EQ(c.frame(f)[kLeftToe], at(c, f, Joint::LeftFoot));
        EXPECT_EQ(c.frame(f)[kRightToe], at(c, f, Joint::RightFoot));
    }
    EXPECT_EQ(c.info.toeMapping[0], "");
}

TEST(ClipBuilder, MappingFileOverridesUpAndUnits) {
    auto f = parseMappingFile("up: z\nunit_scale: 0.02\n");
    ASSERT_TRUE(f);
    const Clip c = build(syntheticBvh(fair()), &*f);
    EXPECT_EQ(c.info.upAxis, 'Z');
    EXPECT_EQ(c.info.unitName, "custom");
    EXPECT_NEAR(glm::distance(at(c, 0, Joint::LeftHip), at(c, 0, Joint::LeftKnee)), 0.84, 1e-5);
    // Told the wrong up axis, the figure lies on the ground.
    EXPECT_LT(std::abs(at(c, 0, Joint::Neck).y - at(c, 0, Joint::Hip).y), 0.2f);
}

TEST(ClipBuilder, DetectsTheUnitFromTheHeight) {
    std::string unit;
    EXPECT_DOUBLE_EQ(detectUnitScale(165, "", unit), 0.01);
    EXPECT_EQ(unit, "cm");
    EXPECT_DOUBLE_EQ(detectUnitScale(1.7, "", unit), 1.0);
    EXPECT_EQ(unit, "m");
    EXPECT_DOUBLE_EQ(detectUnitScale(16.5, "makehuman", unit), 0.1);
    EXPECT_EQ(unit, "dm");
    EXPECT_DOUBLE_EQ(detectUnitScale(45, "fair", unit), 0.0254);
    EXPECT_EQ(unit, "in");
    EXPECT_DOUBLE_EQ(detectUnitScale(1700, "", unit), 0.001);
    EXPECT_EQ(unit, "mm");
    EXPECT_NEAR(detectUnitScale(28, "cmu-3dsmax", unit), 0.0254 / 0.45, 1e-12);
    EXPECT_EQ(unit, "cmu");
    // A child 1.0 m tall in centimetres is still centimetres.
    EXPECT_DOUBLE_EQ(detectUnitScale(100, "", unit), 0.01);
    EXPECT_DOUBLE_EQ(detectUnitScale(0, "", unit), 1.0);
}

TEST(ClipBuilder, RefusesWhatCannotBeMapped) {
    auto b = parseBvh(
        "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n"
        "JOINT b\n{\nOFFSET 0 1 0\nCHANNELS 1 Xrotation\n}\n}\nMOTION\nFrames: 1\nFrame Time: "
        "0.1\n0 0 0 0\n");
    ASSERT_TRUE(b);
    auto c = buildClip(*b);
    ASSERT_FALSE(c);
    EXPECT_EQ(c.error().code, Errc::NotFound);
    Bvh empty;
    EXPECT_FALSE(buildClip(empty));
}

TEST(ClipBuilder, RefusesPositionsAFloatCannotHold) {
    auto b = parseBvh(syntheticBvh(fair()));
    ASSERT_TRUE(b) << b.error().message;
    for (auto& n : b->nodes) {
        if (n.name.find("Hand") != std::string::npos) {
            n.offset.x = 1e39;  // finite as a double, beyond a float
        }
    }
    auto c = buildClip(*b);
    ASSERT_FALSE(c);
    EXPECT_NE(c.error().message.find("not plausible"), std::string::npos) << c.error().message;
}

TEST(LoadMotion, PicksTheReaderByTheExtensionInAnyCase) {
    const puppet::testing::ScratchDir dir("puppet-load-motion");
    const std::string text = syntheticBvh(fair());
    std::ofstream(dir / "Walk.BVH") << text;
    auto fromBvh = loadMotion(dir / "Walk.BVH");
    ASSERT_TRUE(fromBvh) << fromBvh.error().message;
    EXPECT_EQ(fromBvh->info.name, "Walk") << "named after the file";
    EXPECT_EQ(fromBvh->frameCount, build(text).frameCount);
    ASSERT_TRUE(saveClip(*fromBvh, dir / "walk.Clip"));
    auto fromClip = loadMotion(dir / "walk.Clip");
    ASSERT_TRUE(fromClip) << fromClip.error().message;
    EXPECT_EQ(fromClip->points, fromBvh->points);
    std::ofstream(dir / "walk.txt") << text;
    auto other = loadMotion(dir / "walk.txt");
    ASSERT_FALSE(other);
    EXPECT_EQ(other.error().code, Errc::Unsupported);
    EXPECT_FALSE(loadMotion(dir / "missing.bvh"));
}

}  // namespace
}  // namespace puppet::motion
