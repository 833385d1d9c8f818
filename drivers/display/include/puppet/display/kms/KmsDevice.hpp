#pragma once

// What the page-flip loop needs from DRM and GBM, as an interface: the real one wraps libdrm
// and gbm (DrmDevice.cpp); the tests use a fake whose flip events arrive through a pipe, so
// the loop under test is the real loop.

#include <cstdint>
#include <functional>

#include <puppet/base/Result.hpp>

namespace puppet::display::kms {

using BufferId = std::uintptr_t;  // a gbm_bo* on the board; 0 is no buffer
using FramebufferId = std::uint32_t;

class KmsDevice {
public:
    virtual ~KmsDevice() = default;

    // The surface's buffers (gbm_surface).
    virtual bool hasFreeBuffers() const = 0;
    virtual Result<BufferId> lockFrontBuffer() = 0;  // after eglSwapBuffers
    virtual void releaseBuffer(BufferId buffer) = 0;

    // Framebuffers live on their buffer objects (gbm_bo user data; removed with the bo).
    virtual FramebufferId cachedFramebuffer(BufferId buffer) const = 0;  // 0: none yet
    virtual Result<FramebufferId> addFramebuffer(BufferId buffer) = 0;

    // Scanout, atomic (when the driver has it) and legacy.
    virtual bool hasAtomic() const = 0;
    virtual Status modesetAtomic(FramebufferId fb) = 0;  // blocking, ALLOW_MODESET
    virtual Status modesetLegacy(FramebufferId fb) = 0;  // drmModeSetCrtc
    virtual Status flipAtomic(FramebufferId fb) = 0;     // NONBLOCK | PAGE_FLIP_EVENT
    virtual Status flipLegacy(FramebufferId fb) = 0;     // drmModePageFlip with an event

    // Readable when flip events wait; handleEvents() calls `onFlip` once per completed flip.
    virtual int eventFd() const = 0;
    virtual Status handleEvents(const std::function<void()>& onFlip) = 0;
};

}  // namespace puppet::display::kms
