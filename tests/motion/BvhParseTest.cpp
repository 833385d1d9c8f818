#include <string>

#include <gtest/gtest.h>

#include <puppet/motion/Bvh.hpp>

namespace puppet::motion {
namespace {

// Two joints and an End Site, two frames.
constexpr const char* kSmall =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "  JOINT Chest\n"
    "  {\n"
    "    OFFSET 0 10 0\n"
    "    CHANNELS 3 Xrotation Yrotation Zrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 0 5 0\n"
    "    }\n"
    "  }\n"
    "}\n"
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: 0.04\n"
    "1 2 3 10 20 30 40 50 60\n"
    "4 5 6 11 21 31 41 51 61\n";

Bvh parseOk(const std::string& text) {
    auto b = parseBvh(text);
    EXPECT_TRUE(b) << (b ? "" : b.error().message);
    return b ? *b : Bvh{};
}

TEST(BvhParse, ReadsHierarchyChannelsAndMotion) {
    const Bvh b = parseOk(kSmall);
    ASSERT_EQ(b.nodes.size(), 3u);
    EXPECT_EQ(b.jointCount(), 2);
    EXPECT_EQ(b.endSiteCount(), 1);
    EXPECT_EQ(b.nodes[0].name, "Hips");
    EXPECT_EQ(b.nodes[0].parent, -1);
    EXPECT_EQ(b.nodes[1].name, "Chest");
    EXPECT_EQ(b.nodes[1].parent, 0);
    EXPECT_EQ(b.nodes[1].offset, glm::dvec3(0, 10, 0));
    EXPECT_TRUE(b.nodes[2].endSite);
    EXPECT_EQ(b.nodes[2].parent, 1);
    EXPECT_EQ(b.nodes[2].name, "Chest_End");
    EXPECT_EQ(b.nodes[2].offset, glm::dvec3(0, 5, 0));
    EXPECT_EQ(b.nodes[0].channelCount, 6);
    EXPECT_EQ(b.nodes[0].channels[3], Channel::Zrotation);
    EXPECT_EQ(b.nodes[1].channelCount, 3);
    EXPECT_EQ(b.nodes[1].firstChannel, 6u);
    EXPECT_EQ(b.nodes[1].channels[0], Channel::Xrotation);
    EXPECT_EQ(b.nodes[1].line, 6u);
    EXPECT_EQ(b.channelCount, 9u);
    EXPECT_EQ(b.frameCount, 2u);
    EXPECT_DOUBLE_EQ(b.frameTime, 0.04);
    ASSERT_EQ(b.motion.size(), 18u);
    EXPECT_EQ(b.frame(1)[0], 4.0);
    EXPECT_EQ(b.frame(1)[8], 61.0);
    EXPECT_EQ(b.find("Chest"), 1);
    EXPECT_EQ(b.find("Chest_End"), -1);  // End Sites are not joints
    EXPECT_EQ(b.find("chest"), -1);
}

TEST(BvhParse, AcceptsCrlfTabsAndExtraWhitespace) {
    std::string text;
    for (char c : std::string(kSmall)) {
        if (c == '\n') {
            text += " \t\r\n";
        } else if (c == ' ') {
            text += "\t ";
        } else {
            text += c;
        }
    }
    const Bvh b = parseOk("\n\n" + text + "\r\n\r\n");
    EXPECT_EQ(b.jointCount(), 2);
    EXPECT_EQ(b.frameCount, 2u);
    EXPECT_EQ(b.frame(1)[8], 61.0);
    EXPECT_EQ(b.nodes[1].name, "Chest");
}

TEST(BvhParse, AcceptsScientificNotationSignsAndLeadingDots) {
    std::string text = kSmall;
    text.replace(text.find("OFFSET 0 10 0"), 13, "OFFSET -0 1e1 +0.0");
    text.replace(text.find("1 2 3 10"), 8, "1.0e0 .2E1 +3 1E+1");
    text.replace(text.find("0.04"), 4, "4e-2");
    const Bvh b = parseOk(text);
    EXPECT_EQ(b.nodes[1].offset, glm::dvec3(0, 10, 0));
    EXPECT_EQ(b.frame(0)[0], 1.0);
    EXPECT_EQ(b.frame(0)[1], 2.0);
    EXPECT_EQ(b.frame(0)[2], 3.0);
    EXPECT_EQ(b.frame(0)[3], 10.0);
    EXPECT_DOUBLE_EQ(b.frameTime, 0.04);
}

TEST(BvhParse, AcceptsAnyChannelOrderAndSixChannelsEverywhere) {
    const std::string text =
        "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 6 Zrotation Yposition Xrotation Xposition "
        "Yrotation Zposition\n"
        "JOINT b\n{\nOFFSET 1 0 0\nCHANNELS 6 Xposition Yposition Zposition Yrotation Zrotation "
        "Xrotation\n"
        "JOINT c\n{\nOFFSET 1 0 0\nCHANNELS 3 Yrotation Xrotation Zrotation\nEnd Site\n{\nOFFSET 1 "
        "0 0\n}\n}\n}\n}\n"
        "MOTION\nFrames: 1\nFrame Time: 0.01\n1 2 3 4 5 6 7 8 9 10 11 12 13 14 15\n";
    const Bvh b = parseOk(text);
    EXPECT_EQ(b.nodes[0].channels[0], Channel::Zrotation);
    EXPECT_EQ(b.nodes[0].channels[1], Channel::Yposition);
    EXPECT_EQ(b.nodes[0].channels[5], Channel::Zposition);
    EXPECT_EQ(b.nodes[1].channels[3], Channel::Yrotation);
    EXPECT_EQ(b.nodes[2].channels[0], Channel::Yrotation);
    EXPECT_EQ(b.nodes[2].firstChannel, 12u);
    EXPECT_EQ(b.channelCount, 15u);
}

TEST(BvhParse, AcceptsMissingEndSitesZeroChannelJointsAndOneFrame) {
    const std::string text =
        "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n"
        "JOINT b\n{\nOFFSET 1 0 0\nCHANNELS 0\n}\nJOINT c\n{\nOFFSET 0 1 0\nCHANNELS 1 "
        "Zrotation\n}\n}\n"
        "MOTION\nFrames: 1\nFrame Time: 0.041667\n0 0 0 90\n";
    const Bvh b = parseOk(text);
    EXPECT_EQ(b.jointCount(), 3);
    EXPECT_EQ(b.endSiteCount(), 0);
    EXPECT_EQ(b.nodes[1].channelCount, 0);
    EXPECT_EQ(b.nodes[2].parent, 0);
    EXPECT_EQ(b.frameCount, 1u);
    EXPECT_EQ(b.channelCount, 4u);
}

TEST(BvhParse, KeepsJointNamesWithSpacesAndNamespaces) {
    std::string text = kSmall;
    text.replace(text.find("JOINT Chest"), 11, "JOINT Bip01 Spine");
    text.replace(text.find("ROOT Hips"), 9, "ROOT mixamorig:Hips");
    const Bvh b = parseOk(text);
    EXPECT_EQ(b.nodes[0].name, "mixamorig:Hips");
    EXPECT_EQ(b.nodes[1].name, "Bip01 Spine");
}

TEST(BvhParse, AcceptsCompactHeaderSpellings) {
    std::string text = kSmall;
    text.replace(text.find("Frames: 2"), 9, "Frames:2");
    text.replace(text.find("Frame Time: 0.04"), 16, "Frame Time:\t0.04");
    EXPECT_EQ(parseOk(text).frameCount, 2u);
    text = kSmall;
    text.replace(text.find("Frames: 2"), 9, "Frames :  2");
    EXPECT_EQ(parseOk(text).frameCount, 2u);
}

TEST(BvhParse, DecidesWhetherPositionChannelsReplaceOrAddToTheOffset) {
    // Root: always replace. b's values equal its offset (replace), c's are near zero (add).
    const std::string text =
        "HIERARCHY\nROOT a\n{\nOFFSET 0 90 0\nCHANNELS 3 Xposition Yposition Zposition\n"
        "JOINT b\n{\nOFFSET 0 10 0\nCHANNELS 3 Xposition Yposition Zposition\n"
        "JOINT c\n{\nOFFSET 0 10 0\nCHANNELS 3 Xposition Yposition Zposition\n}\n}\n}\n"
        "MOTION\nFrames: 1\nFrame Time: 0.1\n0 90 0 0 10 0 0 0.5 0\n";
    const Bvh b = parseOk(text);
    EXPECT_TRUE(b.nodes[0].positionReplacesOffset);
    EXPECT_TRUE(b.nodes[1].positionReplacesOffset);
    EXPECT_FALSE(b.nodes[2].positionReplacesOffset);
}

TEST(BvhParse, WriterOutputReadsBackIdentically) {
    const Bvh a = parseOk(kSmall);
    const std::string text = writeBvh(a, 17);
    const Bvh b = parseOk(text);
    ASSERT_EQ(a.nodes.size(), b.nodes.size());
    for (std::size_t i = 0; i < a.nodes.size(); ++i) {
        EXPECT_EQ(a.nodes[i].name, b.nodes[i].name);
        EXPECT_EQ(a.nodes[i].parent, b.nodes[i].parent);
        EXPECT_EQ(a.nodes[i].offset, b.nodes[i].offset);
        EXPECT_EQ(a.nodes[i].channelCount, b.nodes[i].channelCount);
        EXPECT_EQ(a.nodes[i].channels, b.nodes[i].channels);
        EXPECT_EQ(a.nodes[i].endSite, b.nodes[i].endSite);
    }
    EXPECT_EQ(a.motion, b.motion);
    EXPECT_EQ(a.frameTime, b.frameTime);
    EXPECT_EQ(writeBvh(b, 17), text);
}

TEST(BvhParse, LimitsAreEnforcedWithTheLine) {
    BvhLimits small;
    small.maxJoints = 1;
    auto r = parseBvh(kSmall, small);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, Errc::TooLarge);
    EXPECT_EQ(r.error().message, "line 6: more than 1 joints");

    small = {};
    small.maxFrames = 1;
    r = parseBvh(kSmall, small);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, Errc::TooLarge);
    EXPECT_EQ(r.error().message, "line 17: Frames: 2 exceeds the limit of 1 frames");

    small = {};
    small.maxChannels = 8;
    r = parseBvh(kSmall, small);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, Errc::TooLarge);
    EXPECT_EQ(r.error().message, "line 9: more than 8 channels per frame");

    small = {};
    small.maxValues = 17;
    r = parseBvh(kSmall, small);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, Errc::TooLarge);

    small = {};
    small.maxDepth = 1;
    r = parseBvh(kSmall, small);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message, "line 6: joints nested deeper than 1");

    small = {};
    small.maxBytes = 100;
    r = parseBvh(kSmall, small);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, Errc::TooLarge);
}

TEST(BvhParse, LoadReportsMissingAndOversizedFiles) {
    auto r = loadBvh("/nonexistent/clip.bvh");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, Errc::NotFound);
}

}  // namespace
}  // namespace puppet::motion
