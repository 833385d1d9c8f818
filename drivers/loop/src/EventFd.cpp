#include <cerrno>
#include <sys/eventfd.h>
#include <system_error>
#include <unistd.h>

#include <puppet/drivers/EventFd.hpp>

namespace puppet::drivers {

EventFd::EventFd() : fd_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {
    if (!fd_) {
        throw std::system_error(errno, std::generic_category(), "eventfd");
    }
}

void EventFd::signal(std::uint64_t n) const {
    // EAGAIN (counter saturated) still leaves the fd readable.
    [[maybe_unused]] const auto r = ::write(fd_.get(), &n, sizeof n);
}

std::uint64_t EventFd::drain() const {
    std::uint64_t value = 0;
    if (::read(fd_.get(), &value, sizeof value) != static_cast<ssize_t>(sizeof value)) {
        return 0;
    }
    return value;
}

}  // namespace puppet::drivers
