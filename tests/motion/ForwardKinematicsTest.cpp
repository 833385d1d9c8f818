// Forward kinematics against positions computed by hand. BVH rotations compose in the order
// the channels are listed: "Zrotation Xrotation" means p = T + Rz * Rx * offset.

#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <puppet/motion/Bvh.hpp>

namespace puppet::motion {
namespace {

constexpr double kEps = 1e-9;

Bvh parse(const std::string& text) {
    auto b = parseBvh(text);
    EXPECT_TRUE(b) << (b ? "" : b.error().message);
    return b ? *b : Bvh{};
}

std::vector<glm::dvec3> pose(const Bvh& b, std::uint32_t frame) {
    std::vector<glm::dvec3> p(b.nodes.size());
    std::vector<glm::dmat3> r(b.nodes.size());
    forwardKinematics(b, frame, p, r);
    return p;
}

void expectNear(const glm::dvec3& a, const glm::dvec3& b, double eps = kEps) {
    EXPECT_NEAR(a.x, b.x, eps);
    EXPECT_NEAR(a.y, b.y, eps);
    EXPECT_NEAR(a.z, b.z, eps);
}

// Root (6 channels in `rootChannels` order), one child joint with `childChannels`, one End Site.
std::string twoJoints(const std::string& rootChannels, const std::string& childOffset,
                      const std::string& childChannels, const std::string& endOffset,
                      const std::string& frames, int frameCount = 1) {
    return "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS " + rootChannels +
           "\nJOINT c\n{\nOFFSET " + childOffset + "\nCHANNELS " + childChannels +
           "\nEnd Site\n{\nOFFSET " + endOffset +
           "\n}\n}\n}\nMOTION\nFrames: " + std::to_string(frameCount) + "\nFrame Time: 0.1\n" +
           frames + "\n";
}

TEST(ForwardKinematics, TranslationsAddUp) {
    const Bvh b =
        parse(twoJoints("3 Xposition Yposition Zposition", "0 1 0", "0", "0 0 2", "1 2 3"));
    const auto p = pose(b, 0);
    expectNear(p[0], {1, 2, 3});
    expectNear(p[1], {1, 3, 3});
    expectNear(p[2], {1, 3, 5});
}

TEST(ForwardKinematics, RootRotationTurnsTheChild) {
    // Rz(90) takes +Y to -X.
    const Bvh b = parse(
        twoJoints("4 Xposition Yposition Zposition Zrotation", "0 1 0", "0", "0 1 0", "1 2 3 90"));
    const auto p = pose(b, 0);
    expectNear(p[1], {0, 2, 3});
    expectNear(p[2], {-1, 2, 3});
}

TEST(ForwardKinematics, RotationOrderIsTheChannelOrder) {
    // Z then X listed: Rz(90) * Rx(90) * (0,1,0) = Rz(90) * (0,0,1) = (0,0,1).
    const Bvh zx = parse(twoJoints("5 Xposition Yposition Zposition Zrotation Xrotation", "0 1 0",
                                   "0", "0 0 0", "0 0 0 90 90"));
    expectNear(pose(zx, 0)[1], {0, 0, 1});
    // X then Z listed: Rx(90) * Rz(90) * (0,1,0) = Rx(90) * (-1,0,0) = (-1,0,0).
    const Bvh xz = parse(twoJoints("5 Xposition Yposition Zposition Xrotation Zrotation", "0 1 0",
                                   "0", "0 0 0", "0 0 0 90 90"));
    expectNear(pose(xz, 0)[1], {-1, 0, 0});
    // Y then X listed on offset (1,0,0): Ry(90) * Rx(90) * (1,0,0) = Ry(90) * (1,0,0) = (0,0,-1).
    const Bvh yx = parse(twoJoints("5 Xposition Yposition Zposition Yrotation Xrotation", "1 0 0",
                                   "0", "0 0 0", "0 0 0 90 90"));
    expectNear(pose(yx, 0)[1], {0, 0, -1});
    // X then Y: Rx(90) * Ry(90) * (1,0,0) = Rx(90) * (0,0,-1) = (0,1,0).
    const Bvh xy = parse(twoJoints("5 Xposition Yposition Zposition Xrotation Yrotation", "1 0 0",
                                   "0", "0 0 0", "0 0 0 90 90"));
    expectNear(pose(xy, 0)[1], {0, 1, 0});
}

TEST(ForwardKinematics, ChildRotationsComposeWithTheParents) {
    // Root Ry(90): the child at Ry(90)(1,0,0) = (0,0,-1). The child's Rz(90) then turns the End
    // Site offset: Ry(90) Rz(90) (1,0,0) = Ry(90) (0,1,0) = (0,1,0), so the End Site is at
    // (0,1,-1).
    const Bvh b = parse(twoJoints("4 Xposition Yposition Zposition Yrotation", "1 0 0",
                                  "1 Zrotation", "1 0 0", "0 0 0 90 90"));
    const auto p = pose(b, 0);
    expectNear(p[1], {0, 0, -1});
    expectNear(p[2], {0, 1, -1});
}

TEST(ForwardKinematics, FortyFiveDegrees) {
    // Rz(45) (0,2,0) = (-sqrt 2, sqrt 2, 0).
    const Bvh b = parse(
        twoJoints("4 Xposition Yposition Zposition Zrotation", "0 2 0", "0", "0 0 0", "0 0 0 45"));
    expectNear(pose(b, 0)[1], {-std::sqrt(2.0), std::sqrt(2.0), 0});
}

// Row-major rotation matrices, written out independently of the library.
using M3 = std::array<std::array<double, 3>, 3>;
M3 rot(char axis, double deg) {
    const double r = deg * std::numbers::pi / 180;
    const double c = std::cos(r);
    const double s = std::sin(r);
    if (axis == 'X') {
        return {{{1, 0, 0}, {0, c, -s}, {0, s, c}}};
    }
    if (axis == 'Y') {
        return {{{c, 0, s}, {0, 1, 0}, {-s, 0, c}}};
    }
    return {{{c, -s, 0}, {s, c, 0}, {0, 0, 1}}};
}
M3 mul(const M3& a, const M3& b) {
    M3 m{};
    for (std::size_t i = 0; i < 3; ++i) {
        for (std::size_t j = 0; j < 3; ++j) {
            for (std::size_t k = 0; k < 3; ++k) {
                m[i][j] += a[i][k] * b[k][j];
            }
        }
    }
    return m;
}
glm::dvec3 apply(const M3& m, glm::dvec3 v) {
    return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z,
            m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
}

TEST(ForwardKinematics, EveryOrderOfThreeArbitraryAngles) {
    const std::array<std::string, 6> orders = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"};
    const std::array<double, 3> angles = {30, -45, 70};  // for the 1st, 2nd, 3rd listed channel
    for (const auto& order : orders) {
        std::string channels = "6 Xposition Yposition Zposition";
        for (char a : order) {
            channels += std::string(" ") + a + "rotation";
        }
        const Bvh b = parse(twoJoints(channels, "1 2 3", "0", "0 0 0", "5 6 7 30 -45 70"));
        const M3 r =
            mul(mul(rot(order[0], angles[0]), rot(order[1], angles[1])), rot(order[2], angles[2]));
        const glm::dvec3 want = glm::dvec3(5, 6, 7) + apply(r, {1, 2, 3});
        SCOPED_TRACE(order);
        expectNear(pose(b, 0)[1], want, 1e-12);
    }
}

TEST(ForwardKinematics, PositionChannelsOfJointsAddOrReplace) {
    // Frame 0 decides: c's values are near zero, so they add to its offset (0,10,0).
    const std::string add =
        twoJoints("3 Xposition Yposition Zposition", "0 10 0", "3 Xposition Yposition Zposition",
                  "0 1 0", "0 0 0 0.5 0 0\n0 0 0 1 2 0", 2);
    const Bvh a = parse(add);
    expectNear(pose(a, 0)[1], {0.5, 10, 0});
    expectNear(pose(a, 1)[1], {1, 12, 0});
    // Values equal to the offset replace it.
    const std::string rep =
        twoJoints("3 Xposition Yposition Zposition", "0 10 0", "3 Xposition Yposition Zposition",
                  "0 1 0", "0 0 0 0 10 0\n0 0 0 1 12 0", 2);
    const Bvh r = parse(rep);
    expectNear(pose(r, 0)[1], {0, 10, 0});
    expectNear(pose(r, 1)[1], {1, 12, 0});
    expectNear(pose(r, 1)[2], {1, 13, 0});
}

TEST(ForwardKinematics, TheRootPositionReplacesItsOffset) {
    const Bvh b = parse(
        "HIERARCHY\nROOT r\n{\nOFFSET 0 94 0\nCHANNELS 3 Xposition Yposition Zposition\n"
        "End Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n2 94 3\n");
    expectNear(pose(b, 0)[0], {2, 94, 3});
}

TEST(ForwardKinematics, OrientationsAndRestPose) {
    const Bvh b = parse(twoJoints("4 Xposition Yposition Zposition Yrotation", "1 0 0",
                                  "1 Zrotation", "1 0 0", "7 8 9 90 90"));
    std::vector<glm::dvec3> p(b.nodes.size());
    std::vector<glm::dmat3> r(b.nodes.size());
    forwardKinematics(b, 0, p, r);
    // The End Site carries its parent's orientation; (0,1,0) is where Ry(90) Rz(90) sends +X.
    expectNear(r[2] * glm::dvec3(1, 0, 0), {0, 1, 0});
    std::vector<glm::dvec3> rest(b.nodes.size());
    restPose(b, rest);
    expectNear(rest[0], {0, 0, 0});
    expectNear(rest[1], {1, 0, 0});
    expectNear(rest[2], {2, 0, 0});
}

}  // namespace
}  // namespace puppet::motion
