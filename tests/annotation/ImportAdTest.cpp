#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Document.hpp>
#include <puppet/annotation/ImportAd.hpp>
#include <puppet/testing/ScratchDir.hpp>
#include <puppet/testing/TestData.hpp>

#include "Fixtures.hpp"

namespace puppet::annotation {
namespace {

using puppet::testing::ScratchDir;

// Writes a predecessor character folder from the test fixture.
ScratchDir writeCharacter(const std::string& name, const Annotation& a,
                          const std::string& extraYaml = "", const std::string& dropJoint = "") {
    ScratchDir d("puppet-importad-" + name);
    cv::imwrite((d / "texture.png").string(), a.image);
    cv::imwrite((d / "mask.png").string(), a.mask);
    std::ofstream y(d / "char_cfg.yaml");
    y << "height: " << a.image.rows << "\nskeleton:\n";
    for (int j = 0; j < kJointCount; ++j) {
        const std::string n{kJointNames[static_cast<std::size_t>(j)]};
        if (n == dropJoint) {
            continue;
        }
        const auto p = a.joints[static_cast<std::size_t>(j)];
        y << "- loc:\n  - " << p.x << "\n  - " << p.y << "\n  name: " << n << "\n  parent: "
          << (j == 0 ? std::string("null")
                     : std::string(kJointNames[static_cast<std::size_t>(
                           kJointParent[static_cast<std::size_t>(j)])]))
          << "\n";
    }
    y << extraYaml << "width: " << a.image.cols << "\n";
    return d;
}

TEST(ImportAd, SyntheticCharacterImportsExactly) {
    const Annotation fig = testing::makeFigure();
    const auto dir = writeCharacter("exact", fig, "favourite_colour: blue\n");
    ImportNotes notes;
    const auto a = importAnimatedDrawings(dir.path(), &notes);
    ASSERT_TRUE(a) << a.error().message;
    EXPECT_TRUE(notes.lines.empty());
    EXPECT_EQ(cv::norm(a->mask, fig.mask, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(a->image, fig.image, cv::NORM_INF), 0.0);
    for (std::size_t j = 0; j < 16; ++j) {
        EXPECT_EQ(a->joints[j], fig.joints[j]) << kJointNames[j];
    }
    EXPECT_TRUE(a->segments.empty());
    EXPECT_TRUE(a->parts.empty());
    EXPECT_TRUE(a->leftFoot.present && a->rightFoot.present);
    EXPECT_EQ(a->leftFoot.dir, Dir::None);
    EXPECT_EQ(a->rightFoot.dir, Dir::None);
    EXPECT_EQ(a->source.imageSize, fig.image.size());
}

TEST(ImportAd, RepairsAreMadeAndNoted) {
    Annotation fig = testing::makeFigure();
    cv::circle(fig.mask, {10, 10}, 3, 255, cv::FILLED);  // a speck: a second piece
    fig.mask(150, 100) = 0;                              // a one-pixel hole
    fig.joints[6] = {5.0, 180.0};                        // right hand far off the arm
    const auto dir = writeCharacter("repair", fig);
    ImportNotes notes;
    const auto a = importAnimatedDrawings(dir.path(), &notes);
    ASSERT_TRUE(a) << a.error().message;
    ASSERT_EQ(notes.lines.size(), 3u);
    EXPECT_NE(notes.lines[0].find("2 pieces"), std::string::npos) << notes.lines[0];
    EXPECT_NE(notes.lines[1].find("filled 1 px"), std::string::npos) << notes.lines[1];
    EXPECT_NE(notes.lines[2].find("moved right_hand"), std::string::npos) << notes.lines[2];
    EXPECT_EQ(a->mask(10, 10), 0);
    EXPECT_EQ(a->mask(150, 100), 255);
    EXPECT_EQ(a->mask(static_cast<int>(a->joints[6].y), static_cast<int>(a->joints[6].x)), 255);
    EXPECT_TRUE(validate(*a));
}

TEST(ImportAd, RefusesWhatItCannotUse) {
    const Annotation fig = testing::makeFigure();
    {
        const auto dir = writeCharacter("nojoint", fig, "", "left_knee");
        const auto a = importAnimatedDrawings(dir.path());
        ASSERT_FALSE(a);
        EXPECT_EQ(a.error().code, Errc::Unsupported);
        EXPECT_NE(a.error().message.find("missing left_knee"), std::string::npos);
    }
    {
        const auto dir = writeCharacter("nomask", fig);
        std::filesystem::remove(dir / "mask.png");
        const auto a = importAnimatedDrawings(dir.path());
        ASSERT_FALSE(a);
        EXPECT_EQ(a.error().code, Errc::NotFound);
        EXPECT_NE(a.error().message.find("mask.png: no such file"), std::string::npos);
    }
    {
        const auto dir = writeCharacter("size", fig);
        cv::imwrite((dir / "mask.png").string(), cv::Mat1b::zeros(10, 10));
        const auto a = importAnimatedDrawings(dir.path());
        ASSERT_FALSE(a);
        EXPECT_NE(a.error().message.find("but mask.png is 10x10"), std::string::npos);
    }
    {
        const auto dir = writeCharacter("yaml", fig);
        std::ofstream(dir / "char_cfg.yaml") << "skeleton: [ {name: root, loc: [1, 2] }\n";
        const auto a = importAnimatedDrawings(dir.path());
        ASSERT_FALSE(a);
        EXPECT_EQ(a.error().code, Errc::ParseError);
    }
    {
        const auto dir = writeCharacter("loc", fig);
        std::ofstream(dir / "char_cfg.yaml") << "skeleton:\n- name: root\n  loc: [1]\n";
        const auto a = importAnimatedDrawings(dir.path());
        ASSERT_FALSE(a);
        EXPECT_NE(a.error().message.find("'loc' must be [x, y]"), std::string::npos);
    }
}

// --- the predecessor's own characters ----------------------------------------------------------

class ImportAdChar : public ::testing::TestWithParam<const char*> {};

TEST_P(ImportAdChar, ImportsAndRoundTrips) {
    PUPPET_REQUIRE_DATA(dir, std::string("animated-drawings/characters/") + GetParam());
    ImportNotes notes;
    const auto a = importAnimatedDrawings(dir, &notes);
    ASSERT_TRUE(a) << a.error().message;
    cv::Mat1b ref, inter, uni;
    cv::threshold(cv::imread((dir / "mask.png").string(), cv::IMREAD_GRAYSCALE), ref, 127, 255,
                  cv::THRESH_BINARY);
    cv::bitwise_and(ref, a->mask, inter);
    cv::bitwise_or(ref, a->mask, uni);
    EXPECT_GT(static_cast<double>(cv::countNonZero(inter)) / cv::countNonZero(uni), 0.99)
        << "the imported mask is the predecessor's";
    // Joints kept where the predecessor put them unless they were moved onto the mask.
    int moved = 0;
    for (const auto& l : notes.lines) {
        moved += l.rfind("moved ", 0) == 0 ? 1 : 0;
    }
    EXPECT_LE(moved, 2);
    const ScratchDir scratch(std::string("puppet-importad-out-") + GetParam());
    const auto out = scratch / "doc";
    ASSERT_TRUE(save(*a, out));
    const auto b = load(out);
    ASSERT_TRUE(b) << b.error().message;
    EXPECT_EQ(b->joints, a->joints);
}

TEST(ImportAd, CuesOnRequest) {
    PUPPET_REQUIRE_DATA(dir, "animated-drawings/characters/char1");
    const auto plain = importAnimatedDrawings(dir);
    ASSERT_TRUE(plain);
    EXPECT_TRUE(plain->parts.empty());
    ImportNotes notes;
    ImportOptions o;
    o.findCues = true;
    const auto withCues = importAnimatedDrawings(dir, &notes, o);
    ASSERT_TRUE(withCues) << withCues.error().message;
    int eyes = 0;
    for (const auto& p : withCues->parts) {
        eyes += p.label == "eye" ? 1 : 0;
    }
    EXPECT_EQ(eyes, 2) << "char1 has two eyes";
    EXPECT_TRUE(validate(*withCues));
}

TEST(ImportAd, CuesOnADrawingTwoPixelsHigh) {
    // The cue finder's threshold neighbourhood shrank to one pixel and OpenCV threw.
    const ScratchDir scratch("puppet-importad-thin");
    const auto& dir = scratch.path();
    ASSERT_TRUE(
        cv::imwrite((dir / "texture.png").string(), cv::Mat3b(2, 60, cv::Vec3b(200, 200, 200))));
    ASSERT_TRUE(cv::imwrite((dir / "mask.png").string(), cv::Mat1b(2, 60, std::uint8_t{255})));
    {
        std::ofstream cfg(dir / "char_cfg.yaml");
        cfg << "width: 60\nheight: 2\nskeleton:\n";
        const char* names[] = {"root",           "hip",         "torso",      "neck",
                               "right_shoulder", "right_elbow", "right_hand", "left_shoulder",
                               "left_elbow",     "left_hand",   "right_hip",  "right_knee",
                               "right_foot",     "left_hip",    "left_knee",  "left_foot"};
        int x = 2;
        for (const char* n : names) {
            cfg << "  - name: " << n << "\n    loc: [" << x << ", " << (x / 3) % 2 << "]\n";
            x += 3;
        }
    }
    ImportOptions o;
    o.findCues = true;
    ImportNotes notes;
    const auto a = importAnimatedDrawings(dir, &notes, o);  // an answer, never an exception
    if (a) {
        EXPECT_TRUE(a->parts.empty());
    }
}

INSTANTIATE_TEST_SUITE_P(ImportAd, ImportAdChar,
                         ::testing::Values("char1", "char2", "char3", "char4"));

TEST(ImportAd, NonBipedsAreRefusedWithAReason) {
    for (const char* c : {"char5", "char6"}) {
        PUPPET_REQUIRE_DATA(dir, std::string("animated-drawings/characters/") + c);
        const auto a = importAnimatedDrawings(dir);
        ASSERT_FALSE(a) << c;
        EXPECT_EQ(a.error().code, Errc::Unsupported);
        EXPECT_NE(a.error().message.find("not the 16-joint biped"), std::string::npos)
            << a.error().message;
        EXPECT_NE(a.error().message.find("missing right_shoulder"), std::string::npos)
            << a.error().message;
        EXPECT_NE(a.error().message.find("puppet annotate"), std::string::npos);
    }
}

}  // namespace
}  // namespace puppet::annotation
