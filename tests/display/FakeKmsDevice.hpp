#pragma once

// A KmsDevice for tests: a pool of buffer objects like a gbm_surface's, framebuffers cached on
// them, scanout calls recorded, and flip events delivered through a pipe (so the presenter's
// poll() is the real one). It checks the rules the real hardware punishes: no buffer is
// released while it is on screen or waiting to be, and no more buffers are locked than exist.

#include <algorithm>
#include <deque>
#include <set>
#include <string>
#include <unistd.h>
#include <vector>

#include <puppet/display/kms/KmsDevice.hpp>

namespace puppet::display::kms {

class FakeKmsDevice final : public KmsDevice {
public:
    explicit FakeKmsDevice(int buffers = 3, bool atomic = true) : atomic_(atomic) {
        for (int i = 1; i <= buffers; ++i) {
            free_.push_back(static_cast<BufferId>(i));
        }
        fbOf_.assign(static_cast<std::size_t>(buffers + 1), 0);
        if (::pipe(pipe_) != 0) {
            pipe_[0] = pipe_[1] = -1;
        }
    }
    ~FakeKmsDevice() override {
        ::close(pipe_[0]);
        ::close(pipe_[1]);
    }

    // What the "GPU" rendered into: swap makes the next free buffer the front buffer.
    bool hasFreeBuffers() const override { return !free_.empty(); }
    Result<BufferId> lockFrontBuffer() override {
        if (free_.empty()) {
            violations.push_back("lock with no free buffer");
            return fail(Errc::DeviceError, "no free buffer");
        }
        const BufferId b = free_.front();  // the one released longest ago, as gbm does
        free_.pop_front();
        locked_.insert(b);
        return b;
    }
    void releaseBuffer(BufferId b) override {
        if (b == onScreen || b == inFlight) {
            violations.push_back("released buffer " + std::to_string(b) + " while scanned out");
        }
        if (locked_.erase(b) == 0) {
            violations.push_back("released buffer " + std::to_string(b) + " not locked");
        }
        free_.push_back(b);
        ++releases;
    }
    FramebufferId cachedFramebuffer(BufferId b) const override { return fbOf_[b]; }
    Result<FramebufferId> addFramebuffer(BufferId b) override {
        ++framebuffersAdded;
        fbOf_[b] = 100 + static_cast<FramebufferId>(b);
        return fbOf_[b];
    }
    bool hasAtomic() const override { return atomic_; }
    Status modesetAtomic(FramebufferId fb) override {
        ++atomicCalls;
        if (failAtomic) {
            return fail(Errc::DeviceError, "EINVAL");
        }
        return modeset(fb);
    }
    Status modesetLegacy(FramebufferId fb) override {
        ++legacyCalls;
        return modeset(fb);
    }
    Status flipAtomic(FramebufferId fb) override {
        ++atomicCalls;
        if (failAtomic) {
            return fail(Errc::DeviceError, "EINVAL");
        }
        return flip(fb);
    }
    Status flipLegacy(FramebufferId fb) override {
        ++legacyCalls;
        return flip(fb);
    }
    int eventFd() const override { return pipe_[0]; }
    Status handleEvents(const std::function<void()>& onFlip) override {
        char c = 0;
        if (::read(pipe_[0], &c, 1) == 1) {
            onScreen = inFlight;
            inFlight = 0;
            onFlip();
        }
        return {};
    }

    // The display's vblank: the queued flip completes.
    void vsync() {
        const char c = 1;
        if (::write(pipe_[1], &c, 1) != 1) {
            violations.push_back("pipe write failed");
        }
    }

    bool autoVsync = true;  // complete each flip at once
    bool failAtomic = false;
    bool loseFlipEvents = false;
    int busyModesets = 0;  // the next modesets fail with EBUSY
    int framebuffersAdded = 0, atomicCalls = 0, legacyCalls = 0, modesets = 0, flipsQueued = 0,
        releases = 0;
    BufferId onScreen = 0, inFlight = 0;
    std::vector<std::string> violations;

private:
    BufferId bufferOf(FramebufferId fb) const { return static_cast<BufferId>(fb - 100); }
    Status modeset(FramebufferId fb) {
        if (busyModesets > 0) {  // a flip the driver still holds
            --busyModesets;
            return fail(Errc::DeviceError, "EBUSY");
        }
        ++modesets;
        onScreen = bufferOf(fb);
        return {};
    }
    Status flip(FramebufferId fb) {
        if (inFlight != 0) {
            violations.push_back("flip queued while another is in flight (EBUSY)");
            return fail(Errc::DeviceError, "EBUSY");
        }
        ++flipsQueued;
        if (loseFlipEvents) {  // the flip happens, but its event never reaches the fd
            onScreen = bufferOf(fb);
            return {};
        }
        inFlight = bufferOf(fb);
        if (autoVsync) {
            vsync();
        }
        return {};
    }

    bool atomic_;
    std::deque<BufferId> free_;
    std::set<BufferId> locked_;
    std::vector<FramebufferId> fbOf_;
    int pipe_[2] = {-1, -1};
};

}  // namespace puppet::display::kms
