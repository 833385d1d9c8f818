#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <system_error>
#include <unistd.h>

#include <puppet/drivers/UniqueFd.hpp>

namespace puppet::drivers {

void UniqueFd::reset(int fd) {
    if (fd_ >= 0 && fd_ != fd) {
        // Linux closes the fd even when close() reports EINTR, so never retry.
        ::close(fd_);
    }
    fd_ = fd;
}

Pipe makePipe() {
    int fds[2] = {-1, -1};
    if (::pipe2(fds, O_NONBLOCK | O_CLOEXEC) != 0) {
        throw std::system_error(errno, std::generic_category(), "pipe2");
    }
    return Pipe{UniqueFd(fds[0]), UniqueFd(fds[1])};
}

std::string errnoText(int err) {
    char buf[128];
    // GNU strerror_r returns a pointer that may or may not be buf.
    const char* text = ::strerror_r(err, buf, sizeof buf);
    return text ? std::string(text) : std::string("errno ") + std::to_string(err);
}

}  // namespace puppet::drivers
