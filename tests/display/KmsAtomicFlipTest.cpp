// The prepared atomic flip (drivers/display/kms/src/AtomicFlip.hpp) against the kernel's ABI:
// what DRM_IOCTL_MODE_ATOMIC reads from the request it builds.

#include <cstdint>

#include <gtest/gtest.h>

#include "AtomicFlip.hpp"

namespace puppet::display::kms {
namespace {

template <class T>
const T* at(std::uint64_t ptr) {
    return reinterpret_cast<const T*>(static_cast<std::uintptr_t>(ptr));
}

AtomicFlip::PlaneProps someProps() {
    // Property ids as a driver numbers them: arbitrary, distinct.
    return {.fbId = 17, .crtcId = 20, .srcX = 9, .srcY = 10, .srcW = 11, .srcH = 12,
            .crtcX = 13, .crtcY = 14, .crtcW = 15, .crtcH = 16};
}

TEST(KmsAtomicFlip, OnePlaneWithTenPropertiesShowingTheWholeFramebuffer) {
    AtomicFlip flip(31, someProps(), 42, 800, 480);
    const drm_mode_atomic a = flip.request(7, DRM_MODE_ATOMIC_NONBLOCK | DRM_MODE_PAGE_FLIP_EVENT);
    EXPECT_EQ(a.flags, DRM_MODE_ATOMIC_NONBLOCK | DRM_MODE_PAGE_FLIP_EVENT);
    ASSERT_EQ(a.count_objs, 1u);
    EXPECT_EQ(at<std::uint32_t>(a.objs_ptr)[0], 31u);
    ASSERT_EQ(at<std::uint32_t>(a.count_props_ptr)[0], 10u);
    const std::uint32_t ids[] = {17, 20, 9, 10, 11, 12, 13, 14, 15, 16};
    const std::uint64_t values[] = {7, 42, 0, 0, 800u << 16, 480u << 16, 0, 0, 800, 480};
    for (int i = 0; i < 10; ++i) {
        EXPECT_EQ(at<std::uint32_t>(a.props_ptr)[i], ids[i]) << i;
        EXPECT_EQ(at<std::uint64_t>(a.prop_values_ptr)[i], values[i]) << i;
    }
    EXPECT_EQ(a.user_data, 0u);
    EXPECT_EQ(a.reserved, 0u);
}

TEST(KmsAtomicFlip, TheNextFlipChangesOnlyTheFramebuffer) {
    AtomicFlip flip(31, someProps(), 42, 1920, 1080);
    const drm_mode_atomic first = flip.request(7, 0);
    const std::uint64_t src = at<std::uint64_t>(first.prop_values_ptr)[4];
    const drm_mode_atomic second = flip.request(8, 0);
    EXPECT_EQ(second.prop_values_ptr, first.prop_values_ptr);  // the same arrays, reused
    EXPECT_EQ(at<std::uint64_t>(second.prop_values_ptr)[0], 8u);
    EXPECT_EQ(at<std::uint64_t>(second.prop_values_ptr)[4], src);
    EXPECT_EQ(src, std::uint64_t{1920} << 16);
}

}  // namespace
}  // namespace puppet::display::kms
