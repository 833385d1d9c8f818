#include <cmath>
#include <filesystem>
#include <limits>

#include <gtest/gtest.h>

#include <puppet/base/BinaryIO.hpp>
#include <puppet/motion/ClipFile.hpp>
#include <puppet/testing/ScratchDir.hpp>

namespace puppet::motion {
namespace {

Clip sampleClip() {
    Clip c;
    c.frameCount = 3;
    c.frameTime = 0.04;
    c.hasToes = true;
    c.loops = true;
    c.info.name = "hop";
    c.info.convention = "mixamo";
    c.info.unitName = "cm";
    c.info.upAxis = 'Z';
    c.info.upNegative = true;
    c.info.unitScale = 0.01;
    c.info.turnDegrees = 359.5;
    c.info.maxTurnDegrees = -12.25;
    c.info.heightMetres = 1.62;
    c.info.sourceJoints = 65;
    c.info.sourceEndSites = 9;
    c.info.sourceChannels = 201;
    for (int j = 0; j < kJointCount; ++j) {
        c.info.mapping[static_cast<std::size_t>(j)] = "mixamorig:J" + std::to_string(j);
    }
    c.info.toeMapping = {"RightToeBase", "LeftToeBase"};
    for (std::uint32_t f = 0; f < c.frameCount; ++f) {
        for (int k = 0; k < kClipPoints; ++k) {
            c.points.emplace_back(0.1f * static_cast<float>(k), static_cast<float>(f),
                                  -0.5f * static_cast<float>(k));
        }
    }
    return c;
}

void expectSame(const Clip& a, const Clip& b) {
    EXPECT_EQ(a.frameCount, b.frameCount);
    EXPECT_EQ(a.frameTime, b.frameTime);
    EXPECT_EQ(a.hasToes, b.hasToes);
    EXPECT_EQ(a.loops, b.loops);
    EXPECT_EQ(a.info.name, b.info.name);
    EXPECT_EQ(a.info.convention, b.info.convention);
    EXPECT_EQ(a.info.unitName, b.info.unitName);
    EXPECT_EQ(a.info.upAxis, b.info.upAxis);
    EXPECT_EQ(a.info.upNegative, b.info.upNegative);
    EXPECT_EQ(a.info.unitScale, b.info.unitScale);
    EXPECT_EQ(a.info.turnDegrees, b.info.turnDegrees);
    EXPECT_EQ(a.info.maxTurnDegrees, b.info.maxTurnDegrees);
    EXPECT_EQ(a.info.heightMetres, b.info.heightMetres);
    EXPECT_EQ(a.info.sourceJoints, b.info.sourceJoints);
    EXPECT_EQ(a.info.sourceEndSites, b.info.sourceEndSites);
    EXPECT_EQ(a.info.sourceChannels, b.info.sourceChannels);
    EXPECT_EQ(a.info.mapping, b.info.mapping);
    EXPECT_EQ(a.info.toeMapping, b.info.toeMapping);
    EXPECT_EQ(a.points, b.points);
}

TEST(ClipFile, RoundTripsEveryField) {
    const Clip c = sampleClip();
    const auto bytes = encodeClip(c);
    auto back = decodeClip(bytes);
    ASSERT_TRUE(back) << back.error().message;
    expectSame(c, *back);
}

TEST(ClipFile, SavesAndLoads) {
    const puppet::testing::ScratchDir scratch("puppet-clip-test");
    const auto path = scratch / "a.clip";
    ASSERT_TRUE(saveClip(sampleClip(), path));
    auto back = loadClip(path);
    std::filesystem::remove(path);
    ASSERT_TRUE(back) << back.error().message;
    expectSame(sampleClip(), *back);
    EXPECT_FALSE(loadClip(path));
}

TEST(ClipFile, EveryFlippedByteIsRefused) {
    const auto good = encodeClip(sampleClip());
    for (std::size_t i = 0; i < good.size(); ++i) {
        auto bad = good;
        bad[i] ^= 0x5a;
        EXPECT_FALSE(decodeClip(bad)) << "byte " << i;
    }
}

TEST(ClipFile, EveryTruncationIsRefused) {
    const auto good = encodeClip(sampleClip());
    for (std::size_t n = 0; n < good.size(); ++n) {
        const auto r = decodeClip(std::span<const std::uint8_t>(good).first(n));
        ASSERT_FALSE(r) << n;
        EXPECT_FALSE(r.error().message.empty());
    }
}

TEST(ClipFile, WrongMagicAndVersionsAreNamed) {
    auto bytes = encodeClip(sampleClip());
    auto other =
        bin::seal("PUPRIG", 1, std::span<const std::uint8_t>(bytes).subspan(bin::kHeaderSize));
    auto r = decodeClip(other);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, Errc::ParseError);
    auto future = bin::seal(kClipMagic, kClipFileVersion + 1,
                            std::span<const std::uint8_t>(bytes).subspan(bin::kHeaderSize));
    r = decodeClip(future);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, Errc::Unsupported);
}

