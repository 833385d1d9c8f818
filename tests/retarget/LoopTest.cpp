// Looping playback (spec 3.2): the pose wraps at the end of the clip, the character's root does
// not jump back.

#include <cmath>
#include <numbers>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <puppet/retarget/ClipSampling.hpp>

#include "Synthetic.hpp"

namespace puppet::retarget {
namespace {

using glm::dvec3;
using testing::at;

TEST(Loop, RootContinuesAcrossLoops) {
    // A walk 0.6 m forward (+Z) per 1 s clip, bobbing up and down.
    std::vector<testing::PosePoints> poses;
    for (int i = 0; i <= 60; ++i) {
        const double t = i / 60.0;
        poses.push_back(testing::translated(
            testing::tPose(), {0, 0.02 * std::sin(2 * std::numbers::pi * t), 0.6 * t}));
    }
    const motion::Clip clip = testing::clipFrom(poses);
    const ClipBinding binding = *bindClip(clip);
    EXPECT_NEAR(glm::length(binding.loopOffset - dvec3(0, 0, 0.6)), 0, 1e-6);
    const Figure figure = testing::testFigure();
    Retargeter rt(figure);
    SampledPose scratch;
    Frame prev;
    const double k = binding.skeletonLegLength > 0
                         ? figure.legLengthPx / figure.heightPx / binding.skeletonLegLength
                         : 0;
    double maxStep = 0;
    for (int i = 0; i < 400; ++i) {  // 6.6 loops at 60 fps
        const double t = i / 60.0;
        Frame f;
        ASSERT_TRUE(stepClip(rt, clip, binding, t, {0, 1, 8}, scratch, f));
        EXPECT_EQ(scratch.loops, std::floor(t / binding.duration + 1e-12));
        if (i > 0) {
            const dvec3 step = f.root - prev.root;
            maxStep = std::max(maxStep, glm::length(step));
            EXPECT_NEAR(step.z, k * 0.6 / 60, 1e-6) << "frame " << i;
        }
        prev = f;
    }
    EXPECT_LT(maxStep, 2 * k * 0.6 / 60) << "no jump at a loop";
    EXPECT_NEAR(prev.root.z, k * 0.6 * 399 / 60.0, 1e-5) << "6.6 loops of travel";
}

TEST(Loop, NegativeAndHugeTimesStayInTheClip) {
    const motion::Clip clip = testing::clipFrom(
        {testing::tPose(), testing::translated(testing::tPose(), {1, 0, 0})}, 0.5);
    const ClipBinding binding = *bindClip(clip);
    SampledPose s;
    sampleLooped(clip, binding, -0.25, s);
    EXPECT_EQ(s.loops, -1);
    EXPECT_NEAR(s.points[at(Joint::Hip)].x, 0.5, 1e-6);
    EXPECT_NEAR(s.rootUnwrapped.x, -0.5, 1e-6);
    sampleLooped(clip, binding, 1e6 + 0.25, s);
    EXPECT_NEAR(s.points[at(Joint::Hip)].x, 0.5, 1e-3);
    const motion::Clip one = testing::clipFrom({testing::tPose()});
    const ClipBinding b1 = *bindClip(one);
    sampleLooped(one, b1, 12.0, s);
    EXPECT_EQ(s.loops, 0) << "a one-frame clip holds";
}

TEST(Loop, OnePassEndsOnTheClipsLastPoseWhereALoopStartsAgain) {
    // Three frames 0.5 s apart, the hips walking 1 m per frame: duration 1 s.
    const motion::Clip clip = testing::clipFrom(
        {testing::tPose(), testing::translated(testing::tPose(), {1, 0, 0}),
         testing::translated(testing::tPose(), {2, 0, 0})},
        0.5);
    const ClipBinding binding = *bindClip(clip);
    const double hip0 = testing::tPose()[at(Joint::Hip)].x;
    SampledPose s;
    sampleLooped(clip, binding, 1.0, s);
    EXPECT_EQ(s.loops, 1);
    EXPECT_NEAR(s.points[at(Joint::Hip)].x, hip0, 1e-9) << "a loop closes on the first pose";
    EXPECT_NEAR(s.rootUnwrapped.x, hip0 + 2, 1e-9);
    sampleOnce(clip, binding, 1.0, s);
    EXPECT_EQ(s.loops, 0);
    EXPECT_NEAR(s.points[at(Joint::Hip)].x, hip0 + 2, 1e-9) << "one pass ends on the last pose";
    EXPECT_NEAR(s.rootUnwrapped.x, hip0 + 2, 1e-9);
    sampleOnce(clip, binding, 0.75, s);
    EXPECT_NEAR(s.points[at(Joint::Hip)].x, hip0 + 1.5, 1e-9);
    sampleOnce(clip, binding, 7.0, s);
    EXPECT_NEAR(s.points[at(Joint::Hip)].x, hip0 + 2, 1e-9) << "clamped past the end";
    sampleOnce(clip, binding, -3.0, s);
    EXPECT_NEAR(s.points[at(Joint::Hip)].x, hip0, 1e-9) << "clamped before the start";
    sampleOnce(clip, binding, std::nan(""), s);
    EXPECT_NEAR(s.points[at(Joint::Hip)].x, hip0, 1e-9) << "a NaN time is the start";
}

}  // namespace
}  // namespace puppet::retarget
