#pragma once

// A kernel timer (timerfd on CLOCK_MONOTONIC) as an fd for the loop: for periodic work that must
// keep real time whatever the loop's Clock is (frame pacing of a headless display, a watchdog
// kick). Device timeouts use the loop's Timer instead, so tests can drive them on a FakeClock.

#include <cstdint>

#include <puppet/drivers/Clock.hpp>
#include <puppet/drivers/UniqueFd.hpp>

namespace puppet::drivers {

class TimerFd {
public:
    // Throws std::system_error when the kernel refuses.
    TimerFd();
    int fd() const { return fd_.get(); }
    // First expiry after `initial`, then every `interval` (zero: one-shot).
    void arm(Duration initial, Duration interval = Duration::zero());
    void disarm();
    // Expirations since the last read (0 if none); call when the fd is readable.
    std::uint64_t expirations();

private:
    UniqueFd fd_;
};

}  // namespace puppet::drivers
