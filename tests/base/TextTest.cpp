#include <limits>
#include <string>

#include <gtest/gtest.h>

#include <puppet/base/Text.hpp>

namespace puppet {
namespace {

TEST(Text, TrimDropsBlanksAndCarriageReturnsAtBothEnds) {
    EXPECT_EQ(trim(" \t yaw 30\r\n"), "yaw 30\r\n") << "a newline is not a blank";
    EXPECT_EQ(trim(" \t yaw 30 \r"), "yaw 30");
    EXPECT_EQ(trim("a b"), "a b");
    EXPECT_EQ(trim(" \t\r "), "");
    EXPECT_EQ(trim(""), "");
}

TEST(Text, FieldsAreTheRunsBetweenSpacesAndTabs) {
    const auto f = fields("  at 1.5\t\tpress  play ");
    ASSERT_EQ(f.size(), 4u);
    EXPECT_EQ(f[0], "at");
    EXPECT_EQ(f[1], "1.5");
    EXPECT_EQ(f[2], "press");
    EXPECT_EQ(f[3], "play");
    EXPECT_TRUE(fields(" \t ").empty());
    EXPECT_TRUE(fields("").empty());
}

TEST(Text, ParseFiniteTakesOnlyAWholeFiniteNumber) {
    double v = 7;
    EXPECT_TRUE(parseFinite("-12.5e-1", v));
    EXPECT_DOUBLE_EQ(v, -1.25);
    EXPECT_TRUE(parseFinite("3", v));
    EXPECT_DOUBLE_EQ(v, 3.0);
    for (const char* bad : {"", " 1", "1 ", "1x", "+1", "nan", "inf", "-inf", "1e999", "."}) {
        double w = 42;
        EXPECT_FALSE(parseFinite(bad, w)) << "'" << bad << "'";
        EXPECT_EQ(w, 42) << "'" << bad << "' leaves the value as it was";
    }
}

TEST(Text, HasTokenMatchesWholeNamesOnly) {
    const char* list = "EGL_KHR_image_base EGL_KHR_surfaceless_context EGL_MESA_configless_context";
    EXPECT_TRUE(hasToken(list, "EGL_KHR_image_base"));
    EXPECT_TRUE(hasToken(list, "EGL_KHR_surfaceless_context"));
    EXPECT_TRUE(hasToken(list, "EGL_MESA_configless_context"));
    EXPECT_FALSE(hasToken(list, "EGL_KHR_image")) << "a prefix of a name";
    EXPECT_FALSE(hasToken(list, "KHR_surfaceless_context")) << "a suffix of a name";
    EXPECT_FALSE(hasToken(list, "EGL_KHR_image_base EGL_KHR_surfaceless_context"));
    EXPECT_FALSE(hasToken(list, ""));
    EXPECT_FALSE(hasToken(nullptr, "EGL_KHR_image_base"));
    EXPECT_TRUE(hasToken("GL_EXT_sRGB ", "GL_EXT_sRGB")) << "a trailing space, as some drivers";
    EXPECT_FALSE(hasToken("", "GL_EXT_sRGB"));
}

TEST(Text, AboutNamesTheFileOnce) {
    EXPECT_EQ(about("a.rig", "checksum mismatch"), "a.rig: checksum mismatch");
    EXPECT_EQ(about("a.rig", "a.rig: no such file"), "a.rig: no such file");
    EXPECT_EQ(about("", "no figure"), "no figure");
}

}  // namespace
}  // namespace puppet
