#include <algorithm>
#include <cerrno>
#include <sys/timerfd.h>
#include <system_error>
#include <unistd.h>

#include <puppet/drivers/TimerFd.hpp>

namespace puppet::drivers {

namespace {

timespec toTimespec(Duration d) {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(d.count() / 1000000000);
    ts.tv_nsec = static_cast<long>(d.count() % 1000000000);
    return ts;
}

}  // namespace

TimerFd::TimerFd() : fd_(::timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC)) {
    if (!fd_) {
        throw std::system_error(errno, std::generic_category(), "timerfd_create");
    }
}

void TimerFd::arm(Duration initial, Duration interval) {
    itimerspec spec{};
    // An all-zero it_value would disarm: the earliest expiry is 1 ns.
    spec.it_value = toTimespec(std::max(initial, Duration(1)));
    spec.it_interval = toTimespec(interval);
    if (::timerfd_settime(fd_.get(), 0, &spec, nullptr) != 0) {
        throw std::system_error(errno, std::generic_category(), "timerfd_settime");
    }
}

void TimerFd::disarm() {
    itimerspec spec{};
    ::timerfd_settime(fd_.get(), 0, &spec, nullptr);
}

std::uint64_t TimerFd::expirations() {
    std::uint64_t n = 0;
    if (::read(fd_.get(), &n, sizeof n) != static_cast<ssize_t>(sizeof n)) {
        return 0;
    }
    return n;
}

}  // namespace puppet::drivers
