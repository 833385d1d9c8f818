#pragma once

// The simulated board's clock. Simulated time is real time (CLOCK_MONOTONIC) plus the idle
// waits the simulation skips: when the kiosk has nothing to do but wait for its next timer (the
// next frame, the next script event, a timeout) and no real work is in flight, the loop jumps
// the clock to that deadline instead of sleeping. While work is in flight (the worker thread
// understanding a drawing or building a rig, a frame being drawn) nothing is skipped, so every
// timestamp after it includes the real time the work took. Time the simulation spends on its own
// recording (encoding PNG frames) is not part of the kiosk's work and is excluded, except while
// the worker is busy (then it is counted, which can only make measured latencies longer).
// Monotonic: never goes backwards.

#include <atomic>
#include <cstdint>

#include <puppet/drivers/Clock.hpp>

namespace puppet::firmware {

class SimClock final : public drivers::Clock {
public:
    SimClock() = default;
    drivers::Instant now() const override;

    // Jumps forward by `d` (> 0); negative or zero does nothing.
    void skip(drivers::Duration d);
    // Takes back `d` of real time that the simulation spent on itself; never moves the clock
    // before the latest time it has reported.
    void exclude(drivers::Duration d);
    drivers::Duration skipped() const { return drivers::Duration(offsetNs_.load()); }

private:
    std::atomic<std::int64_t> offsetNs_{0};
    mutable std::atomic<std::int64_t> lastNs_{0};  // the latest time reported, ns since epoch
};

}  // namespace puppet::firmware
