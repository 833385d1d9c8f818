#include <algorithm>
#include <chrono>

#include <puppet/firmware/SimClock.hpp>

namespace puppet::firmware {

std::int64_t SimClock::realNs() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

drivers::Instant SimClock::now() const {
    if (paused_.load()) {
        return drivers::Instant(std::chrono::nanoseconds(pausedAtNs_));
    }
    std::int64_t t = realNs() + offsetNs_.load();
    // Monotonic whatever happens: never before what was already reported.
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

void SimClock::pause() {
    if (paused_.load()) {
        return;
    }
    pausedAtNs_ = now().time_since_epoch().count();
    pausedRealNs_ = realNs();
    paused_ = true;
}

void SimClock::resume() {
    if (!paused_.load()) {
        return;
    }
    // Continue from exactly where it stood.
    offsetNs_ = pausedAtNs_ - realNs();
    lastNs_ = std::max(lastNs_.load(), pausedAtNs_);
    paused_ = false;
}

}  // namespace puppet::firmware
