// A corpus of malformed BVH texts, written here: each is refused with an error that names the
// line and what was expected, never a crash, a hang or an unbounded allocation (run under the
// asan preset for the memory side).

#include <random>
#include <regex>
#include <string>

#include <gtest/gtest.h>

#include <puppet/motion/Bvh.hpp>

namespace puppet::motion {
namespace {

// Lines: 1 HIERARCHY, 2 ROOT, 6 JOINT Chest, 9 its CHANNELS, 10 End Site, 16 MOTION,
// 17 Frames, 18 Frame Time, 19-20 the frames.
constexpr const char* kGood =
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

std::string replaced(std::string text, const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) {
        text.replace(at, from.size(), to);
    }
    return text;
}

// The text is refused with exactly this message.
void refused(const std::string& text, Errc code, const std::string& message) {
    const auto r = parseBvh(text);
    ASSERT_FALSE(r) << "accepted: " << message;
    EXPECT_EQ(r.error().code, code);
    EXPECT_EQ(r.error().message, message);
}

// The text is refused with an error that starts with a line number.
void refusedWithLine(std::string_view text, int maxLine = 1 << 30) {
    const auto r = parseBvh(text);
    ASSERT_FALSE(r);
    std::smatch m;
    const std::string& msg = r.error().message;
    ASSERT_TRUE(std::regex_search(msg, m, std::regex("^line ([0-9]+): .+"))) << msg;
    const int line = std::stoi(m[1]);
    EXPECT_GE(line, 1) << msg;
    EXPECT_LE(line, maxLine) << msg;
}

TEST(BvhMalformed, TheGoodTextParses) {
    ASSERT_TRUE(parseBvh(kGood));
}

TEST(BvhMalformed, EmptyAndWhitespaceOnly) {
    refused("", Errc::ParseError,
            "line 1: expected HIERARCHY (a BVH file starts with it), got the end of the file");
    refused("\n\n  \r\n", Errc::ParseError,
            "line 4: expected HIERARCHY (a BVH file starts with it), got the end of the file");
}

TEST(BvhMalformed, TruncatedAtEveryByte) {
    const std::string good = kGood;
    const std::size_t lastToken = good.rfind("61");
    for (std::size_t n = 0; n < good.size(); ++n) {
        const auto r = parseBvh(std::string_view(good).substr(0, n));
        if (n < lastToken) {
            ASSERT_FALSE(r) << "a text truncated to " << n << " bytes was accepted";
            refusedWithLine(std::string_view(good).substr(0, n), 21);
        }
    }
}

TEST(BvhMalformed, WrongFrameCounts) {
    refused(replaced(kGood, "Frames: 2", "Frames: 3"), Errc::ParseError,
            "line 17: Frames: 3 needs 27 values but only 49 bytes follow (truncated file or wrong "
            "frame count)");
    refused(replaced(kGood, "Frames: 2", "Frames: 3") + "\n\n\n                                   ",
            Errc::ParseError,
            "line 24: the file ends after 2 of the 3 frames that Frames: (line 17) declares");
    refused(
        replaced(kGood, "Frames: 2", "Frames: 1"), Errc::ParseError,
        "line 20: unexpected data after the last of the 1 frames that Frames: (line 17) declares");
    refused(replaced(kGood, "1 2 3 10 20 30 40 50 60", "1 2 3 10 20 30 40 50"), Errc::ParseError,
            "line 19: frame 1 has 8 values, expected 9");
    refused(replaced(kGood, "4 5 6 11 21 31 41 51 61", "4 5 6 11 21 31 41 51 61 71"),
            Errc::ParseError,
            "line 20: frame 2 has more than the 9 values the hierarchy's channels need");
    // A frame wrapped over two lines is two short frames.
    refused(replaced(kGood, "1 2 3 10 20 30 40 50 60", "1 2 3 10\n20 30 40 50 60"),
            Errc::ParseError, "line 19: frame 1 has 4 values, expected 9");
}

TEST(BvhMalformed, NonFiniteNumbers) {
    refused(replaced(kGood, "OFFSET 0 10 0", "OFFSET nan 10 0"), Errc::ParseError,
            "line 8: expected a finite number for OFFSET in joint 'Chest', got 'nan'");
    refused(replaced(kGood, "OFFSET 0 5 0", "OFFSET 0 inf 0"), Errc::ParseError,
            "line 12: expected a finite number for OFFSET in the End Site of 'Chest', got 'inf'");
    refused(replaced(kGood, "1 2 3 10", "1 2 3 -nan"), Errc::ParseError,
            "line 19: expected a finite number (value 4 of frame 1), got '-nan'");
    refused(replaced(kGood, "4 5 6", "4 5 1e999"), Errc::ParseError,
            "line 20: expected a finite number (value 3 of frame 2), got '1e999'");
    refused(replaced(kGood, "4 5 6", "4 5 6.0.1"), Errc::ParseError,
            "line 20: expected a finite number (value 3 of frame 2), got '6.0.1'");
    refused(replaced(kGood, "4 5 6", "4 5 --6"), Errc::ParseError,
            "line 20: expected a finite number (value 3 of frame 2), got '--6'");
    refused(replaced(kGood, "OFFSET 0 10 0", "OFFSET 0 10"), Errc::ParseError,
            "line 9: expected a finite number for OFFSET in joint 'Chest', got 'CHANNELS'");
}

TEST(BvhMalformed, BadChannels) {
    refused(replaced(kGood, "CHANNELS 3", "CHANNELS 9"), Errc::ParseError,
            "line 9: expected a channel count from 0 to 6, got '9'");
    refused(replaced(kGood, "CHANNELS 3", "CHANNELS -1"), Errc::ParseError,
            "line 9: expected a channel count from 0 to 6, got '-1'");
    refused(replaced(kGood, "CHANNELS 3 Xrotation", "CHANNELS 3 Xscale"), Errc::ParseError,
            "line 9: expected channel 1 of 3 of joint 'Chest' (Xposition, Yposition, Zposition, "
            "Xrotation, "
            "Yrotation or Zrotation), got 'Xscale'");
    refused(replaced(kGood, "Xrotation Yrotation Zrotation\n", "Xrotation Xrotation Zrotation\n"),
            Errc::ParseError, "line 9: channel Xrotation listed twice in joint 'Chest'");
    refused(replaced(kGood, "CHANNELS 3 Xrotation Yrotation Zrotation",
                     "CHANNELS 3 Xrotation Yrotation"),
            Errc::ParseError,
            "line 10: expected channel 3 of 3 of joint 'Chest' (Xposition, Yposition, Zposition, "
            "Xrotation, "
            "Yrotation or Zrotation), got 'End'");
    refused(replaced(kGood, "CHANNELS 3 Xrotation Yrotation Zrotation\n",
                     "CHANNELS 3 Xrotation Yrotation Zrotation\nCHANNELS 1 Xrotation\n"),
            Errc::ParseError, "line 10: a second CHANNELS line in joint 'Chest'");
    refused(replaced(kGood, "CHANNELS 3 Xrotation Yrotation Zrotation\n",
                     "CHANNELS 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n"),
            Errc::ParseError, "line 10: a second CHANNELS line in joint 'Chest'");
    refused(replaced(kGood, "      OFFSET 0 5 0\n", "      OFFSET 0 5 0\n CHANNELS 1 Xrotation\n"),
            Errc::ParseError, "line 13: an End Site has no CHANNELS");
}

TEST(BvhMalformed, AbsurdHeaderValues) {
    refused(replaced(kGood, "Frames: 2", "Frames: 99999999999"), Errc::TooLarge,
            "line 17: Frames: 99999999999 exceeds the limit of 216000 frames");
    // 4 MB of one-channel frames would become 140 MB of clip: half an hour at 120 fps is enough.
    refused(replaced(kGood, "Frames: 2", "Frames: 216001"), Errc::TooLarge,
            "line 17: Frames: 216001 exceeds the limit of 216000 frames");
    refused(replaced(kGood, "Frames: 2", "Frames: 215999"), Errc::ParseError,
            "line 17: Frames: 215999 needs 1943991 values but only 49 bytes follow (truncated "
            "file or wrong "
            "frame count)");
    refused(replaced(kGood, "Frames: 2", "Frames: 0"), Errc::ParseError,
            "line 17: Frames: 0, a clip needs at least one frame");
    refused(replaced(kGood, "Frames: 2", "Frames: -2"), Errc::ParseError,
            "line 17: expected a frame count after 'Frames:', got '-2'");
    refused(replaced(kGood, "Frames: 2", "Frames: 2x"), Errc::ParseError,
            "line 17: expected a frame count after 'Frames:', got '2x'");
    refused(replaced(kGood, "Frames: 2", "Frames: 99999999999999999999999"), Errc::ParseError,
            "line 17: expected a frame count after 'Frames:', got '99999999999999999999999'");
    refused(replaced(kGood, "Frames: 2", "Frame: 2"), Errc::ParseError,
            "line 17: expected 'Frames:', got 'Frame:'");
    refused(replaced(kGood, "Frame Time: 0.04", "Frame Time: 0"), Errc::ParseError,
            "line 18: expected a frame time of 0.0001 to 10 seconds after 'Frame Time:', got '0'");
    refused(
        replaced(kGood, "Frame Time: 0.04", "Frame Time: -0.04"), Errc::ParseError,
        "line 18: expected a frame time of 0.0001 to 10 seconds after 'Frame Time:', got '-0.04'");
    refused(
        replaced(kGood, "Frame Time: 0.04", "Frame Time: nan"), Errc::ParseError,
        "line 18: expected a frame time of 0.0001 to 10 seconds after 'Frame Time:', got 'nan'");
    // A walking clip looped at 1e-300 s per frame carried its root past any float; at 1e300 s
    // it froze and `puppet render` asked for ~1e301 frames.
    for (const char* t : {"1e-300", "4.9e-324", "0.00009", "1e300", "10.5"}) {
        refused(replaced(kGood, "Frame Time: 0.04", std::string("Frame Time: ") + t),
                Errc::ParseError,
                std::string("line 18: expected a frame time of 0.0001 to 10 seconds after "
                            "'Frame Time:', got '") +
                    t + "'");
    }
    refused(replaced(kGood, "Frame Time: 0.04", "Frame Time: 0.04 0.05"), Errc::ParseError,
            "line 18: expected the end of the 'Frame Time:' line, got '0.05'");
}

TEST(BvhMalformed, BrokenStructure) {
    refused(replaced(kGood, "  JOINT Chest\n  {\n", "  JOINT Chest\n"), Errc::ParseError,
            "line 7: expected '{' to open joint 'Chest', got 'OFFSET'");
    refused(replaced(kGood, "    OFFSET 0 10 0\n", ""), Errc::ParseError,
            "line 13: joint 'Chest' (line 6) closes without an OFFSET");
    refused(replaced(kGood, "    OFFSET 0 10 0\n", "    OFFSET 0 10 0\n    OFFSET 0 10 0\n"),
            Errc::ParseError, "line 9: a second OFFSET in joint 'Chest'");
    refused(
        replaced(kGood, "    End Site", "    SCALE 1 1 1\n    End Site"), Errc::ParseError,
        "line 10: expected OFFSET, CHANNELS, JOINT, End Site or '}' in joint 'Chest', got 'SCALE'");
    refused(replaced(kGood, "End Site", "End Sight"), Errc::ParseError,
            "line 10: expected 'Site' after 'End', got 'Sight'");
    refused(replaced(kGood, "      OFFSET 0 5 0\n", "      OFFSET 0 5 0\n JOINT x\n"),
            Errc::ParseError,
            "line 13: an End Site cannot contain a JOINT (expected OFFSET or '}')");
    refused(replaced(kGood, "ROOT Hips", "ROOT"), Errc::ParseError,
            "line 2: expected a joint name after ROOT");
    refused(replaced(kGood, "JOINT Chest", "JOINT"), Errc::ParseError,
            "line 6: expected a joint name after JOINT");
    refused(replaced(kGood, "MOTION", "MOTON"), Errc::ParseError,
            "line 16: expected MOTION after the hierarchy, got 'MOTON'");
    refused(replaced(kGood, "MOTION", "ROOT Other\n{\nOFFSET 0 0 0\n}\nMOTION"), Errc::ParseError,
            "line 16: a second ROOT: only one skeleton per file is supported");
    refused(
        replaced(kGood, "  JOINT Chest", "  ROOT Chest"), Errc::ParseError,
        "line 6: a second ROOT inside joint 'Hips': expected '}' first (one skeleton per file)");
    refused(replaced(kGood, "}\nMOTION", "}\n}\nMOTION"), Errc::ParseError,
            "line 16: expected MOTION after the hierarchy, got '}'");
    refused(std::string(kGood).substr(0, std::string(kGood).find("  }\n}\nMOTION")),
            Errc::ParseError,
            "line 14: the file ends inside joint 'Chest' (opened at line 6): expected '}'");
    refused(
        "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 0\n}\nMOTION\nFrames: 1\nFrame Time: 1\n\n",
        Errc::ParseError, "line 7: the hierarchy declares no channels, so there is no motion");
}

TEST(BvhMalformed, RandomBinaryGarbage) {
    std::mt19937 rng(12345);
    std::uniform_int_distribution<int> byte(0, 255);
    for (int trial = 0; trial < 300; ++trial) {
        std::string garbage(static_cast<std::size_t>(1 + trial * 13), '\0');
        for (char& c : garbage) {
            c = static_cast<char>(byte(rng));
        }
        // Half of them start like a real file, so the parser gets further in.
        const std::string text =
            (trial % 2 == 0)
                ? garbage
                : std::string(kGood).substr(0, static_cast<std::size_t>(trial) % 300) + garbage;
        const auto r = parseBvh(text);
        ASSERT_FALSE(r) << "trial " << trial;
        EXPECT_TRUE(std::regex_search(r.error().message, std::regex("^line [0-9]+: ")))
            << r.error().message;
    }
}

TEST(BvhMalformed, GarbageIsShownPrintableAndShort) {
    const std::string junk = "HIERARCHY\nROOT a\n{\n" + std::string(1 << 20, 'x') + "\n";
    refused(junk, Errc::ParseError,
            "line 4: expected OFFSET, CHANNELS, JOINT, End Site or '}' in joint 'a', got "
            "'xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx...'");
    refused(std::string("HIER\x01\xff", 6), Errc::ParseError,
            "line 1: expected HIERARCHY (a BVH file starts with it), got 'HIER\\x01\\xff'");
}

TEST(BvhMalformed, DeepNestingAndTooManyJointsStopAtTheLimits) {
    std::string deep = "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\n";
    for (int i = 0; i < 100000; ++i) {
        deep += "JOINT j\n{\nOFFSET 0 1 0\n";
    }
    const auto r = parseBvh(deep);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, Errc::TooLarge);
    EXPECT_EQ(r.error().message, "line 770: joints nested deeper than 256");

    std::string wide = "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n";
    for (int i = 0; i < 5000; ++i) {
        wide += "JOINT j\n{\nOFFSET 0 1 0\n}\n";
    }
    const auto w = parseBvh(wide);
    ASSERT_FALSE(w);
    EXPECT_EQ(w.error().code, Errc::TooLarge);
    EXPECT_EQ(w.error().message, "line 8194: more than 2048 joints");
}

TEST(BvhMalformed, NulBytesAreRefused) {
    std::string text = kGood;
    text[text.find("40 50")] = '\0';
    refusedWithLine(text, 20);
}

}  // namespace
}  // namespace puppet::motion
