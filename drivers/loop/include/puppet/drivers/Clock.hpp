#pragma once

// Monotonic time for every device and timer. The real clock is CLOCK_MONOTONIC (which is what
// std::chrono::steady_clock reads on Linux, and what V4L2, evdev and GPIO event timestamps use);
// tests drive a FakeClock by hand.

#include <chrono>
#include <cstdint>

struct timespec;
struct timeval;

namespace puppet::drivers {

using Duration = std::chrono::nanoseconds;
using Instant = std::chrono::steady_clock::time_point;

class Clock {
public:
    virtual ~Clock() = default;
    virtual Instant now() const = 0;
};

// CLOCK_MONOTONIC.
class MonotonicClock final : public Clock {
public:
    Instant now() const override { return std::chrono::steady_clock::now(); }
};

// The process-wide real clock (never destroyed).
const Clock& monotonicClock();

// Time that moves only when a test says so. Starts at 1000 s so that "zero" is never a valid time.
class FakeClock final : public Clock {
public:
    FakeClock() = default;
    explicit FakeClock(Instant start) : now_(start) {}
    Instant now() const override { return now_; }
    void set(Instant t) { now_ = t; }
    void advance(Duration d) { now_ += d; }

private:
    Instant now_ = Instant{} + std::chrono::seconds(1000);
};

// A CLOCK_MONOTONIC timestamp from the kernel (timespec, timeval or nanoseconds).
Instant fromTimespec(const timespec& ts);
Instant fromTimeval(const timeval& tv);
Instant fromNanoseconds(std::int64_t ns);
void toTimeval(Instant t, timeval& tv);

// A device timestamp if it is plausibly on the same clock as `now` (within `tolerance`), else
// `now`. Some kernels stamp GPIO and input events with CLOCK_REALTIME; mixing bases would fire
// long-press timers at once or never.
Instant plausibleTimestamp(Instant reported, Instant now,
                           Duration tolerance = std::chrono::seconds(10));

// Milliseconds as a double, for log messages.
double toMilliseconds(Duration d);

}  // namespace puppet::drivers
