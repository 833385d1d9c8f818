#pragma once

// The owner of one POSIX file descriptor: closed exactly once, on destruction or reset().

#include <string>
#include <utility>

namespace puppet::drivers {

class UniqueFd {
public:
    UniqueFd() = default;
    explicit UniqueFd(int fd) : fd_(fd) {}
    UniqueFd(const UniqueFd&) = delete;
    UniqueFd& operator=(const UniqueFd&) = delete;
    UniqueFd(UniqueFd&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
    UniqueFd& operator=(UniqueFd&& other) noexcept {
        if (this != &other) {
            reset(std::exchange(other.fd_, -1));
        }
        return *this;
    }
    ~UniqueFd() { reset(); }

    int get() const { return fd_; }
    explicit operator bool() const { return fd_ >= 0; }
    // Gives up ownership without closing.
    int release() { return std::exchange(fd_, -1); }
    // Closes the held descriptor (if any) and takes `fd`.
    void reset(int fd = -1);

private:
    int fd_ = -1;
};

// A pipe whose ends are non-blocking and close-on-exec. Throws std::system_error on failure.
struct Pipe {
    UniqueFd read;
    UniqueFd write;
};
Pipe makePipe();

// strerror_r as a std::string, for messages.
std::string errnoText(int err);

}  // namespace puppet::drivers
