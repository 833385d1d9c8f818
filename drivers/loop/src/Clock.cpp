#include <sys/time.h>
#include <time.h>

#include <puppet/drivers/Clock.hpp>

namespace puppet::drivers {

const Clock& monotonicClock() {
    static const MonotonicClock clock;
    return clock;
}

Instant fromTimespec(const timespec& ts) {
    return Instant{} + std::chrono::seconds(ts.tv_sec) + std::chrono::nanoseconds(ts.tv_nsec);
}

Instant fromTimeval(const timeval& tv) {
    return Instant{} + std::chrono::seconds(tv.tv_sec) + std::chrono::microseconds(tv.tv_usec);
}

Instant fromNanoseconds(std::int64_t ns) {
    return Instant{} + std::chrono::nanoseconds(ns);
}

void toTimeval(Instant t, timeval& tv) {
    const auto us = std::chrono::duration_cast<std::chrono::microseconds>(t.time_since_epoch());
    tv.tv_sec = static_cast<time_t>(us.count() / 1000000);
    tv.tv_usec = static_cast<suseconds_t>(us.count() % 1000000);
}

Instant plausibleTimestamp(Instant reported, Instant now, Duration tolerance) {
    const auto diff = reported > now ? reported - now : now - reported;
    return diff <= tolerance ? reported : now;
}

double toMilliseconds(Duration d) {
    return std::chrono::duration<double, std::milli>(d).count();
}

}  // namespace puppet::drivers
