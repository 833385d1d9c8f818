#include <cmath>
#include <fstream>
#include <numbers>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <puppet/scene/Camera.hpp>
#include <puppet/testing/ScratchDir.hpp>

namespace puppet::scene {
namespace {

constexpr double kPi = std::numbers::pi;

glm::dvec3 project(const Camera& c, const glm::dvec3& p, double aspect = 4.0 / 3.0) {
    const glm::dvec4 clip = c.viewProjection(aspect) * glm::dvec4(p, 1.0);
    return glm::dvec3(clip) / clip.w;
}

TEST(Camera, DefaultLooksAtTheFrontOfACharacterAtTheOrigin) {
    auto rig = parseCameraSpec("");
    ASSERT_TRUE(rig);
    const Camera cam = rig->at(0, {});
    EXPECT_GT(cam.position.z, 2.0) << "in front (+Z), where clips face at frame 0";
    EXPECT_GT(cam.position.y, cam.target.y) << "slightly above, looking down";
    const glm::dvec3 centre = project(cam, cam.target);
    EXPECT_NEAR(centre.x, 0, 1e-9);
    EXPECT_NEAR(centre.y, 0, 1e-9);
    // A 1 m character standing at the origin fits in the frame with a margin.
    const glm::dvec3 feet = project(cam, {0, 0, 0}), head = project(cam, {0, 1, 0});
    EXPECT_GT(feet.y, -0.95);
    EXPECT_LT(head.y, 0.95);
    EXPECT_GT(head.y - feet.y, 0.8) << "and is large in it";
    // Screen-right is world +X from the front.
    EXPECT_GT(project(cam, {0.3, 0.5, 0}).x, 0);
}

TEST(Camera, YawTurnsCounterClockwiseSeenFromAbove) {
    auto back = parseCameraSpec("yaw=180");
    ASSERT_TRUE(back);
    const Camera b = back->at(0, {});
    EXPECT_LT(b.position.z, -2.0);
    EXPECT_NEAR(b.position.x, 0, 1e-9);
    auto side = parseCameraSpec("yaw=90,pitch=0,distance=5");
    ASSERT_TRUE(side);
    const Camera s = side->at(0, {});
    EXPECT_NEAR(s.position.x, 5, 1e-9);
    EXPECT_NEAR(s.position.y, s.target.y, 1e-9);
}

TEST(Camera, OrbitCompletesOneTurnPerPeriod) {
    auto rig = parseCameraSpec("yaw=0,pitch=0,orbit=8");
    ASSERT_TRUE(rig);
    EXPECT_EQ(rig->kind, CameraRig::Kind::Orbit);
    const Camera quarter = rig->at(2.0, {});
    EXPECT_NEAR(quarter.position.x, rig->base.distance, 1e-9);
    const Camera full = rig->at(8.0, {});
    const Camera start = rig->at(0.0, {});
    EXPECT_NEAR(glm::distance(full.position, start.position), 0, 1e-9);
    auto reverse = parseCameraSpec("orbit=-8,pitch=0");
    ASSERT_TRUE(reverse);
    EXPECT_NEAR(reverse->at(2.0, {}).position.x, -reverse->base.distance, 1e-9);
}

TEST(Camera, PathPassesThroughItsKeysAndClampsAtTheEnds) {
    auto rig = parseCameraSpec("keys=0:0:0:3;2:90:20:4;4:180:0:3:0.8");
    ASSERT_TRUE(rig) << rig.error().message;
    ASSERT_EQ(rig->path.size(), 3u);
    const Camera k1 = rig->at(2.0, {});
    EXPECT_NEAR(glm::distance(k1.position, k1.target), 4.0, 1e-9);
    EXPECT_NEAR(k1.position.x / std::cos(20 * kPi / 180), 4.0, 1e-9);
    const Camera end = rig->at(10.0, {});
    EXPECT_NEAR(end.position.z, -3.0, 1e-9);
    EXPECT_NEAR(end.target.y, 0.8, 1e-12);
    const Camera before = rig->at(-1.0, {});
    EXPECT_NEAR(before.position.z, 3.0, 1e-9);
    // Between keys the motion is smooth: no jump around the middle key.
    const Camera a = rig->at(1.999, {}), b = rig->at(2.001, {});
    EXPECT_LT(glm::distance(a.position, b.position), 0.02);
}

TEST(Camera, PathFileParsesWithComments) {
    const puppet::testing::ScratchDir scratch("puppet-camera-path");
    const auto file = scratch / "path.txt";
    {
        std::ofstream out(file);
        out << "# t yaw pitch distance height\n0 0 10 3.3\n\n5 360 10 3.3 0.6  # a full turn\n";
    }
    auto rig = parseCameraSpec("path=" + file.string());
    ASSERT_TRUE(rig) << rig.error().message;
    ASSERT_EQ(rig->path.size(), 2u);
    EXPECT_NEAR(rig->path[1].yaw, 2 * kPi, 1e-12) << "yaw is literal: a full turn";
}

TEST(Camera, FollowMovesTheFocusOverTheFollowedPoint) {
    auto rig = parseCameraSpec("follow=1");
    ASSERT_TRUE(rig);
    const Camera c = rig->at(0, {2.0, 0.7, -1.0});
    EXPECT_NEAR(c.target.x, 2.0, 1e-12);
    EXPECT_NEAR(c.target.z, -1.0, 1e-12);
    EXPECT_NEAR(c.target.y, rig->base.focus.y, 1e-12) << "the height stays";
    auto fixed = parseCameraSpec("yaw=0");
    EXPECT_NEAR(fixed->at(0, {2.0, 0, 0}).target.x, 0.0, 1e-12);
    // The CLI's default (follow unless told): a path file named "follow" is no "follow=0".
    EXPECT_TRUE(parseCameraSpec("yaw=30", true)->follow);
    EXPECT_TRUE(parseCameraSpec("keys=0:0:0:3;1:9:0:3;2:18:0:3", true)->follow);
    EXPECT_FALSE(parseCameraSpec("yaw=30,follow=0", true)->follow);
}

TEST(Camera, AHugePathFileIsRefusedWithoutReadingItAll) {
    auto rig = parseCameraSpec("path=/dev/zero");
    ASSERT_FALSE(rig);
    EXPECT_NE(rig.error().message.find("over 1 MiB"), std::string::npos) << rig.error().message;
}

TEST(Camera, OrthographicCameraKeepsSizesAtAnyDepth) {
    Camera c;
    c.position = {0, 0, 50};
    c.target = {0, 0, 0};
    c.orthoHeight = 2.0;
    c.nearPlane = 1;
    EXPECT_NEAR(project(c, {0, 1, 0}, 1.0).y, 1.0, 1e-9);
    EXPECT_NEAR(project(c, {0, 1, 5}, 1.0).y, 1.0, 1e-9);
    EXPECT_NEAR(project(c, {1, 0, 0}, 2.0).x, 0.5, 1e-9);
}

TEST(Camera, BadSpecsSayWhatIsWrong) {
    struct Case {
        const char* spec;
        const char* message;
    };
    const Case cases[] = {
        {"yaw", "not key=value"},
        {"yaw=abc", "not a number"},
        {"zoom=2", "unknown key 'zoom'"},
        {"distance=0", "distance must be > 0"},
        {"pitch=95", "within +-89"},
        {"orbit=0", "orbit=0"},
        {"fov=0", "fov"},
        {"keys=0:0:0:3;0:1:0:3", "increase strictly"},
        {"keys=0:0:0", "got 3 fields"},
        {"path=/nonexistent/camera.txt", "cannot open"},
        {"keys=0:0:0:3,orbit=5", "exclude"},
    };
    for (const Case& c : cases) {
        auto rig = parseCameraSpec(c.spec);
        ASSERT_FALSE(rig) << c.spec;
        EXPECT_NE(rig.error().message.find(c.message), std::string::npos)
            << c.spec << ": " << rig.error().message;
    }
}

}  // namespace
}  // namespace puppet::scene
