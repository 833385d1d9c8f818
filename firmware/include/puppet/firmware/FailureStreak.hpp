#pragma once

// A failure that can repeat every frame (a display that cannot begin frames, a frame the
// renderer refuses): the log says so when it starts, every `logEvery` while it lasts and once
// when it ends, never 60 times a second; the caller decides when it has lasted too long.

#include <cstdint>
#include <string>

#include <puppet/drivers/Clock.hpp>

namespace puppet::firmware {

class FailureStreak {
public:
    explicit FailureStreak(drivers::Duration logEvery = std::chrono::seconds(10))
        : logEvery_(logEvery) {}

    // Counts a failure at `t`; true when it is to be logged (the first of a streak, then the
    // first after each `logEvery`).
    bool failed(drivers::Instant t);
    // The streak is over: how many failures it had (0 when there was none).
    std::uint64_t ended();

    bool failing() const { return count_ > 0; }
    std::uint64_t count() const { return count_; }
    // Since the streak's first failure (0 when not failing).
    drivers::Duration lasted(drivers::Instant t) const;
    // "N frames in S s", for the log.
    std::string tally(drivers::Instant t) const;

private:
    drivers::Duration logEvery_;
    std::uint64_t count_ = 0;
    drivers::Instant since_{}, loggedAt_{};
};

}  // namespace puppet::firmware
