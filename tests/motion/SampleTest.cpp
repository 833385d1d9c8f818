#include <array>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>

#include <gtest/gtest.h>

#include <puppet/motion/Sample.hpp>
#include <puppet/testing/Allocations.hpp>

namespace puppet::motion {
namespace {

// Three frames 0.5 s apart; point k of frame f is at (k, f, -f).
Clip ramp() {
    Clip c;
    c.frameCount = 3;
    c.frameTime = 0.5;
    for (std::uint32_t f = 0; f < c.frameCount; ++f) {
        for (int k = 0; k < kClipPoints; ++k) {
            c.points.emplace_back(static_cast<float>(k), static_cast<float>(f),
                                  -static_cast<float>(f));
        }
    }
    return c;
}

std::array<glm::dvec3, kClipPoints> at(const Clip& c, double t, Wrap w) {
    std::array<glm::dvec3, kClipPoints> out{};
    sample(c, t, w, out);
    return out;
}

TEST(Sample, InterpolatesLinearlyBetweenFrames) {
    const Clip c = ramp();
    EXPECT_DOUBLE_EQ(c.duration(), 1.0);
    auto p = at(c, 0.25, Wrap::Clamp);
    EXPECT_DOUBLE_EQ(p[5].x, 5.0);
    EXPECT_DOUBLE_EQ(p[5].y, 0.5);
    EXPECT_DOUBLE_EQ(p[5].z, -0.5);
    p = at(c, 0.5, Wrap::Clamp);
    EXPECT_DOUBLE_EQ(p[17].y, 1.0);
    p = at(c, 0.875, Wrap::Clamp);
    EXPECT_DOUBLE_EQ(p[0].y, 1.75);
    EXPECT_DOUBLE_EQ(frameAt(c, 0.875, Wrap::Clamp), 1.75);
}

TEST(Sample, ClampHoldsTheEnds) {
    const Clip c = ramp();
    EXPECT_DOUBLE_EQ(at(c, -3, Wrap::Clamp)[0].y, 0.0);
    EXPECT_DOUBLE_EQ(at(c, 1.0, Wrap::Clamp)[0].y, 2.0);
    EXPECT_DOUBLE_EQ(at(c, 99, Wrap::Clamp)[0].y, 2.0);
    EXPECT_DOUBLE_EQ(frameAt(c, 99, Wrap::Clamp), 2.0);
}

TEST(Sample, RepeatWrapsModuloTheDuration) {
    const Clip c = ramp();
    EXPECT_DOUBLE_EQ(at(c, 1.25, Wrap::Repeat)[0].y, 0.5);
    EXPECT_DOUBLE_EQ(at(c, 1.0, Wrap::Repeat)[0].y, 0.0);  // the end is the next loop's start
    EXPECT_DOUBLE_EQ(at(c, 10.75, Wrap::Repeat)[0].y, 1.5);
    EXPECT_DOUBLE_EQ(at(c, -0.25, Wrap::Repeat)[0].y, 1.5);
    EXPECT_DOUBLE_EQ(frameAt(c, 2.5, Wrap::Repeat), 1.0);
    EXPECT_DOUBLE_EQ(frameAt(c, -1e-18, Wrap::Repeat), 0.0);
    const double f = frameAt(c, -1e-9, Wrap::Repeat);
    EXPECT_GE(f, 0.0);
    EXPECT_LT(f, 2.0);
}

TEST(Sample, DegenerateInputsGiveAPoseNotACrash) {
    Clip one = ramp();
    one.frameCount = 1;
    one.points.resize(kClipPoints);
    EXPECT_DOUBLE_EQ(at(one, 5, Wrap::Repeat)[3].x, 3.0);
    EXPECT_DOUBLE_EQ(frameAt(one, 5, Wrap::Clamp), 0.0);
    const Clip c = ramp();
    EXPECT_DOUBLE_EQ(at(c, std::numeric_limits<double>::quiet_NaN(), Wrap::Repeat)[0].y, 0.0);
    // Clamp: after the end holds the last frame, +infinity too; before the start the first.
    const double inf = std::numeric_limits<double>::infinity();
    EXPECT_DOUBLE_EQ(frameAt(c, inf, Wrap::Clamp), static_cast<double>(c.frameCount - 1));
    EXPECT_EQ(at(c, inf, Wrap::Clamp)[0], at(c, 1e9, Wrap::Clamp)[0]);
    EXPECT_DOUBLE_EQ(frameAt(c, -inf, Wrap::Clamp), 0.0);
    EXPECT_DOUBLE_EQ(frameAt(c, inf, Wrap::Repeat), 0.0);
    EXPECT_DOUBLE_EQ(frameAt(c, std::numeric_limits<double>::quiet_NaN(), Wrap::Clamp), 0.0);
    Clip broken = ramp();
    broken.points.resize(5);
    EXPECT_EQ(at(broken, 0.3, Wrap::Clamp)[0], glm::dvec3(0.0));
    Clip empty;
    empty.frameCount = 0;
    EXPECT_EQ(at(empty, 0.3, Wrap::Clamp)[0], glm::dvec3(0.0));
}

TEST(Sample, AllocatesNothing) {
    const Clip c = ramp();
    std::array<glm::dvec3, kClipPoints> out{};
    double sum = 0;
    const puppet::testing::CountAllocations count;
    for (int i = 0; i < 1000; ++i) {
        sample(c, 0.01 * i, Wrap::Repeat, out);
        sum += out[1].y + frameAt(c, 0.01 * i, Wrap::Clamp);
    }
    EXPECT_EQ(count.count(), 0u);
    EXPECT_GT(sum, 0);
}

}  // namespace
}  // namespace puppet::motion
