// On the board: opens the real DRM/KMS display, shows a few frames and checks the page flips.
// Skipped (exit 77 semantics through GTEST_SKIP) where there is no /dev/dri card.

#include <filesystem>

#include <GLES2/gl2.h>
#include <gtest/gtest.h>

#include <puppet/display/KmsDisplay.hpp>

namespace puppet::display {
namespace {

TEST(KmsHardware, ShowsFramesWithPageFlips) {
    std::error_code ec;
    if (!std::filesystem::exists("/dev/dri", ec)) {
        GTEST_SKIP() << "no /dev/dri on this machine";
    }
    DisplayConfig config;
    auto d = openKmsDisplay(config);
    ASSERT_TRUE(d) << d.error().message;
    for (int i = 0; i < 30; ++i) {
        auto f = (*d)->beginFrame();
        ASSERT_TRUE(f) << f.error().message;
        glClearColor(static_cast<float>(i) / 30.0f, 0.3f, 0.6f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT);
        ASSERT_TRUE((*d)->present());
    }
}

}  // namespace
}  // namespace puppet::display
