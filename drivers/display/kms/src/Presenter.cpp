#include <cerrno>
#include <cstring>
#include <poll.h>
#include <string>

#include <puppet/base/Log.hpp>
#include <puppet/display/kms/Presenter.hpp>

namespace puppet::display::kms {

Presenter::Presenter(KmsDevice& device, bool preferAtomic)
    : device_(device), atomic_(preferAtomic && device.hasAtomic()) {}

Presenter::~Presenter() {
    if (pending_ != 0) {
        (void)waitForFlip(std::chrono::milliseconds(200));
    }
    if (pending_ != 0) {
        device_.releaseBuffer(pending_);
    }
    if (scanout_ != 0) {
        device_.releaseBuffer(scanout_);
    }
}

void Presenter::flipped() {
    if (pending_ == 0) {
        return;  // a stray event (after a failed flip)
    }
    if (scanout_ != 0) {
        device_.releaseBuffer(scanout_);  // no longer on screen: the surface may reuse it
    }
    scanout_ = pending_;
    pending_ = 0;
    ++flips_;
}

Status Presenter::dispatch() {
    pollfd p{device_.eventFd(), POLLIN, 0};
    if (::poll(&p, 1, 0) <= 0 || (p.revents & POLLIN) == 0) {
        return {};  // nothing to read: reading now would block
    }
    return device_.handleEvents([this] { flipped(); });
}

Status Presenter::waitForFlip(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (pending_ != 0) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) {
            return fail(Errc::DeviceError,
                        "page flip did not complete in " + std::to_string(timeout.count()) + " ms");
        }
        pollfd p{device_.eventFd(), POLLIN, 0};
        const int n = ::poll(&p, 1, static_cast<int>(left.count()));
        if (n < 0) {
            if (errno == EINTR) {
                continue;
            }
            return fail(Errc::DeviceError,
                        std::string("poll on the DRM device: ") + std::strerror(errno));
        }
        if (n > 0 && (p.revents & POLLIN) == 0) {
            // Reading now would block (the device fd is blocking): an error, not an event.
            return fail(Errc::DeviceError,
                        "the DRM device reported an error while waiting for a flip");
        }
        if (n > 0) {
            if (auto st = device_.handleEvents([this] { flipped(); }); !st) {
                return st;
            }
        }
    }
    return {};
}

Status Presenter::awaitFlip(std::chrono::milliseconds timeout) {
    if (auto st = waitForFlip(timeout); !st) {
        if (pending_ == 0 || ++missedFlips_ < kMissedFlipsBeforeModeset) {
            return st;
        }
        log::warning("display", st.error().message + ", " + std::to_string(missedFlips_) +
                                    " times in a row: its event is taken as lost and the mode "
                                    "is set again");
        flipped();
        modeSet_ = false;
        recovering_ = true;
    }
    missedFlips_ = 0;
    return {};
}

Status Presenter::present(std::chrono::milliseconds flipTimeout) {
    if (auto st = awaitFlip(flipTimeout); !st) {
        return st;
    }
    const bool recovering = recovering_;
    auto buffer = device_.lockFrontBuffer();
    if (!buffer) {
        return tl::unexpected(buffer.error());
    }
    FramebufferId fb = device_.cachedFramebuffer(*buffer);
    if (fb == 0) {
        auto added = device_.addFramebuffer(*buffer);
        if (!added) {
            device_.releaseBuffer(*buffer);
            return tl::unexpected(added.error());
        }
        fb = *added;
    }
    if (!modeSet_) {
        Status st = atomic_ ? device_.modesetAtomic(fb) : device_.modesetLegacy(fb);
        // After a flip taken as lost the driver may still hold it (EBUSY): that says nothing
        // about atomic commits, and the next frame sets the mode again.
        if (!st && atomic_ && !recovering) {
            log::warning("display",
                         "atomic modeset failed (" + st.error().message + "); using legacy KMS");
            atomic_ = false;
            st = device_.modesetLegacy(fb);
        }
        if (!st) {
            device_.releaseBuffer(*buffer);
            return st;
        }
        modeSet_ = true;
        recovering_ = false;
        if (scanout_ != 0) {
            device_.releaseBuffer(scanout_);
        }
        scanout_ = *buffer;
        if (recovering) {
            // The lost flip's event, should it come after all, must not complete the next flip.
            pollfd p{device_.eventFd(), POLLIN, 0};
            while (::poll(&p, 1, 0) > 0 && (p.revents & POLLIN) != 0) {
                if (!device_.handleEvents([] {})) {
                    break;
                }
            }
        }
        return {};
    }
    Status st = atomic_ ? device_.flipAtomic(fb) : device_.flipLegacy(fb);
    if (!st && atomic_) {
        log::warning("display",
                     "atomic page flip failed (" + st.error().message + "); using legacy KMS");
        atomic_ = false;
        st = device_.flipLegacy(fb);
    }
    if (!st) {
        device_.releaseBuffer(*buffer);
        return st;
    }
    pending_ = *buffer;
    return {};
}

}  // namespace puppet::display::kms
