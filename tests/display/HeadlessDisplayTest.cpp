// The headless EGL display, opened through the built-in fallback chain like the firmware does,
// and the KMS backend on this machine (no /dev/dri: it must fail cleanly, leaving headless).

#include <filesystem>

#include <GLES3/gl3.h>
#include <gtest/gtest.h>

#include <puppet/display/Backends.hpp>
#include <puppet/display/HeadlessDisplay.hpp>

namespace puppet::display {
namespace {

bool haveDri() {
    std::error_code ec;
    return std::filesystem::exists("/dev/dri/card0", ec);
}

TEST(DisplayHeadless, OpensThroughTheChainWhenThereIsNoKms) {
    if (haveDri()) {
        GTEST_SKIP() << "this machine has a DRM card: the chain would open KMS";
    }
    DisplayConfig config;
    config.size = {320, 200};
    std::vector<OpenAttempt> attempts;
    auto d = openBuiltinDisplay(config, &attempts);
    ASSERT_TRUE(d);
    if (d->name() == "null") {
        GTEST_SKIP() << "no headless EGL here: " << attempts.back().error;
    }
    EXPECT_EQ(d->name(), "headless");
    ASSERT_GE(attempts.size(), 2u);
    EXPECT_EQ(attempts[0].backend, "kms");
    EXPECT_NE(attempts[0].error.find("no DRM/KMS card"), std::string::npos) << attempts[0].error;
    EXPECT_EQ(d->width(), 320);
    auto f = d->beginFrame();
    ASSERT_TRUE(f) << f.error().message;
    EXPECT_TRUE(f->drawable);
    EXPECT_TRUE(f->srgb);
    EXPECT_GT(f->stencilBits, 0);
}

TEST(DisplayHeadless, ReadsBackWhatWasCleared) {
    HeadlessConfig c;
    c.size = {64, 32};
    auto d = HeadlessDisplay::open(c);
    if (!d) {
        GTEST_SKIP() << "no headless EGL: " << d.error().message;
    }
    Image img;
    EXPECT_FALSE((*d)->read(img)) << "nothing presented yet";
    ASSERT_TRUE((*d)->beginFrame());
    glClearColor(1.0f, 0.0f, 0.0f, 1.0f);  // through the display's own context
    glClear(GL_COLOR_BUFFER_BIT);
    ASSERT_TRUE((*d)->present());
    ASSERT_TRUE((*d)->read(img));
    ASSERT_EQ(img.width, 64);
    ASSERT_EQ(img.rgba.size(), 64u * 32u * 4u);
    EXPECT_EQ(img.rgba[0], 255);
    EXPECT_EQ(img.rgba[1], 0);
    EXPECT_EQ(img.rgba[3], 255);
}

TEST(DisplayHeadless, RefusesImpossibleSizes) {
    HeadlessConfig c;
    c.size = {0, 100};
    const auto d = HeadlessDisplay::open(c);
    ASSERT_FALSE(d);
    EXPECT_NE(d.error().message.find("outside"), std::string::npos);
}

TEST(DisplayHeadless, TwoDisplaysKeepTheirOwnContexts) {
    HeadlessConfig c;
    c.size = {16, 16};
    auto a = HeadlessDisplay::open(c);
    if (!a) {
        GTEST_SKIP() << a.error().message;
    }
    auto b = HeadlessDisplay::open(c);
    ASSERT_TRUE(b);
    for (auto* d : {a->get(), b->get()}) {
        ASSERT_TRUE(d->beginFrame());
        const float g = d == a->get() ? 1.0f : 0.0f;
        glClearColor(0, g, 0, 1);
        glClear(GL_COLOR_BUFFER_BIT);
        ASSERT_TRUE(d->present());
    }
    b->reset();  // destroying one leaves the other working
    Image img;
    ASSERT_TRUE((*a)->read(img));
    EXPECT_EQ(img.rgba[1], 255);
}

}  // namespace
}  // namespace puppet::display
