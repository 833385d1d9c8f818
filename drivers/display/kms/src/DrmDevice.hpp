#pragma once

// The real KmsDevice: a DRM card (connector, CRTC, primary plane, mode) and a GBM surface on
// it. Private to the KMS display.

#include <memory>
#include <string>

#include <gbm.h>
#include <xf86drm.h>
#include <xf86drmMode.h>

#include <puppet/base/Result.hpp>
#include <puppet/display/Factory.hpp>
#include <puppet/display/kms/KmsDevice.hpp>
#include <puppet/display/kms/KmsLogic.hpp>

#include "AtomicFlip.hpp"

namespace puppet::display::kms {

// An open file descriptor.
class UniqueFd {
public:
    UniqueFd() = default;
    explicit UniqueFd(int fd) : fd_(fd) {}
    ~UniqueFd();
    UniqueFd(UniqueFd&& o) noexcept : fd_(o.release()) {}
    UniqueFd& operator=(UniqueFd&& o) noexcept;
    UniqueFd(const UniqueFd&) = delete;
    UniqueFd& operator=(const UniqueFd&) = delete;
    int get() const { return fd_; }
    int release() {
        const int f = fd_;
        fd_ = -1;
        return f;
    }

private:
    int fd_ = -1;
};

struct GbmDeviceDeleter {
    void operator()(gbm_device* d) const { gbm_device_destroy(d); }
};
struct GbmSurfaceDeleter {
    void operator()(gbm_surface* s) const { gbm_surface_destroy(s); }
};
struct CrtcDeleter {
    void operator()(drmModeCrtc* c) const { drmModeFreeCrtc(c); }
};

class DrmDevice final : public KmsDevice {
public:
    // Opens the card (config.kmsDevice or the first card with a connected output), picks the
    // connector, mode and CRTC, and creates the GBM device and a scanout surface.
    static Result<std::unique_ptr<DrmDevice>> open(const DisplayConfig& config);
    ~DrmDevice() override;
    // Gives the CRTC back as it was found (the console's framebuffer, or off). Once; the
    // destructor does it if nobody did. The display calls it before its EGL surface goes, whose
    // buffers (one of them on the screen) the GBM platform frees: the kernel would turn the
    // CRTC off first, a black flash at every restart.
    void restoreCrtc();

    gbm_device* gbm() const { return gbm_.get(); }
    gbm_surface* surface() const { return surface_.get(); }
    int width() const { return mode_.hdisplay; }
    int height() const { return mode_.vdisplay; }
    double refreshHz() const;
    const std::string& description() const { return description_; }
    std::uint32_t format() const { return format_; }

    bool hasFreeBuffers() const override;
    Result<BufferId> lockFrontBuffer() override;
    void releaseBuffer(BufferId buffer) override;
    FramebufferId cachedFramebuffer(BufferId buffer) const override;
    Result<FramebufferId> addFramebuffer(BufferId buffer) override;
    bool hasAtomic() const override { return atomic_; }
    Status modesetAtomic(FramebufferId fb) override;
    Status modesetLegacy(FramebufferId fb) override;
    Status flipAtomic(FramebufferId fb) override;
    Status flipLegacy(FramebufferId fb) override;
    int eventFd() const override { return fd_.get(); }
    Status handleEvents(const std::function<void()>& onFlip) override;

private:
    DrmDevice() = default;
    Status findAtomicProperties();

    struct Props {
        std::uint32_t connectorCrtcId = 0;
        std::uint32_t crtcModeId = 0, crtcActive = 0;
        AtomicFlip::PlaneProps plane;
    };

    UniqueFd fd_;
    std::string description_;
    std::uint32_t connectorId_ = 0, crtcId_ = 0, planeId_ = 0;
    std::uint32_t format_ = GBM_FORMAT_XRGB8888;
    drmModeModeInfo mode_{};
    std::uint32_t modeBlob_ = 0;
    bool atomic_ = false;
    Props props_;
    AtomicFlip flip_;                                      // built with props_: every atomic flip
    std::unique_ptr<drmModeCrtc, CrtcDeleter> savedCrtc_;  // restored on exit
    // Declared after the fd: destroyed before it (surface before device).
    std::unique_ptr<gbm_device, GbmDeviceDeleter> gbm_;
    std::unique_ptr<gbm_surface, GbmSurfaceDeleter> surface_;
    static thread_local const std::function<void()>* current_;
};

}  // namespace puppet::display::kms
