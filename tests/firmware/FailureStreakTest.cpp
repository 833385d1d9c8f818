#include <chrono>
#include <vector>

#include <gtest/gtest.h>

#include <puppet/firmware/FailureStreak.hpp>

namespace puppet::firmware {
namespace {

using namespace std::chrono_literals;

TEST(FailureStreak, LogsTheFirstFailureThenOncePerPeriodAndCountsTheStreak) {
    FailureStreak s(10s);
    const drivers::Instant t0{};
    std::vector<int> logged;             // frame numbers whose failure was to be logged
    for (int f = 0; f < 60 * 25; ++f) {  // 25 s of failing frames at 60 fps
        if (s.failed(t0 + f * 16667us)) {
            logged.push_back(f);
        }
    }
    EXPECT_EQ(logged, (std::vector<int>{0, 600, 1200})) << "at 0, 10 and 20 s";
    EXPECT_TRUE(s.failing());
    EXPECT_EQ(s.count(), 1500u);
    const drivers::Instant last = t0 + 1499 * 16667us;
    EXPECT_EQ(std::chrono::duration_cast<std::chrono::milliseconds>(s.lasted(last)).count(), 24983);
    EXPECT_EQ(s.tally(last), "1500 frames in 24 s");
    EXPECT_EQ(s.ended(), 1500u);
    EXPECT_FALSE(s.failing());
    EXPECT_EQ(s.lasted(last), drivers::Duration{0});
    EXPECT_EQ(s.ended(), 0u) << "nothing to end twice";
}

TEST(FailureStreak, ANewStreakIsLoggedAtOnce) {
    FailureStreak s(10s);
    const drivers::Instant t0{};
    EXPECT_TRUE(s.failed(t0));
    EXPECT_FALSE(s.failed(t0 + 1s));
    s.ended();
    EXPECT_TRUE(s.failed(t0 + 2s)) << "a failure after a good frame starts again";
    EXPECT_EQ(s.tally(t0 + 2s), "1 frame in 0 s");
}

}  // namespace
}  // namespace puppet::firmware
