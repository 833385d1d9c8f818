#pragma once

// An eventfd: a counter other threads (or a fake device) bump to wake the loop.

#include <cstdint>

#include <puppet/drivers/UniqueFd.hpp>

namespace puppet::drivers {

class EventFd {
public:
    // Non-blocking, close-on-exec. Throws std::system_error when the kernel refuses.
    EventFd();
    int fd() const { return fd_.get(); }
    // Thread-safe; async-signal-safe.
    void signal(std::uint64_t n = 1) const;
    // The accumulated count since the last drain (0 if none).
    std::uint64_t drain() const;

private:
    UniqueFd fd_;
};

}  // namespace puppet::drivers
