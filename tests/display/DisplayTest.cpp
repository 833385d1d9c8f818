// The display interface's logic: rotation, the fallback chain and the null display.

#include <chrono>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <puppet/display/Factory.hpp>
#include <puppet/display/NullDisplay.hpp>
#include <puppet/display/Rotation.hpp>

namespace puppet::display {
namespace {

constexpr Rotation kAll[] = {Rotation::R0, Rotation::R90, Rotation::R180, Rotation::R270};

glm::dvec2 clipToPixel(glm::dvec2 clip, Size s) {
    return {(clip.x + 1) * 0.5 * s.width, (1 - clip.y) * 0.5 * s.height};
}

TEST(DisplayRotation, ParsesDegrees) {
    EXPECT_EQ(*parseRotation(90), Rotation::R90);
    EXPECT_EQ(*parseRotation(-90), Rotation::R270);
    EXPECT_EQ(*parseRotation(540), Rotation::R180);
    const auto bad = parseRotation(45);
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.error().message.find("45"), std::string::npos);
}

TEST(DisplayRotation, QuarterTurnsSwapTheLogicalSize) {
    EXPECT_EQ(logicalSize({800, 480}, Rotation::R90), (Size{480, 800}));
    EXPECT_EQ(logicalSize({800, 480}, Rotation::R180), (Size{800, 480}));
}

TEST(DisplayRotation, ClipTransformAgreesWithPixelMapping) {
    const Size physical{800, 480};
    for (Rotation r : kAll) {
        const Size logical = logicalSize(physical, r);
        const glm::mat4 m = clipTransform(r);
        for (glm::dvec2 lp : {glm::dvec2(0.5, 0.5), glm::dvec2(100.5, 20.5),
                              glm::dvec2(logical.width - 0.5, logical.height - 0.5)}) {
            const glm::dvec2 lclip(2 * lp.x / logical.width - 1, 1 - 2 * lp.y / logical.height);
            const glm::vec4 pclip = m * glm::vec4(lclip.x, lclip.y, 0, 1);
            const glm::dvec2 viaClip = clipToPixel({pclip.x, pclip.y}, physical);
            const glm::dvec2 direct = toPhysical(lp, physical, r);
            EXPECT_LT(glm::distance(viaClip, direct), 1e-3) << degrees(r);
            EXPECT_LT(glm::distance(toLogical(direct, physical, r), lp), 1e-9) << degrees(r);
        }
    }
    // Turned clockwise: the picture's top-left corner lands at the panel's top-right.
    const glm::dvec2 p = toPhysical({0, 0}, physical, Rotation::R90);
    EXPECT_EQ(p, glm::dvec2(800, 0));
}

TEST(DisplayRotation, FlipYMirrorsVertically) {
    const glm::vec4 top = clipTransform(Rotation::R0, true) * glm::vec4(0.2f, 1, 0, 1);
    EXPECT_FLOAT_EQ(top.x, 0.2f);
    EXPECT_FLOAT_EQ(top.y, -1.0f);
}

struct Probe {
    std::vector<std::string> opened;
};

Backend failing(const std::string& name, Probe& probe) {
    return {name, [&probe, name](const DisplayConfig&) -> Result<std::unique_ptr<Display>> {
                probe.opened.push_back(name);
                return fail(Errc::NotFound, name + " is not here");
            }};
}

Backend working(const std::string& name, Probe& probe) {
    return {name, [&probe, name](const DisplayConfig& c) -> Result<std::unique_ptr<Display>> {
                probe.opened.push_back(name);
                return std::unique_ptr<Display>(new NullDisplay(c.size, c.rotation, 60, false));
            }};
}

TEST(DisplayFactory, TriesTheLikelyBackendsInOrderAndEndsInNull) {
    Probe probe;
    DisplayConfig config;
    config.paced = false;
    std::vector<OpenAttempt> attempts;
    auto d = openDisplay(config, {failing("kms", probe), failing("headless", probe)}, &attempts);
    ASSERT_TRUE(d);
    EXPECT_EQ(d->name(), "null");
    EXPECT_EQ(probe.opened, (std::vector<std::string>{"kms", "headless"}));
    ASSERT_EQ(attempts.size(), 3u);
    EXPECT_EQ(attempts[0].error, "kms is not here");
    EXPECT_EQ(attempts[2].backend, "null");
    EXPECT_TRUE(attempts[2].error.empty());
}

TEST(DisplayFactory, StopsAtTheFirstThatOpens) {
    Probe probe;
    DisplayConfig config;
    auto d = openDisplay(config, {failing("kms", probe), working("headless", probe)});
    EXPECT_EQ(probe.opened, (std::vector<std::string>{"kms", "headless"}));
    EXPECT_EQ(d->width(), 1920);
}

TEST(DisplayFactory, AForcedBackendGoesFirstThenTheRest) {
    Probe probe;
    DisplayConfig config;
    config.backend = "headless";
    std::vector<OpenAttempt> attempts;
    auto d = openDisplay(config, {failing("kms", probe), failing("headless", probe)}, &attempts);
    EXPECT_EQ(probe.opened, (std::vector<std::string>{"headless", "kms"}));
    config.backend = "vnc";
    probe.opened.clear();
    attempts.clear();
    d = openDisplay(config, {working("kms", probe)}, &attempts);
    ASSERT_GE(attempts.size(), 2u);
    EXPECT_EQ(attempts[0].backend, "vnc");
    EXPECT_NE(attempts[0].error.find("no such backend"), std::string::npos);
    EXPECT_EQ(probe.opened, std::vector<std::string>{"kms"});
    config.backend = "null";
    probe.opened.clear();
    d = openDisplay(config, {working("kms", probe)});
    EXPECT_EQ(d->name(), "null");
    EXPECT_TRUE(probe.opened.empty()) << "forcing null opens nothing else";
}

TEST(DisplayNull, BeginsUndrawableFramesOfTheLogicalSize) {
    NullDisplay d({800, 480}, Rotation::R90, 60, false);
    EXPECT_EQ(d.width(), 480);
    auto f = d.beginFrame();
    ASSERT_TRUE(f);
    EXPECT_FALSE(f->drawable);
    EXPECT_EQ(f->height, 800);
    EXPECT_EQ(f->number, 1u);
    EXPECT_TRUE(d.present());
    EXPECT_FALSE(d.canRead());
    Image img;
    EXPECT_FALSE(d.read(img));
}

TEST(DisplayNull, PacesPresentToTheRefreshRate) {
    NullDisplay d({64, 64}, Rotation::R0, 200, true);
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < 11; ++i) {
        ASSERT_TRUE(d.beginFrame());
        ASSERT_TRUE(d.present());
    }
    const auto elapsed = std::chrono::steady_clock::now() - start;
    EXPECT_GE(elapsed, std::chrono::milliseconds(45)) << "10 periods of 5 ms at least";
}

TEST(DisplayRun, LoopsUntilTheDrawFunctionSaysStop) {
    NullDisplay d({64, 64}, Rotation::R0, 60, false);
    int frames = 0;
    const auto st = run(d, [&](const Frame& f) -> Result<bool> {
        ++frames;
        return f.number < 5;
    });
    EXPECT_TRUE(st);
    EXPECT_EQ(frames, 5);
    const auto failed =
        run(d, [](const Frame&) -> Result<bool> { return fail(Errc::Internal, "draw broke"); });
    ASSERT_FALSE(failed);
    EXPECT_EQ(failed.error().message, "draw broke");
}

}  // namespace
}  // namespace puppet::display
