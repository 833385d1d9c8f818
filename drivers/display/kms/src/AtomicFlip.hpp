#pragma once

// A page flip as the kernel's DRM_IOCTL_MODE_ATOMIC takes it, built once when the display opens:
// one object (the primary plane), its properties and their values in fixed arrays. A flip then
// only stores the new framebuffer and makes the ioctl, and allocates nothing; libdrm's
// drmModeAtomicCommit sorts and copies the request into freshly allocated arrays on every call,
// which is fine for a mode set but not for every frame. Private to the KMS display.

#include <array>
#include <cstddef>
#include <cstdint>
#include <drm.h>
#include <drm_mode.h>

namespace puppet::display::kms {

class AtomicFlip {
public:
    // The plane's properties in the order of values(): FB_ID first.
    struct PlaneProps {
        std::uint32_t fbId = 0, crtcId = 0, srcX = 0, srcY = 0, srcW = 0, srcH = 0, crtcX = 0,
                      crtcY = 0, crtcW = 0, crtcH = 0;
    };
    static constexpr std::size_t kProps = 10;

    AtomicFlip() = default;
    // The plane shows the whole w x h framebuffer on the whole CRTC.
    AtomicFlip(std::uint32_t plane, const PlaneProps& p, std::uint32_t crtc, std::uint32_t w,
               std::uint32_t h)
        : plane_(plane),
          props_{p.fbId, p.crtcId, p.srcX,  p.srcY,  p.srcW,
                 p.srcH, p.crtcX,  p.crtcY, p.crtcW, p.crtcH},
          values_{0, crtc, 0, 0, std::uint64_t{w} << 16, std::uint64_t{h} << 16,  // 16.16 fixed
                  0, 0,    w, h} {}

    // The ioctl's argument for showing framebuffer fb; it points into this object, which must
    // outlive the call and not move before it.
    drm_mode_atomic request(std::uint32_t fb, std::uint32_t flags) {
        values_[0] = fb;
        drm_mode_atomic a{};
        a.flags = flags;
        a.count_objs = 1;
        a.objs_ptr = reinterpret_cast<std::uintptr_t>(&plane_);
        a.count_props_ptr = reinterpret_cast<std::uintptr_t>(&count_);
        a.props_ptr = reinterpret_cast<std::uintptr_t>(props_.data());
        a.prop_values_ptr = reinterpret_cast<std::uintptr_t>(values_.data());
        return a;
    }

    std::uint32_t plane() const { return plane_; }
    const std::array<std::uint32_t, kProps>& props() const { return props_; }
    const std::array<std::uint64_t, kProps>& values() const { return values_; }

private:
    std::uint32_t plane_ = 0;
    std::uint32_t count_ = kProps;
    std::array<std::uint32_t, kProps> props_{};
    std::array<std::uint64_t, kProps> values_{};
};

}  // namespace puppet::display::kms
