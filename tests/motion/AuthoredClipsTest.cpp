// The clips the kiosk ships (tools/clips): each builds, loops cleanly, keeps human proportions,
// bends knees and elbows the natural way and has the motion its name claims.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <puppet/clips/Authoring.hpp>
#include <puppet/motion/Bvh.hpp>
#include <puppet/motion/ClipBuilder.hpp>
#include <puppet/motion/ClipFile.hpp>

#include "Rig.hpp"

namespace puppet::clips {
namespace {

using motion::Clip;

glm::vec3 at(const Clip& c, std::uint32_t f, Joint j) {
    return c.frame(f)[static_cast<std::size_t>(index(j))];
}
glm::vec3 at(const Clip& c, std::uint32_t f, int k) {
    return c.frame(f)[static_cast<std::size_t>(k)];
}

const Authored& get(std::string_view name) {
    static std::vector<std::pair<std::string, Authored>> cache;
    for (const auto& [n, a] : cache) {
        if (n == name) {
            return a;
        }
    }
    auto a = author(name);
    EXPECT_TRUE(a) << (a ? "" : a.error().message);
    cache.emplace_back(std::string(name), a ? std::move(*a) : Authored{});
    return cache.back().second;
}

float lowestFoot(const Clip& c, std::uint32_t f) {
    return std::min({at(c, f, Joint::LeftFoot).y, at(c, f, Joint::RightFoot).y,
                     at(c, f, motion::kLeftToe).y, at(c, f, motion::kRightToe).y});
}

TEST(AuthoredClips, TheCatalogueHasTheClipsTheBuildInstalls) {
    std::vector<std::string> names;
    for (const auto& s : catalogue()) {
        names.emplace_back(s.name);
        EXPECT_FALSE(s.summary.empty());
        EXPECT_GT(s.period, 0.5);
    }
    EXPECT_GE(names.size(), 10u);
    for (const char* required :
         {"walk", "wave", "jump", "dance", "spin", "turnaround", "circle_walk", "cartwheel"}) {
        EXPECT_NE(std::find(names.begin(), names.end(), required), names.end()) << required;
    }
    std::vector<std::string> listed;
    std::stringstream in(PUPPET_CLIP_NAMES);
    for (std::string n; std::getline(in, n, ',');) {
        listed.push_back(n);
    }
    EXPECT_EQ(names, listed)
        << "tools/clips/CMakeLists.txt's PUPPET_CLIP_NAMES and the catalogue differ";
    EXPECT_FALSE(author("moonwalk"));
}

TEST(AuthoredClips, EachBuildsAndLoopsCleanly) {
    for (const auto& spec : catalogue()) {
        SCOPED_TRACE(std::string(spec.name));
        const Clip& c = get(spec.name).clip;
        ASSERT_TRUE(motion::validate(c));
        EXPECT_EQ(c.info.convention, "authored");
        EXPECT_EQ(c.info.name, spec.name);
        EXPECT_TRUE(c.loops);
        EXPECT_TRUE(c.hasToes);
        EXPECT_NEAR(c.frameTime, 1.0 / 30, 0.002);
        EXPECT_NEAR(c.duration(), spec.period, 1e-9);
        // The last frame repeats the first, up to travel on the ground and whole turns.
        const double turns = c.info.turnDegrees / 360;
        EXPECT_NEAR(turns, std::round(turns), 0.01);
        const std::uint32_t last = c.frameCount - 1;
        const glm::vec3 h0 = at(c, 0, Joint::Hip);
        const glm::vec3 h1 = at(c, last, Joint::Hip);
        EXPECT_NEAR(h0.y, h1.y, 1e-4);
        for (int k = 0; k < motion::kClipPoints; ++k) {
            const glm::vec3 d = (at(c, last, k) - h1) - (at(c, 0, k) - h0);
            EXPECT_LT(glm::length(d), 1e-4f) << "point " << k;
        }
        // As smooth through the wrap as anywhere else: the second difference across the loop
        // point (the frame before the end stands for the frame before the start, moved back by
        // the loop's travel) is no larger than the largest inside the clip.
        glm::vec3 travel = h1 - h0;
        travel.y = 0;
        float inside = 0;
        float across = 0;
        for (int k = 0; k < motion::kClipPoints; ++k) {
            for (std::uint32_t f = 1; f + 1 < c.frameCount; ++f) {
                inside = std::max(
                    inside, glm::length(at(c, f + 1, k) - 2.0f * at(c, f, k) + at(c, f - 1, k)));
            }
            const glm::vec3 before = at(c, last - 1, k) - travel;
            across = std::max(across, glm::length(at(c, 1, k) - 2.0f * at(c, 0, k) + before));
        }
        EXPECT_LE(across, 1.05f * inside + 1e-4f);
        // No jumps anywhere: under 11 m/s for any point.
        for (std::uint32_t f = 1; f < c.frameCount; ++f) {
            for (int k = 0; k < motion::kClipPoints; ++k) {
                ASSERT_LT(glm::distance(at(c, f, k), at(c, f - 1, k)), 0.36f)
                    << "frame " << f << " point " << k;
            }
        }
    }
}

TEST(AuthoredClips, HumanProportionsOnTheGround) {
    EXPECT_GE(rigHeight(), 1.2);
    EXPECT_LE(rigHeight(), 1.7);
    for (const auto& spec : catalogue()) {
        SCOPED_TRACE(std::string(spec.name));
        const Clip& c = get(spec.name).clip;
        EXPECT_GE(c.info.heightMetres, 1.2);
        EXPECT_LE(c.info.heightMetres, 1.8);
        // Rigid bones: every frame keeps frame 0's lengths.
        for (Joint j :
             {Joint::LeftElbow, Joint::LeftHand, Joint::RightKnee, Joint::RightFoot, Joint::Neck}) {
            const auto parent =
                static_cast<Joint>(kJointParent[static_cast<std::size_t>(index(j))]);
            const float length = glm::distance(at(c, 0, j), at(c, 0, parent));
            for (std::uint32_t f = 0; f < c.frameCount; ++f) {
                EXPECT_NEAR(glm::distance(at(c, f, j), at(c, f, parent)), length, 1e-4);
            }
        }
        // Feet never sink into the ground; the hands neither (cartwheel).
        float lowest = 1e9f;
        for (std::uint32_t f = 0; f < c.frameCount; ++f) {
            for (int k = 0; k < motion::kClipPoints; ++k) {
                lowest = std::min(lowest, at(c, f, k).y);
            }
        }
        EXPECT_GT(lowest, -0.02f);
        EXPECT_NEAR(lowestFoot(c, 0), 0, 1e-4);
    }
}

TEST(AuthoredClips, KneesAndElbowsBendTheNaturalWay) {
    for (const auto& spec : catalogue()) {
        SCOPED_TRACE(std::string(spec.name));
        const Clip& c = get(spec.name).clip;
        for (std::uint32_t f = 0; f < c.frameCount; ++f) {
            const glm::vec3 hips = at(c, f, Joint::Hip);
            const glm::vec3 across = at(c, f, Joint::LeftHip) - at(c, f, Joint::RightHip);
            const glm::vec3 forward =
                glm::normalize(glm::cross(across, at(c, f, Joint::Torso) - hips));
            // A knee sits in front of its hip-to-ankle line (the shin swings back).
            for (auto [hip, knee, ankle] :
                 {std::array{Joint::LeftHip, Joint::LeftKnee, Joint::LeftFoot},
                  std::array{Joint::RightHip, Joint::RightKnee, Joint::RightFoot}}) {
                const glm::vec3 mid = 0.5f * (at(c, f, hip) + at(c, f, ankle));
                EXPECT_GT(glm::dot(at(c, f, knee) - mid, forward), -0.005f) << "frame " << f;
            }
        }
        // In its own frame (the BVH joint's orientation), an elbow bends toward the biceps
        // (local +Z), a knee backward (local -Z).
        const motion::Bvh& bvh = get(spec.name).bvh;
        std::vector<glm::dvec3> pos(bvh.nodes.size());
        std::vector<glm::dmat3> rot(bvh.nodes.size());
        for (std::uint32_t f = 0; f < bvh.frameCount; ++f) {
            motion::forwardKinematics(bvh, f, pos, rot);
            for (const char* side : {"Left", "Right"}) {
                const auto upper = static_cast<std::size_t>(bvh.find(std::string(side) + "Arm"));
                const auto fore = static_cast<std::size_t>(bvh.find(std::string(side) + "ForeArm"));
                const auto hand = static_cast<std::size_t>(bvh.find(std::string(side) + "Hand"));
                EXPECT_GT((glm::transpose(rot[upper]) * (pos[hand] - pos[fore])).z, -1e-9)
                    << side << " elbow, frame " << f;
                const auto thigh = static_cast<std::size_t>(bvh.find(std::string(side) + "UpLeg"));
                const auto shin = static_cast<std::size_t>(bvh.find(std::string(side) + "Leg"));
                const auto ankle = static_cast<std::size_t>(bvh.find(std::string(side) + "Foot"));
                EXPECT_LT((glm::transpose(rot[thigh]) * (pos[ankle] - pos[shin])).z, 1e-9)
                    << side << " knee, frame " << f;
            }
        }
        // Elbows never fold flat.
        for (std::uint32_t f = 0; f < c.frameCount; ++f) {
            for (auto [sh, el, ha] :
                 {std::array{Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftHand},
                  std::array{Joint::RightShoulder, Joint::RightElbow, Joint::RightHand}}) {
                const glm::vec3 upperDir = glm::normalize(at(c, f, el) - at(c, f, sh));
                const glm::vec3 foreDir = glm::normalize(at(c, f, ha) - at(c, f, el));
                EXPECT_GT(glm::dot(upperDir, foreDir), std::cos(2.7f));  // under 155 degrees
            }
        }
    }
}

TEST(AuthoredClips, TheBvhExportReproducesTheRigExactly) {
    const Rig rig;
    for (const auto& spec : catalogue()) {
        SCOPED_TRACE(std::string(spec.name));
        const Authored& a = get(spec.name);
        // Writing and reading the BVH and building again gives the same clip.
        auto reread = motion::parseBvh(motion::writeBvh(a.bvh, 12));
        ASSERT_TRUE(reread) << reread.error().message;
        motion::MappingFile units;
        units.upAxis = 'Y';
        units.unitScale = 1;
        motion::BuildOptions options;
        options.mapping = &units;
        auto again = motion::buildClip(*reread, options);
        ASSERT_TRUE(again);
        ASSERT_EQ(again->points.size(), a.clip.points.size());
        for (std::size_t i = 0; i < a.clip.points.size(); ++i) {
            ASSERT_LT(glm::distance(again->points[i], a.clip.points[i]), 1e-5f);
        }
        // And the clip file round trip keeps it.
        auto decoded = motion::decodeClip(motion::encodeClip(a.clip));
        ASSERT_TRUE(decoded);
        EXPECT_EQ(decoded->points, a.clip.points);
    }
}

TEST(AuthoredClips, EulerChannelsReproduceTheRigsPoses) {
    const Rig rig;
    Pose p;
    p.yaw = 170;
    p.roll = -95;
    p.pitch = 30;
    p.spineBend = 40;
    p.spineTwist = -50;
    p.neckTurn = 60;
    p.leftArm = {120, 150, 95, 0.5, 0.4, 10, 20};
    p.rightArm = {-40, 30, 10, 1, 0, -5, 0};
    p.leftLeg = {80, 20, 110, 30};
    p.rightLeg = {-30, 5, 20, -40};
    std::vector<double> values(rig.skeleton().channelCount);
    rig.channels(p, {}, values);
    motion::Bvh b = rig.skeleton();
    b.frameCount = 1;
    b.frameTime = 0.1;
    b.motion = values;
    std::vector<glm::dvec3> fk(b.nodes.size());
    std::vector<glm::dmat3> rot(b.nodes.size());
    motion::forwardKinematics(b, 0, fk, rot);
    std::vector<glm::dvec3> direct(b.nodes.size());
    rig.positions(p, direct);
    for (std::size_t i = 0; i < b.nodes.size(); ++i) {
        EXPECT_LT(glm::distance(fk[i], direct[i]), 1e-9) << b.nodes[i].name;
    }
}

TEST(AuthoredClips, WalkAndRunAdvance) {
    for (const char* name : {"walk", "run", "skip"}) {
        SCOPED_TRACE(name);
        const Clip& c = get(name).clip;
        const glm::vec3 travel = at(c, c.frameCount - 1, Joint::Hip) - at(c, 0, Joint::Hip);
        EXPECT_GT(travel.z / c.duration(), 0.9);  // metres per second, forward
        EXPECT_LT(std::abs(travel.x), 0.05f);
        EXPECT_NEAR(c.info.turnDegrees, 0, 2);
        // Each foot is planted at some time and lifted at another.
        for (Joint foot : {Joint::LeftFoot, Joint::RightFoot}) {
            float lo = 1e9f;
            float hi = -1e9f;
            for (std::uint32_t f = 0; f < c.frameCount; ++f) {
                lo = std::min(lo, at(c, f, foot).y);
                hi = std::max(hi, at(c, f, foot).y);
            }
            EXPECT_LT(lo, 0.08f);
            EXPECT_GT(hi, 0.12f);
        }
    }
    const Clip& run = get("run").clip;
    const Clip& walk = get("walk").clip;
    auto speed = [](const Clip& c) {
        return (c.frame(c.frameCount - 1)[0].z - c.frame(0)[0].z) / c.duration();
    };
    EXPECT_GT(speed(run), 2.0 * speed(walk) - 0.3);
    bool flight = false;
    for (std::uint32_t f = 0; f < run.frameCount; ++f) {
        flight = flight || lowestFoot(run, f) > 0.02f;
    }
    EXPECT_TRUE(flight);
}

TEST(AuthoredClips, WaveRaisesAndWavesTheRightHand) {
    const Clip& c = get("wave").clip;
    float lo = 1e9f;
    float hi = -1e9f;
    for (std::uint32_t f = 0; f < c.frameCount; ++f) {
        EXPECT_GT(at(c, f, Joint::RightHand).y, at(c, f, Joint::Neck).y + 0.1f);
        EXPECT_LT(at(c, f, Joint::LeftHand).y, at(c, f, Joint::Hip).y + 0.1f);
        lo = std::min(lo, at(c, f, Joint::RightHand).x);
        hi = std::max(hi, at(c, f, Joint::RightHand).x);
        EXPECT_LT(glm::length(glm::vec2(at(c, f, Joint::Hip).x, at(c, f, Joint::Hip).z)), 0.1f);
    }
    EXPECT_GT(hi - lo, 0.15f);
}

TEST(AuthoredClips, JumpLeavesTheGround) {
    const Clip& c = get("jump").clip;
    float highest = 0;
    float lowestHips = 10;
    for (std::uint32_t f = 0; f < c.frameCount; ++f) {
        highest = std::max(highest, lowestFoot(c, f));
        lowestHips = std::min(lowestHips, at(c, f, Joint::Hip).y);
    }
    EXPECT_GT(highest, 0.25f);
    EXPECT_LT(lowestHips, at(c, 0, Joint::Hip).y - 0.2f);  // it crouches first
    EXPECT_NEAR(lowestFoot(c, c.frameCount - 1), 0, 1e-4);
}

TEST(AuthoredClips, DanceSwaysAndRaisesBothArms) {
    const Clip& c = get("dance").clip;
    bool leftUp = false;
    bool rightUp = false;
    float lo = 1e9f;
    float hi = -1e9f;
    for (std::uint32_t f = 0; f < c.frameCount; ++f) {
        leftUp = leftUp || at(c, f, Joint::LeftHand).y > at(c, f, Joint::Neck).y + 0.2f;
        rightUp = rightUp || at(c, f, Joint::RightHand).y > at(c, f, Joint::Neck).y + 0.2f;
        lo = std::min(lo, at(c, f, Joint::Hip).x);
        hi = std::max(hi, at(c, f, Joint::Hip).x);
    }
    EXPECT_TRUE(leftUp);
    EXPECT_TRUE(rightUp);
    EXPECT_GT(hi - lo, 0.2f);
}

TEST(AuthoredClips, TurnsAreWhatTheirNamesSay) {
    const Clip& spin = get("spin").clip;
    EXPECT_NEAR(spin.info.turnDegrees, 360, 5);
    for (std::uint32_t f = 0; f < spin.frameCount; ++f) {
        EXPECT_LT(glm::length(glm::vec2(at(spin, f, Joint::Hip).x, at(spin, f, Joint::Hip).z)),
                  0.1f);
    }
    const Clip& around = get("turnaround").clip;
    EXPECT_NEAR(around.info.turnDegrees, 0, 5);
    EXPECT_NEAR(around.info.maxTurnDegrees, 180, 5);
    const Clip& circle = get("circle_walk").clip;
    EXPECT_NEAR(circle.info.turnDegrees, 360, 5);
    float far = 0;
    for (std::uint32_t f = 0; f < circle.frameCount; ++f) {
        far = std::max(far, glm::length(at(circle, f, Joint::Hip) - at(circle, 0, Joint::Hip)));
    }
    EXPECT_GT(far, 1.0f);
    EXPECT_LT(
        glm::length(at(circle, circle.frameCount - 1, Joint::Hip) - at(circle, 0, Joint::Hip)),
        1e-3f);
}

TEST(AuthoredClips, CartwheelGoesOverTheHandsSideways) {
    const Clip& c = get("cartwheel").clip;
    bool inverted = false;
    float lowestHand = 10;
    for (std::uint32_t f = 0; f < c.frameCount; ++f) {
        inverted = inverted || at(c, f, Joint::Neck).y < std::min(at(c, f, Joint::LeftFoot).y,
                                                                  at(c, f, Joint::RightFoot).y);
        lowestHand =
            std::min({lowestHand, at(c, f, Joint::LeftHand).y, at(c, f, Joint::RightHand).y});
    }
    EXPECT_TRUE(inverted);
    EXPECT_LT(lowestHand, 0.2f);  // the wrists; the fingertips touch
    const glm::vec3 travel = at(c, c.frameCount - 1, Joint::Hip) - at(c, 0, Joint::Hip);
    EXPECT_GT(std::abs(travel.x), 1.0f);  // sideways
    EXPECT_LT(std::abs(travel.z), 0.1f);
    EXPECT_NEAR(c.info.turnDegrees, 0, 10);  // it wheels about the chest's normal, not the vertical
}

TEST(AuthoredClips, JumpingJacksMarchAndIdle) {
    const Clip& jacks = get("jumping_jacks").clip;
    float spread = 0;
    float air = 0;
    bool armsUp = false;
    for (std::uint32_t f = 0; f < jacks.frameCount; ++f) {
        spread = std::max(
            spread, std::abs(at(jacks, f, Joint::LeftFoot).x - at(jacks, f, Joint::RightFoot).x));
        air = std::max(air, lowestFoot(jacks, f));
        armsUp =
            armsUp || std::min(at(jacks, f, Joint::LeftHand).y, at(jacks, f, Joint::RightHand).y) >
                          at(jacks, f, Joint::Neck).y + 0.3f;
    }
    EXPECT_GT(spread, 0.45f);
    EXPECT_GT(air, 0.04f);
    EXPECT_TRUE(armsUp);
    const Clip& march = get("march").clip;
    bool highKnee = false;
    for (std::uint32_t f = 0; f < march.frameCount; ++f) {
        highKnee = highKnee || at(march, f, Joint::LeftKnee).y > at(march, f, Joint::Hip).y - 0.2f;
        EXPECT_LT(glm::length(glm::vec2(at(march, f, Joint::Hip).x, at(march, f, Joint::Hip).z)),
                  0.1f);
    }
    EXPECT_TRUE(highKnee);
    const Clip& idle = get("idle").clip;
    float moved = 0;
    for (std::uint32_t f = 0; f < idle.frameCount; ++f) {
        for (int k = 0; k < motion::kClipPoints; ++k) {
            moved = std::max(moved, glm::distance(at(idle, f, k), at(idle, 0, k)));
        }
    }
    EXPECT_GT(moved, 0.02f);
    EXPECT_LT(moved, 0.25f);
}

}  // namespace
}  // namespace puppet::clips
