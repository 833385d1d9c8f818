#include <chrono>

#include <puppet/firmware/FailureStreak.hpp>

namespace puppet::firmware {

bool FailureStreak::failed(drivers::Instant t) {
    if (count_++ == 0) {
        since_ = loggedAt_ = t;
        return true;
    }
    if (t - loggedAt_ >= logEvery_) {
        loggedAt_ = t;
        return true;
    }
    return false;
}

std::uint64_t FailureStreak::ended() {
    const std::uint64_t n = count_;
    count_ = 0;
    return n;
}

drivers::Duration FailureStreak::lasted(drivers::Instant t) const {
    return count_ > 0 ? t - since_ : drivers::Duration{0};
}

std::string FailureStreak::tally(drivers::Instant t) const {
    const auto s = std::chrono::duration_cast<std::chrono::seconds>(lasted(t));
    return std::to_string(count_) + (count_ == 1 ? " frame" : " frames") + " in " +
           std::to_string(s.count()) + " s";
}

}  // namespace puppet::firmware