// Payloads with a valid checksum but wrong contents (what a buggy writer could produce).
std::vector<std::uint8_t> resealed(const Clip& c, std::uint32_t frameCountField,
                                   std::size_t pointCount, std::size_t trailing = 0,
                                   float poison = 0) {
    bin::Writer w;
    w.put<std::uint32_t>(frameCountField);
    w.put<double>(c.frameTime);
    w.put<std::uint8_t>(1);
    w.put<std::uint8_t>(0);
    for (const std::string* s : {&c.info.name, &c.info.convention, &c.info.unitName}) {
        w.putString(*s);
    }
    w.put<std::uint8_t>('Y');
    w.put<std::uint8_t>(0);
    for (double v : {1.0, 0.0, 0.0, 1.6}) {
        w.put<double>(v);
    }
    for (int i = 0; i < 3; ++i) {
        w.put<std::int32_t>(1);
    }
    for (int i = 0; i < kJointCount + 2; ++i) {
        w.putString("j");
    }
    std::vector<float> xyz(pointCount * 3, 0.0f);
    if (!xyz.empty()) {
        xyz[xyz.size() / 2] = poison;
    }
    w.putArray(std::span<const float>(xyz));
    for (std::size_t i = 0; i < trailing; ++i) {
        w.put<std::uint8_t>(0);
    }
    return bin::seal(kClipMagic, kClipFileVersion, w.bytes());
}

TEST(ClipFile, InconsistentContentsAreRefused) {
    const Clip c = sampleClip();
    const std::size_t points = std::size_t{c.frameCount} * kClipPoints;
    ASSERT_TRUE(decodeClip(resealed(c, c.frameCount, points)));
    auto r = decodeClip(resealed(c, c.frameCount, points - 1));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message, "clip file: holds 53 points for 3 frames of 18");
    r = decodeClip(resealed(c, 0, 0));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message, "clip file: frame count 0 is out of range");
    r = decodeClip(resealed(c, 4000000000u, points));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message, "clip file: frame count 4000000000 is out of range");
    r = decodeClip(resealed(c, 1, points));  // more points than one frame has: over the array limit
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, Errc::TooLarge);
    r = decodeClip(resealed(c, c.frameCount, points, 3));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message, "clip file: 3 unexpected bytes after the points");
    r = decodeClip(resealed(c, c.frameCount, points, 0, std::numeric_limits<float>::quiet_NaN()));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message, "clip file: point 9 of frame 1 is not finite");
}

TEST(ClipFile, ValidateNamesTheProblem) {
    Clip c = sampleClip();
    EXPECT_TRUE(validate(c));
    c.frameTime = 0;
    EXPECT_FALSE(validate(c));
    // A .clip in the kiosk's folder with an absurd frame time: looped, a walk's root left float
    // range (every character's frame was refused) or its pose froze.
    for (const double t : {1e-300, 4.9e-324, 1e300, 11.0}) {
        c.frameTime = t;
        const auto st = validate(c);
        ASSERT_FALSE(st) << t;
        EXPECT_EQ(st.error().message, "the frame time must be 0.0001 to 10 seconds");
    }
    c.frameTime = 1.0 / 120;
    EXPECT_TRUE(validate(c));
    c = sampleClip();
    c.points.pop_back();
    EXPECT_FALSE(validate(c));
    c = sampleClip();
    c.info.upAxis = 'W';
    EXPECT_FALSE(validate(c));
    const puppet::testing::ScratchDir scratch("puppet-clip-never");
    const auto never = scratch / "never-written.clip";
    EXPECT_FALSE(saveClip(c, never));
    EXPECT_FALSE(std::filesystem::exists(never));
}

}  // namespace
}  // namespace puppet::motion
