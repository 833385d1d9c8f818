#include <algorithm>
#include <chrono>

#include <puppet/firmware/SimClock.hpp>

namespace puppet::firmware {

drivers::Instant SimClock::now() const {
    const std::int64_t real = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                  std::chrono::steady_clock::now().time_since_epoch())
                                  .count();
    std::int64_t t = real + offsetNs_.load();
    // Monotonic even after exclude(): never before what was already reported.
    std::int64_t last = lastNs_.load();
    while (t > last && !lastNs_.compare_exchange_weak(last, t)) {
    }
    t = std::max(t, lastNs_.load());
    return drivers::Instant(std::chrono::nanoseconds(t));
}

void SimClock::skip(drivers::Duration d) {
    if (d.count() > 0) {
        offsetNs_ += d.count();
    }
}

void SimClock::exclude(drivers::Duration d) {
    if (d.count() > 0) {
        offsetNs_ -= d.count();
    }
}

}  // namespace puppet::firmware
