#pragma once

// The simulated board's clock. Simulated time is real time (CLOCK_MONOTONIC) plus the idle
// waits the simulation skips: when the kiosk has nothing to do but wait for its next timer (the
// next frame, the next script event, a timeout) and no real work is in flight, the loop jumps
// the clock to that deadline instead of sleeping. While work is in flight (the worker thread
// understanding a drawing or building a rig, a still being decoded, a frame being drawn)
// nothing is skipped, so every timestamp after it includes the real time the work took. Time
// the simulation spends on itself (laying a photo under the camera, waiting for the frame
// recorder) is paused out, but only while the worker is idle: while it works, that time is
// counted too, which can only make the measured latencies longer. Monotonic.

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
    // The simulation's own work (laying a photo under the camera, recording a frame): the clock
    // stands still from pause() to resume(), and the real time in between is not counted.
    void pause();
    void resume();
    bool paused() const { return paused_.load(); }
    // Net time added to real time (skipped idle waits minus paused work).
    drivers::Duration skipped() const { return drivers::Duration(offsetNs_.load()); }

private:
    static std::int64_t realNs();

    std::atomic<std::int64_t> offsetNs_{0};
    mutable std::atomic<std::int64_t> lastNs_{0};  // the latest time reported, ns since epoch
    std::atomic<bool> paused_{false};
    std::int64_t pausedAtNs_ = 0;    // the clock's value while paused
    std::int64_t pausedRealNs_ = 0;  // real time when it was paused
};

// Pauses a SimClock for a scope when `when` holds (and the clock is not paused already).
class SimPause {
public:
    SimPause(SimClock& clock, bool when) : clock_(when && !clock.paused() ? &clock : nullptr) {
        if (clock_ != nullptr) {
            clock_->pause();
        }
    }
    ~SimPause() {
        if (clock_ != nullptr) {
            clock_->resume();
        }
    }
    SimPause(const SimPause&) = delete;
    SimPause& operator=(const SimPause&) = delete;

private:
    SimClock* clock_;
};

}  // namespace puppet::firmware
