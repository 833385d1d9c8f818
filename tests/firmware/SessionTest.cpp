// Whole sessions of the shipped program on the simulated board (board/sim): real photos from the
// shared data, the kiosk's own scripted devices, events.jsonl and frames checked afterwards.

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/testing/TestData.hpp>

#include "support/Session.hpp"

namespace puppet::testing {
namespace {

namespace fs = std::filesystem;

const std::string kChar4 = "animated-drawings/characters/char4/original_img.png";

std::string press(int ms, const std::string& button = "play") {
    return std::to_string(ms) + " button " + button + " press\n" + std::to_string(ms + 100) +
           " button " + button + " release\n";
}

fs::path asset(const std::string& name) {
    return fs::path(PUPPET_TEST_ASSETS_DIR) / name;
}

// Latency of one session: capture event -> the first show event after it.
std::optional<std::int64_t> latency(const Session& s, std::size_t from = 0) {
    const KioskEvent* cap = s.find("capture", {}, from);
    if (cap == nullptr) {
        return std::nullopt;
    }
    const KioskEvent* show = s.find("show", "first frame", s.indexOf(cap));
    if (show == nullptr) {
        return std::nullopt;
    }
    return show->tMs - cap->tMs;
}

// Mean absolute difference of two frames over their middle (where the characters are).
double middleDifference(const fs::path& a, const fs::path& b) {
    const cv::Mat x = cv::imread(a.string()), y = cv::imread(b.string());
    if (x.empty() || y.empty() || x.size() != y.size()) {
        return -1;
    }
    const cv::Rect mid(x.cols / 4, 0, x.cols / 2, x.rows * 3 / 4);
    cv::Mat d;
    cv::absdiff(x(mid), y(mid), d);
    const cv::Scalar m = cv::mean(d);
    return (m[0] + m[1] + m[2]) / 3;
}

// A copy of the simulated board in dir/board with one setting's text replaced (the build's
// assets named); empty when the setting is not found as written.
fs::path simBoardWith(const fs::path& dir, const std::string& setting,
                      const std::string& replacement) {
    std::string json = readAll(sourceDir() / "board" / "sim" / "board.json");
    const auto at = json.find(setting);
    if (at == std::string::npos) {
        ADD_FAILURE() << "board/sim/board.json has no " << setting;
        return {};
    }
    json.replace(at, setting.size(), replacement);
    json = std::regex_replace(json, std::regex("\"\\$\\{build_assets\\}\""),
                              "\"" + std::string(PUPPET_TEST_ASSETS_DIR) + "\"");
    fs::create_directories(dir / "board");
    std::ofstream(dir / "board" / "board.json") << json;
    return dir / "board";
}

fs::path framePath(const Session& s, std::int64_t n) {
    char name[32];
    std::snprintf(name, sizeof name, "%05lld.png", static_cast<long long>(n));
    return s.out / "frames" / name;
}

TEST(KioskProgram, WritesItsPicturesByNameAndSaysWhenItCannot) {
    // What a technician runs to see the wordless pictures: named files, and a failure that says
    // so (it once printed "wrote the pictures" for a folder it could not make).
    const auto dir = freshDir("pictures");
    const auto run = [](const fs::path& to) {
        const std::string cmd = std::string("'") + PUPPET_KIOSK_BIN + "' --pictures '" +
                                to.string() + "' >/dev/null 2>&1";
        const int r = std::system(cmd.c_str());
        return WIFEXITED(r) ? WEXITSTATUS(r) : -1;
    };
    EXPECT_EQ(run(dir / "out"), 0);
    EXPECT_TRUE(fs::exists(dir / "out" / "problem-too_dark.png"));
    EXPECT_TRUE(fs::exists(dir / "out" / "icon-play.png"));
    std::ofstream(dir / "a-file") << "x";
    EXPECT_EQ(run(dir / "a-file"), 1);
    EXPECT_EQ(run(dir / "a-file" / "below"), 1);
}

TEST(KioskSession, HappyPathFromARealPhotoToADancingCharacter) {
    PUPPET_REQUIRE_DATA(photo, kChar4);
    const auto out = freshDir("happy");
    const Session s = runSession("0 camera show " + photo.string() + "\n" + press(1500) +
                                     press(7000, "next") + "12000 quit\n",
                                 out);
    ASSERT_EQ(s.exitCode, 0) << s.dump();
    EXPECT_EQ(s.states(), "attract>capture>understanding>show>stopped") << s.dump();
    const KioskEvent* cap = s.find("capture");
    ASSERT_NE(cap, nullptr) << s.dump();
    EXPECT_GE(cap->tMs, 1500);
    EXPECT_LT(cap->tMs, 2300) << "the press must capture at once";
    const KioskEvent* understanding = s.find("understanding");
    ASSERT_NE(understanding, nullptr);
    EXPECT_NE(understanding->detail.find("3024x4032"), std::string::npos) << understanding->detail;
    const KioskEvent* show = s.find("show", "first frame");
    ASSERT_NE(show, nullptr) << s.dump();
    const auto lat = latency(s);
    ASSERT_TRUE(lat);
    std::printf("capture to first animated frame: %lld ms\n", static_cast<long long>(*lat));
    RecordProperty("latency_ms", static_cast<int>(*lat));
    // It joined the gallery, and "next" changed the motion.
    EXPECT_NE(s.find("show", "saved to the gallery as entry 1"), nullptr) << s.dump();
    EXPECT_NE(s.find("show", "clip dance"), nullptr) << s.dump();
    std::size_t entries = 0;
    for (const auto& f : fs::directory_iterator(out / "gallery")) {
        entries += f.path().extension() == ".ppg";
    }
    EXPECT_EQ(entries, 1u);
    // Dancing: frames of the show differ from each other where the character is.
    const auto first = numberAfter(show->detail, "; frame ");
    ASSERT_TRUE(first) << show->detail;
    const auto f0 = static_cast<std::int64_t>(*first);
    ASSERT_TRUE(fs::exists(framePath(s, f0 + 10))) << framePath(s, f0 + 10);
    ASSERT_TRUE(fs::exists(framePath(s, f0 + 40)));
    EXPECT_GT(middleDifference(framePath(s, f0 + 10), framePath(s, f0 + 40)), 1.0)
        << "the character does not move";
    EXPECT_GT(s.frames(), 100u);
}

TEST(KioskSession, ABlankPageThenARetryThatWorks) {
    PUPPET_REQUIRE_DATA(photo, kChar4);
    const auto out = freshDir("blank");
    const Session s =
        runSession("0 camera blank\n" + press(1000) + "5000 camera show " + photo.string() + "\n" +
                       press(6000) + press(7500) + "15000 quit\n",
                   out, framesOff());
    ASSERT_EQ(s.exitCode, 0) << s.dump();
    const KioskEvent* problem = s.find("problem");
    ASSERT_NE(problem, nullptr) << s.dump();
    EXPECT_TRUE(problem->detail.rfind("no_figure", 0) == 0 ||
                problem->detail.rfind("no_page", 0) == 0)
        << problem->detail;
    // The way back (play) leads to the live preview, then play again captures the drawing.
    const KioskEvent* back = s.find("scan", "way back", s.indexOf(problem));
    ASSERT_NE(back, nullptr) << s.dump();
    const KioskEvent* cap = s.find("capture", {}, s.indexOf(back));
    ASSERT_NE(cap, nullptr) << s.dump();
    EXPECT_NE(s.find("show", "first frame", s.indexOf(cap)), nullptr) << s.dump();
}

TEST(KioskSession, TheCameraUnpluggedDuringTheScanAndPluggedBack) {
    PUPPET_REQUIRE_DATA(photo, kChar4);
    const auto out = freshDir("unplug");
    const Session s = runSession(press(500, "next") + "1500 camera unplug\n" + press(2500) +
                                     "4000 camera plug\n4200 camera show " + photo.string() + "\n" +
                                     press(5500) + "13000 quit\n",
                                 out, framesOff());
    ASSERT_EQ(s.exitCode, 0) << s.dump();
    const KioskEvent* scan = s.find("scan");
    ASSERT_NE(scan, nullptr) << s.dump();
    const KioskEvent* gone = s.find("problem", "camera_gone", s.indexOf(scan));
    ASSERT_NE(gone, nullptr) << s.dump();
    EXPECT_GE(gone->tMs, 1500);
    // Play while the camera is gone keeps the picture (nothing to capture with) ...
    EXPECT_GT(s.indexOf(s.find("capture", {}, s.indexOf(gone))),
              s.indexOf(s.find("scan", "camera back")));
    // ... and the camera's return goes back to the scan.
    const KioskEvent* back = s.find("scan", "camera back", s.indexOf(gone));
    ASSERT_NE(back, nullptr) << s.dump();
    EXPECT_GE(back->tMs, 4000);
    const KioskEvent* cap = s.find("capture", {}, s.indexOf(back));
    ASSERT_NE(cap, nullptr) << s.dump();
    EXPECT_NE(s.find("show", "first frame", s.indexOf(cap)), nullptr) << s.dump();
}

// A power cut while the gallery writes the third character, at several system calls of that
// write; after a restart every earlier character is there and loads, and the new one is either
// complete or absent (never half there).
class PowerCut : public ::testing::TestWithParam<int> {};

TEST_P(PowerCut, WhileTheGalleryIsWrittenEveryEarlierCharacterSurvives) {
    PUPPET_REQUIRE_DATA(photo, kChar4);
    const fs::path demo = asset("demo-drawing.png");
    ASSERT_TRUE(fs::exists(demo)) << demo;
    const int cutAfter = GetParam();
    const auto gallery = freshDir("powercut-gallery-" + std::to_string(cutAfter));
    SessionOptions o;
    o.env["PUPPET_GALLERY_DIR"] = gallery.string();
    o.args = {"--every", "0"};
    // Two characters saved (the second sheet lies 2 s before the press: its preview frames and
    // page analysis arrive in real time, which a loaded test machine stretches).
    const Session a =
        runSession("0 camera show " + demo.string() + "\n" + press(800) + "6000 camera show " +
                       photo.string() + "\n" + press(8000) + "15000 quit\n",
                   freshDir("powercut-a-" + std::to_string(cutAfter)), o);
    ASSERT_EQ(a.exitCode, 0) << a.dump();
    ASSERT_EQ(a.count("show", "saved to the gallery"), 2u) << a.dump();
    // The third: the power goes `cutAfter` file-system calls into its save.
    const Session b =
        runSession("0 camera show " + photo.string() + "\n" + press(800) + "900 power cut " +
                       std::to_string(cutAfter) + "\n" + "15000 quit\n",
                   freshDir("powercut-b-" + std::to_string(cutAfter)), o);
    EXPECT_EQ(b.exitCode, 137) << b.dump();
    EXPECT_EQ(b.find("stopped"), nullptr);
    EXPECT_EQ(b.count("show", "saved to the gallery"), 0u) << b.dump();
    // The restart.
    const Session c =
        runSession("3000 quit\n", freshDir("powercut-c-" + std::to_string(cutAfter)), o);
    ASSERT_EQ(c.exitCode, 0) << c.dump();
    const KioskEvent* loaded = c.find("attract", "gallery loaded");
    ASSERT_NE(loaded, nullptr) << c.dump();
    const auto n = numberAfter(loaded->detail, "gallery loaded ");
    const auto total = numberAfter(loaded->detail, " of ");
    ASSERT_TRUE(n && total) << loaded->detail;
    EXPECT_EQ(*n, *total) << "every entry loads: " << loaded->detail;
    EXPECT_TRUE(*total == 2 || *total == 3) << loaded->detail;
    EXPECT_EQ(loaded->detail.find("problems"), std::string::npos) << loaded->detail;
    std::size_t temps = 0;
    for (const auto& f : fs::directory_iterator(gallery)) {
        temps += f.path().filename().string().rfind(".tmp", 0) == 0;
    }
    EXPECT_EQ(temps, 0u) << "temporary files are cleaned up on open";
    EXPECT_FALSE(fs::exists(gallery / "quarantine") && !fs::is_empty(gallery / "quarantine"));
}

INSTANTIATE_TEST_SUITE_P(AtSyscall, PowerCut, ::testing::Values(1, 3, 5));

TEST(KioskSession, AnUnderstandingThatTakesTooLongGivesTheChildAWayBack) {
    // The board's understand_timeout_ms at its least (100 ms, less than any photo takes): the
    // problem picture comes, the late answer is dropped, and the kiosk goes on.
    const fs::path photo = asset("demo-drawing.png");
    ASSERT_TRUE(fs::exists(photo)) << photo;
    const auto dir = freshDir("slow");
    SessionOptions o;
    o.board =
        simBoardWith(dir, "\"understand_timeout_ms\": 30000", "\"understand_timeout_ms\": 100");
    ASSERT_FALSE(o.board.empty());
    o.args = {"--every", "0"};
    const Session s = runSession(
        "0 camera show " + photo.string() + "\n" + press(500) + press(9000) + "12000 quit\n",
        dir / "out", o);
    ASSERT_EQ(s.exitCode, 0) << s.dump();
    const KioskEvent* problem = s.find("problem");
    ASSERT_NE(problem, nullptr) << s.dump();
    EXPECT_EQ(problem->detail.rfind("internal", 0), 0u) << problem->detail;
    EXPECT_NE(problem->detail.find("took longer than 100 ms"), std::string::npos)
        << problem->detail;
    EXPECT_EQ(s.find("show", "first frame"), nullptr) << "the late answer is not shown";
    EXPECT_NE(s.find("stopped"), nullptr) << s.dump();
}

TEST(KioskSession, EveryProblemIsAWordlessPictureWithAWayBack) {
    PUPPET_REQUIRE_DATA(photo, kChar4);
    const auto dir = freshDir("problems");
    // Photos a child could bring: far too dark, badly blurred.
    cv::Mat img = cv::imread(photo.string());
    ASSERT_FALSE(img.empty());
    cv::resize(img, img, {}, 0.5, 0.5, cv::INTER_AREA);
    cv::Mat dark = img * 0.04;
    cv::Mat blurred;
    cv::GaussianBlur(img, blurred, {0, 0}, 14);
    cv::imwrite((dir / "dark.jpg").string(), dark);
    cv::imwrite((dir / "blurred.jpg").string(), blurred);
    const Session s = runSession(
        "0 camera show " + (dir / "dark.jpg").string() + "\n" + press(600) + "4000 camera show " +
            (dir / "blurred.jpg").string() + "\n" + press(4500) + press(5200) + "9000 quit\n",
        dir / "out", framesOff());
    ASSERT_EQ(s.exitCode, 0) << s.dump();
    ASSERT_GE(s.count("problem"), 2u) << s.dump();
    const KioskEvent* first = s.find("problem");
    EXPECT_EQ(first->detail.rfind("too_dark", 0), 0u) << s.dump();
    const KioskEvent* second = s.find("problem", {}, s.indexOf(first) + 1);
    ASSERT_NE(second, nullptr);
    EXPECT_EQ(second->detail.rfind("blurred", 0), 0u) << s.dump();
    // Each had a way back (play), and the kiosk ended where it should: never stuck.
    EXPECT_NE(s.find("scan", "way back from too_dark"), nullptr) << s.dump();
}

// N sessions in a row on one kiosk (two small drawings laid alternately, play pressed with each
// new one): every one reaches its show, and the resident memory stays flat. PUPPET_LONG_TESTS=1
// runs the full 200.
TEST(KioskSession, ManySessionsInARowWithSteadyMemory) {
    PUPPET_REQUIRE_DATA(a, "animated-drawings/characters/char1/texture.png");
    PUPPET_REQUIRE_DATA(b, "animated-drawings/characters/char2/texture.png");
    const char* lng = std::getenv("PUPPET_LONG_TESTS");
    const int n = lng != nullptr && *lng == '1' ? 200 : 24;
    std::string script;
    int t = 500;
    for (int i = 0; i < n; ++i) {
        script += std::to_string(t) + " camera show " + (i % 2 ? b : a).string() + "\n";
        script += press(t + 800);
        t += 3600;  // 2.8 s from the press: the first frame comes within 2.2 s on a busy machine
    }
    script += std::to_string(t + 500) + " quit\n";
    const Session s = runSession(script, freshDir("many"), framesOff());
    ASSERT_EQ(s.exitCode, 0) << s.dump();
    std::vector<double> rss;
    for (const auto& e : s.events) {
        if (e.state == "capture") {
            if (auto r = numberAfter(e.detail, "rss_kb ")) {
                rss.push_back(*r);
            }
        }
    }
    EXPECT_EQ(static_cast<int>(s.count("show", "first frame")), n) << s.dump();
    ASSERT_EQ(static_cast<int>(rss.size()), n) << s.dump();
    const auto stopped = s.find("stopped");
    ASSERT_NE(stopped, nullptr);
    const double peak = numberAfter(stopped->detail, "peak_rss_kb ").value_or(0);
    // Steady: the last third of the sessions uses no more than the second third plus a margin.
    const auto third = rss.size() / 3;
    const double mid = *std::max_element(rss.begin() + static_cast<std::ptrdiff_t>(third),
                                         rss.begin() + static_cast<std::ptrdiff_t>(2 * third));
    const double last =
        *std::max_element(rss.begin() + static_cast<std::ptrdiff_t>(2 * third), rss.end());
    std::printf(
        "%d sessions: rss at session 1 %.0f kB, max of the middle third %.0f kB, of the "
        "last third %.0f kB, peak %.0f kB\n",
        n, rss.front(), mid, last, peak);
    RecordProperty("sessions", n);
    RecordProperty("peak_rss_kb", static_cast<int>(peak));
    EXPECT_LT(last, mid + 24 * 1024) << "memory grows session after session";
}

// The median capture-to-first-animated-frame time for the 12-megapixel photo (a blank sheet in
// between, so each press lays a new drawing).
TEST(KioskSession, ScanToFirstAnimatedFrameUnderTwoSecondsForA12MegapixelPhoto) {
    PUPPET_REQUIRE_DATA(photo, kChar4);
    constexpr int kRuns = 5;
    std::string script;
    int t = 500;
    for (int i = 0; i < kRuns; ++i) {
        script += std::to_string(t) + " camera show " + photo.string() + "\n" + press(t + 1000);
        script += std::to_string(t + 5000) + " camera blank\n";
        t += 7000;
    }
    script += std::to_string(t) + " quit\n";
    const Session s = runSession(script, freshDir("latency"), framesOff());
    ASSERT_EQ(s.exitCode, 0) << s.dump();
    std::vector<std::int64_t> lat;
    std::size_t from = 0;
    while (const KioskEvent* cap = s.find("capture", {}, from)) {
        const auto l = latency(s, s.indexOf(cap));
        if (!l) {
            break;
        }
        lat.push_back(*l);
        from = s.indexOf(cap) + 1;
    }
    ASSERT_EQ(static_cast<int>(lat.size()), kRuns) << s.dump();
    std::vector<std::int64_t> sorted = lat;
    std::sort(sorted.begin(), sorted.end());
    const std::int64_t median = sorted[kRuns / 2];
    std::string all;
    for (auto l : lat) {
        all += std::to_string(l) + " ";
    }
    std::printf("capture to first animated frame (ms): %s; median %lld\n", all.c_str(),
                static_cast<long long>(median));
    RecordProperty("median_latency_ms", static_cast<int>(median));
    EXPECT_LT(median, 2000);
}

// --- the helper's corrections ----------------------------------------------------------------

// "name@x,y" pairs from the check event's detail.
std::optional<std::pair<float, float>> jointOnScreen(const std::string& detail,
                                                     const std::string& name) {
    const std::regex re(name + "@([0-9.]+),([0-9.]+)");
    std::smatch m;
    if (!std::regex_search(detail, m, re)) {
        return std::nullopt;
    }
    return std::pair{std::stof(m[1]), std::stof(m[2])};
}

TEST(KioskSession, AHelperCorrectsTheFigureOnTheCheckScreen) {
    // The project's own demo drawing (a girl in a wide dress: room to move a joint about).
    const fs::path photo = asset("demo-drawing.png");
    ASSERT_TRUE(fs::exists(photo)) << photo;
    const auto dir = freshDir("check");
    // The simulated board, told to always show the check screen.
    SessionOptions o;
    o.board = simBoardWith(dir, "\"check_screen\": \"auto\"", "\"check_screen\": \"always\"");
    ASSERT_FALSE(o.board.empty());
    o.args = {"--every", "0"};
    // First find where the joints are on the screen.
    const Session probe = runSession(
        "0 camera show " + photo.string() + "\n" + press(500) + "5000 quit\n", dir / "probe", o);
    ASSERT_EQ(probe.exitCode, 0) << probe.dump();
    const KioskEvent* check = probe.find("check");
    ASSERT_NE(check, nullptr) << probe.dump();
    const auto torso = jointOnScreen(check->detail, "torso");
    const auto foot = jointOnScreen(check->detail, "left_foot");
    const auto hip = jointOnScreen(check->detail, "hip");
    ASSERT_TRUE(torso && foot && hip) << check->detail;
    auto at = [](std::pair<float, float> p, float dx = 0, float dy = 0) {
        return std::to_string(static_cast<int>(p.first + dx)) + " " +
               std::to_string(static_cast<int>(p.second + dy));
    };
    // Tools (right column, 800x480): joints, feet, segments, parts, undo.
    const float s = std::min(480 / 6.5f, 800 * 0.1f);
    auto tool = [&](int i) {
        return std::to_string(static_cast<int>(800 - 2.2f * s + s / 2)) + " " +
               std::to_string(static_cast<int>(10 + static_cast<float>(i) * s * 1.05f + s / 2));
    };
    std::string script = "0 camera show " + photo.string() + "\n" + press(500);
    // Between the torso and the hip is dress: the torso moves a little down and stays inside.
    const float dy = std::max(20.0f, (hip->second - torso->second) / 3);
    script += "4000 touch drag " + at(*torso) + " " + at(*torso, 0, dy) + "\n";
    script += "5500 touch drag " + at(*torso, 0, dy) + " 2 470\n";  // off the figure: refused
    script += "7000 touch tap " + tool(1) + "\n";
    script += "7500 touch tap " + at(*foot) + "\n";
    script += "9000 touch tap " + tool(2) + "\n";
    script += "9500 touch drag " + at(*hip, -140, -12) + " " + at(*hip, 140, -12) + "\n";
    script += "11000 touch tap " + tool(4) + "\n";  // undo the split
    script += press(13000);
    script += "19000 quit\n";
    const Session c = runSession(script, dir / "edit", o);
    ASSERT_EQ(c.exitCode, 0) << c.dump();
    EXPECT_NE(c.find("check", "correction: joint torso moved"), nullptr) << c.dump();
    EXPECT_NE(c.find("check", "correction refused"), nullptr) << c.dump();
    EXPECT_NE(c.find("check", "correction: left foot faces"), nullptr) << c.dump();
    EXPECT_NE(c.find("check", "correction: split at y"), nullptr) << c.dump();
    EXPECT_NE(c.find("check", "correction undone"), nullptr) << c.dump();
    EXPECT_GE(c.count("check", "rig rebuilt"), 3u) << c.dump();
    const KioskEvent* show = c.find("show", "first frame");
    ASSERT_NE(show, nullptr) << c.dump();
    EXPECT_GE(show->tMs, 13000);
}

// The demo drawing shown, play held into the check screen, and a drag at `atMs` that moves its
// torso a little down (inside the dress): found on the screen by a probe session in `dir`.
struct TorsoEdit {
    std::string start;  // the script up to the check screen
    std::string drag;   // the drag's script line; empty when the probe found no check screen
    Session probe;
};

TorsoEdit torsoEdit(const fs::path& dir, int atMs) {
    TorsoEdit e;
    e.start = "0 camera show " + asset("demo-drawing.png").string() + "\n" + press(500) +
              "4000 button play press\n5200 button play release\n";
    e.probe = runSession(e.start + "7000 quit\n", dir, framesOff());
    const KioskEvent* check = e.probe.find("check", "helper: long press on play");
    if (check == nullptr) {
        return e;
    }
    const auto torso = jointOnScreen(check->detail, "torso");
    const auto hip = jointOnScreen(check->detail, "hip");
    if (!torso || !hip) {
        return e;
    }
    const int x = static_cast<int>(torso->first), y = static_cast<int>(torso->second);
    const int dy = static_cast<int>(std::max(20.0f, (hip->second - torso->second) / 3));
    e.drag = std::to_string(atMs) + " touch drag " + std::to_string(x) + " " + std::to_string(y) +
             " " + std::to_string(x) + " " + std::to_string(y + dy) + "\n";
    return e;
}

TEST(KioskSession, ACorrectionAfterTheShowReplacesTheSavedEntry) {
    // The child's character is shown and saved; a helper then holds play, corrects the figure
    // on the check screen and plays it again: the gallery entry must hold the corrected rig.
    ASSERT_TRUE(fs::exists(asset("demo-drawing.png")));
    const auto dir = freshDir("correct-saved");
    const TorsoEdit e = torsoEdit(dir / "probe", 6000);
    ASSERT_EQ(e.probe.exitCode, 0) << e.probe.dump();
    ASSERT_NE(e.probe.find("show", "saved to the gallery as entry 1"), nullptr) << e.probe.dump();
    ASSERT_FALSE(e.drag.empty()) << e.probe.dump();
    const Session s =
        runSession(e.start + e.drag + press(9000) + "14000 quit\n", dir / "edit", framesOff());
    ASSERT_EQ(s.exitCode, 0) << s.dump();
    const KioskEvent* moved = s.find("check", "correction: joint torso moved");
    ASSERT_NE(moved, nullptr) << s.dump();
    const KioskEvent* saved =
        s.find("show", "correction saved to the gallery entry 1", s.indexOf(moved));
    ASSERT_NE(saved, nullptr) << s.dump();
    EXPECT_EQ(s.count("show", "saved to the gallery as entry"), 1u) << "no second entry";
}

TEST(KioskSession, ATurnPressedDuringASwingStartsFromWhereTheCameraIs) {
    const fs::path photo = asset("demo-drawing.png");
    ASSERT_TRUE(fs::exists(photo)) << photo;
    const Session s = runSession("0 camera show " + photo.string() + "\n" + press(500) +
                                     press(3000, "turn") + press(3300, "turn") + "6000 quit\n",
                                 freshDir("turn-twice"), framesOff());
    ASSERT_EQ(s.exitCode, 0) << s.dump();
    std::vector<int> from;
    std::vector<std::int64_t> at;
    for (const auto& e : s.events) {
        if (const auto p = e.detail.find("turn: a quarter turn from "); p != std::string::npos) {
            from.push_back(std::stoi(e.detail.substr(p + 26)));
            at.push_back(e.tMs);
        }
    }
    ASSERT_EQ(from.size(), 2u) << s.dump();
    const int moved = ((from[1] - from[0]) % 360 + 360) % 360;
    // The quarter turn takes 0.9 s. Pressed again before it ends, the next one starts part of
    // the way round (less than 90 degrees on); the old code jumped to its end (90 and more).
    // A loaded machine may deliver the second press late, near or past the swing's end.
    const std::int64_t apart = at[1] - at[0];
    EXPECT_GT(moved, 5) << s.dump();
    if (apart < 600) {
        EXPECT_LT(moved, 88) << apart << " ms apart\n" << s.dump();
    } else {
        GTEST_SKIP() << "the second press came " << apart << " ms after the first";
    }
}

TEST(KioskSession, TheSameSheetIsNotNewWhenThePhotoWasTakenBeforeThePreviewSawIt) {
    // Play the moment the sheet is down: the photo is taken before the preview's page analysis
    // has seen the sheet. That first sighting, after the photo, is not a new page: play in the
    // show then means the next dance, not another photo of the same sheet.
    const fs::path photo = asset("demo-drawing.png");
    ASSERT_TRUE(fs::exists(photo)) << photo;
    const Session s = runSession(
        "0 camera show " + photo.string() + "\n" + press(0) + press(5000) + "9000 quit\n",
        freshDir("same-sheet"), framesOff());
    ASSERT_EQ(s.exitCode, 0) << s.dump();
    EXPECT_EQ(s.count("capture", "pressed"), 1u) << "one photo (notes may also come in capture)\n"
                                                 << s.dump();
    EXPECT_NE(s.find("show", "first frame"), nullptr) << s.dump();
}

TEST(KioskSession, ACharacterWhoseShowANewSheetCutShortStillJoinsTheAttractLoop) {
    // Two children in a row: the second sheet goes down and play is pressed during the first
    // show. When the second show ends, the attract loop has both characters.
    PUPPET_REQUIRE_DATA(a, "animated-drawings/characters/char1/texture.png");
    PUPPET_REQUIRE_DATA(b, "animated-drawings/characters/char2/texture.png");
    const Session s =
        runSession("0 camera show " + a.string() + "\n" + press(500) + "3000 camera show " +
                       b.string() + "\n" + press(3800) + "9000 button next press\n" +
                       "9100 button next release\n" + "40000 quit\n",
                   freshDir("attract-both"), framesOff());
    ASSERT_EQ(s.exitCode, 0) << s.dump();
    ASSERT_EQ(s.count("capture", "pressed"), 2u) << s.dump();
    const KioskEvent* ended = s.find("attract", "show ended");
    ASSERT_NE(ended, nullptr) << s.dump();
    EXPECT_NE(s.log.find("attract stage: 2 characters"), std::string::npos) << s.log;
}

TEST(KioskSession, TheCheckScreenGoesOnByItself) {
    PUPPET_REQUIRE_DATA(photo, "animated-drawings/characters/char5/image.png");  // six arms
    const Session s =
        runSession("0 camera show " + photo.string() + "\n" + press(500) + "16000 quit\n",
                   freshDir("check-timeout"), framesOff());
    ASSERT_EQ(s.exitCode, 0) << s.dump();
    // Unsure of a six-armed figure: the check first (or a friendly refusal), never stuck.
    const KioskEvent* check = s.find("check");
    const KioskEvent* problem = s.find("problem");
    ASSERT_TRUE(check != nullptr || problem != nullptr || s.find("show", "first frame") != nullptr)
        << s.dump();
    if (check != nullptr) {
        const KioskEvent* show = s.find("show", "first frame", s.indexOf(check));
        ASSERT_NE(show, nullptr) << s.dump();
        EXPECT_GE(show->tMs - check->tMs, 8000 - 100);  // the board's check_timeout_ms
    }
}

// --- staff, service ---------------------------------------------------------------------------

TEST(KioskSession, TheHiddenStaffScreen) {
    const Session s = runSession(
        "500 touch hold 20 20 3500\n"
        "5000 touch tap 164 99\n"       // clip set: the next one
        "5600 touch tap 400 99\n"       // clear the gallery: a tap arms it ...
        "5900 touch hold 400 99 800\n"  // ... and a hold clears
        "6600 touch tap 400 252\n"      // logs and versions
        "7200 touch tap 400 240\n"      // back to the tiles
        "7800 touch tap 635 252\n"      // leave
        "9000 button next press\n9050 button turn press\n12500 button next release\n"
        "12550 button turn release\n14000 quit\n",
        freshDir("staff"), framesOff());
    ASSERT_EQ(s.exitCode, 0) << s.dump();
    const KioskEvent* staff = s.find("staff", "long press in the corner");
    ASSERT_NE(staff, nullptr) << s.dump();
    EXPECT_GE(staff->tMs, 3500);
    EXPECT_NE(s.find("staff", "staff chose the clip set dance"), nullptr) << s.dump();
    EXPECT_NE(s.find("staff", "staff cleared the gallery"), nullptr) << s.dump();
    EXPECT_NE(s.find("attract", "staff left"), nullptr) << s.dump();
    EXPECT_NE(s.find("staff", "next and turn held"), nullptr) << s.dump();
}

TEST(KioskSession, TheGalleryIsNotClearedByTapsOrAStaleArm) {
    // A child who found the staff screen taps the trash tile twice, or taps it and holds it
    // much later: the children's characters stay. Only a tap and a hold within 5 s clear.
    const fs::path photo = asset("demo-drawing.png");
    ASSERT_TRUE(fs::exists(photo)) << photo;
    const std::string start =
        "0 camera show " + photo.string() + "\n" + press(500) + "5000 touch hold 20 20 3500\n";
    const Session taps = runSession(start +
                                        "10000 touch tap 400 99\n10400 touch tap 400 99\n"
                                        "11000 touch tap 400 99\n17000 touch hold 400 99 1200\n"
                                        "20000 quit\n",
                                    freshDir("staff-taps"), framesOff());
    ASSERT_EQ(taps.exitCode, 0) << taps.dump();
    ASSERT_NE(taps.find("staff", "long press in the corner"), nullptr) << taps.dump();
    EXPECT_EQ(taps.find("staff", "cleared the gallery"), nullptr) << taps.dump();
    const Session held =
        runSession(start + "10000 touch tap 400 99\n11000 touch hold 400 99 1200\n16000 quit\n",
                   freshDir("staff-hold"), framesOff());
    ASSERT_EQ(held.exitCode, 0) << held.dump();
    EXPECT_NE(held.find("staff", "staff cleared the gallery: 1 entries removed"), nullptr)
        << held.dump();
    // With the buttons: next to the bin, then one long hold of play arms it but does not
    // clear; a later hold does.
    const std::string toBin = start + "10000 button next press\n10100 button next release\n";
    const Session oneHold =
        runSession(toBin + "11000 button play press\n12500 button play release\n15000 quit\n",
                   freshDir("staff-one-hold"), framesOff());
    ASSERT_EQ(oneHold.exitCode, 0) << oneHold.dump();
    EXPECT_EQ(oneHold.find("staff", "cleared the gallery"), nullptr) << oneHold.dump();
    const Session twoHolds =
        runSession(toBin +
                       "11000 button play press\n11100 button play release\n"
                       "12000 button play press\n13500 button play release\n15000 quit\n",
                   freshDir("staff-two-holds"), framesOff());
    ASSERT_EQ(twoHolds.exitCode, 0) << twoHolds.dump();
    EXPECT_NE(twoHolds.find("staff", "staff cleared the gallery: 1 entries removed"), nullptr)
        << twoHolds.dump();
}

TEST(KioskSession, AJointHeldAndLetGoOnTheCheckScreenDoesNotHoldTheKiosk) {
    // Next and turn together open the check screen during a show; a long press on a joint,
    // lifted without moving, sends no drag end: the check screen still goes on by itself.
    const fs::path photo = asset("demo-drawing.png");
    ASSERT_TRUE(fs::exists(photo)) << photo;
    const Session probe = runSession("0 camera show " + photo.string() + "\n" + press(500) +
                                         "4000 button next press\n4050 button turn press\n"
                                         "4200 button next release\n4250 button turn release\n"
                                         "6000 quit\n",
                                     freshDir("hold-probe"), framesOff());
    const KioskEvent* check = probe.find("check", "helper: turn and next together");
    ASSERT_NE(check, nullptr) << probe.dump();
    const auto neck = jointOnScreen(check->detail, "neck");
    ASSERT_TRUE(neck) << check->detail;
    const std::string at = std::to_string(static_cast<int>(neck->first)) + " " +
                           std::to_string(static_cast<int>(neck->second));
    const Session s = runSession("0 camera show " + photo.string() + "\n" + press(500) +
                                     "4000 button next press\n4050 button turn press\n"
                                     "4200 button next release\n4250 button turn release\n"
                                     "5000 touch hold " +
                                     at + " 900\n40000 quit\n",
                                 freshDir("hold"), framesOff());
    ASSERT_EQ(s.exitCode, 0) << s.dump();
    const KioskEvent* again = s.find("check", "helper: turn and next together");
    ASSERT_NE(again, nullptr) << s.dump();
    const KioskEvent* show = s.find("show", "first frame", s.indexOf(again));
    ASSERT_NE(show, nullptr) << "stuck on the check screen:\n" << s.dump();
    EXPECT_LT(show->tMs, 5900 + 8000 + 3000) << "within the check timeout of the last touch";
}

// The torso edit at 6000 ms with the finger held still at the drag's end for `holdMs` before
// it lifts, the session quitting at `quitMs`; nullopt (with a failure) when no check screen.
std::optional<Session> heldTorsoDrag(const std::string& name, int holdMs, int quitMs) {
    const auto dir = freshDir(name);
    const TorsoEdit e = torsoEdit(dir / "probe", 6000);
    if (e.drag.empty()) {
        ADD_FAILURE() << e.probe.dump();
        return std::nullopt;
    }
    const std::string drag =
        e.drag.substr(0, e.drag.size() - 1) + " " + std::to_string(holdMs) + "\n";
    Session s =
        runSession(e.start + drag + std::to_string(quitMs) + " quit\n", dir / "edit", framesOff());
    EXPECT_EQ(s.exitCode, 0) << s.dump();
    return s;
}

TEST(KioskSession, AJointHeldPastTheCheckTimeoutIsTakenWhenTheFingerLifts) {
    // A child drags the torso and keeps the finger on it, looking, for longer than the check
    // screen's timeout: the show must not start from under the finger and lose the correction.
    ASSERT_TRUE(fs::exists(asset("demo-drawing.png")));
    const auto held = heldTorsoDrag("held-drag", 12000, 32000);
    ASSERT_TRUE(held);
    const Session& s = *held;
    const KioskEvent* moved = s.find("check", "correction: joint torso moved");
    ASSERT_NE(moved, nullptr) << s.dump();
    EXPECT_GE(moved->tMs, 6000 + 12000) << "taken when the finger lifted";
    EXPECT_EQ(moved->detail.find("held still"), std::string::npos) << moved->detail;
    const KioskEvent* check = s.find("check", "helper: long press on play");
    ASSERT_NE(check, nullptr) << s.dump();
    const KioskEvent* show = s.find("show", "first frame", s.indexOf(check));
    ASSERT_NE(show, nullptr) << s.dump();
    EXPECT_GT(s.indexOf(show), s.indexOf(moved)) << "a show began under the finger:\n" << s.dump();
    EXPECT_GE(show->tMs, 6000 + 12000 + 8000 - 100) << "the check timeout counts from the lift";
}

TEST(KioskSession, AJointHeldStillForHalfAMinuteIsKeptAndTheShowGoesOn) {
    // A contact that stays on the glass (a drop of water, a faulty panel, a child who left
    // mid-drag) holds the check screen 30 s at most: the joint stays where it was held.
    ASSERT_TRUE(fs::exists(asset("demo-drawing.png")));
    const auto held = heldTorsoDrag("stuck-drag", 120000, 60000);
    ASSERT_TRUE(held);
    const Session& s = *held;
    const KioskEvent* moved = s.find("check", "held still for");
    ASSERT_NE(moved, nullptr) << s.dump();
    EXPECT_NE(moved->detail.find("correction: joint torso moved"), std::string::npos)
        << moved->detail;
    EXPECT_GE(moved->tMs, 6000 + 30000);
    EXPECT_LT(moved->tMs, 6000 + 30000 + 1000);
    const KioskEvent* show = s.find("show", "first frame", s.indexOf(moved));
    ASSERT_NE(show, nullptr) << "stuck on the check screen:\n" << s.dump();
}

TEST(KioskSession, APressHeldThroughTheCaptureIsNotALongPressInTheShow) {
    // A child holds the big button: its press takes the photo, and its long press (800 ms on)
    // once opened the helper's check screen in the show that had begun by then.
    ASSERT_TRUE(fs::exists(asset("demo-drawing.png")));
    const Session s = runSession("0 camera show " + asset("demo-drawing.png").string() +
                                     "\n1000 button play press\n2500 button play release\n"
                                     "6000 quit\n",  // before the show's own next clip
                                 freshDir("held-play"), framesOff());
    ASSERT_EQ(s.exitCode, 0) << s.dump();
    ASSERT_NE(s.find("show", "first frame"), nullptr) << s.dump();
    EXPECT_EQ(s.find("check"), nullptr) << s.dump();
    EXPECT_EQ(s.count("show", "clip "), 1u) << "the release is not a next clip either:\n"
                                            << s.dump();
}

TEST(KioskSession, TheShowsHelperGesturesDoOnlyTheirOwnThing) {
    // A long press on play, or turn and next together, opens the check screen: the press that
    // began it was also taken as a next clip or a quarter turn.
    ASSERT_TRUE(fs::exists(asset("demo-drawing.png")));
    const std::string start =
        "0 camera show " + asset("demo-drawing.png").string() + "\n" + press(500);
    const Session lp = runSession(start +
                                      "5000 button play press\n6500 button play release\n"
                                      "9000 quit\n",
                                  freshDir("show-long-press"), framesOff());
    ASSERT_EQ(lp.exitCode, 0) << lp.dump();
    const KioskEvent* check = lp.find("check", "helper: long press on play");
    ASSERT_NE(check, nullptr) << lp.dump();
    EXPECT_EQ(lp.count("show", "clip "), 1u) << "only the show's first clip:\n" << lp.dump();
    const Session combo = runSession(start +
                                         "5000 button turn press\n5200 button next press\n"
                                         "5400 button next release\n5500 button turn release\n"
                                         "9000 quit\n",
                                     freshDir("show-combo"), framesOff());
    ASSERT_EQ(combo.exitCode, 0) << combo.dump();
    ASSERT_NE(combo.find("check", "helper: turn and next together"), nullptr) << combo.dump();
    EXPECT_EQ(combo.find("show", "quarter turn"), nullptr) << combo.dump();
    EXPECT_EQ(combo.count("show", "clip "), 1u) << combo.dump();
    // A short press still does what it says, when let go.
    const Session quick =
        runSession(start + press(5000, "turn") + press(6000, "next") + "9000 quit\n",
                   freshDir("show-quick"), framesOff());
    ASSERT_EQ(quick.exitCode, 0) << quick.dump();
    EXPECT_NE(quick.find("show", "quarter turn"), nullptr) << quick.dump();
    EXPECT_EQ(quick.count("show", "clip "), 2u) << quick.dump();
}

TEST(KioskSession, ASlowPressOnTheScreenTakesThePhoto) {
    // Young children press slowly: a 500 ms touch is no tap, and did nothing at all.
    ASSERT_TRUE(fs::exists(asset("demo-drawing.png")));
    const Session s = runSession("0 camera show " + asset("demo-drawing.png").string() +
                                     "\n1000 touch hold 400 240 900\n8000 quit\n",
                                 freshDir("slow-touch"), framesOff());
    ASSERT_EQ(s.exitCode, 0) << s.dump();
    EXPECT_NE(s.find("capture"), nullptr) << s.dump();
}

TEST(KioskSession, ACorrectionLeftForTheStaffScreenIsSaved) {
    // A helper corrects the figure on the check screen, then opens the staff screen instead of
    // playing: the correction goes into the child's gallery entry all the same.
    ASSERT_TRUE(fs::exists(asset("demo-drawing.png")));
    const auto dir = freshDir("staff-save");
    const TorsoEdit e = torsoEdit(dir / "probe", 6000);
    ASSERT_FALSE(e.drag.empty()) << e.probe.dump();
    const Session s = runSession(e.start + e.drag +
                                     "8000 button next press\n8050 button turn press\n"
                                     "11500 button next release\n11550 button turn release\n"
                                     "14000 quit\n",
                                 dir / "edit", framesOff());
    ASSERT_EQ(s.exitCode, 0) << s.dump();
    const KioskEvent* moved = s.find("check", "correction: joint torso moved");
    ASSERT_NE(moved, nullptr) << s.dump();
    const KioskEvent* staff = s.find("staff", "next and turn held", s.indexOf(moved));
    ASSERT_NE(staff, nullptr) << s.dump();
    EXPECT_NE(s.find("staff", "correction saved to the gallery entry 1", s.indexOf(staff)), nullptr)
        << s.dump();
}

TEST(KioskSession, TheTouchCalibrationIsKeptAcrossARestartAndNonsenseIsRefused) {
    const auto out = freshDir("calibration");
    // Staff screen, the calibration tile, then the four targets (800x480: 10%/12% in from the
    // corners) tapped 12 px right of where they are.
    const std::string staff = "500 touch hold 20 20 3500\n5000 touch tap 635 99\n";
    const Session a = runSession(staff +
                                     "5600 touch tap 92 58\n6000 touch tap 732 58\n"
                                     "6400 touch tap 732 422\n6800 touch tap 92 422\n"
                                     "8000 quit\n",
                                 out, framesOff());
    ASSERT_EQ(a.exitCode, 0) << a.dump();
    ASSERT_NE(a.find("staff", "staff calibrated the touchscreen"), nullptr) << a.dump();
    std::ifstream in(out / "touch-correction.txt");
    std::array<double, 6> m{};
    for (double& v : m) {
        ASSERT_TRUE(in >> v);
    }
    // (The targets sit at fractions of the screen and touches arrive in whole device units.)
    EXPECT_NEAR(m[0], 1, 0.01);
    EXPECT_NEAR(m[2], -12, 1.0) << "the taps were 12 px to the right";
    EXPECT_NEAR(m[4], 1, 0.01);
    EXPECT_NEAR(m[5], 0, 1.0);
    // The next start uses it; four taps in one place are refused and change nothing.
    const Session b = runSession(staff +
                                     "5600 touch tap 400 240\n6000 touch tap 400 240\n"
                                     "6400 touch tap 400 240\n6800 touch tap 400 240\n"
                                     "8000 quit\n",
                                 out, framesOff());
    ASSERT_EQ(b.exitCode, 0) << b.dump();
    EXPECT_NE(b.log.find("staff calibration loaded"), std::string::npos) << b.log;
    EXPECT_NE(b.find("staff", "touch calibration refused"), nullptr) << b.dump();
    std::ifstream again(out / "touch-correction.txt");
    double first = 0;
    ASSERT_TRUE(again >> first);
    EXPECT_NEAR(first, m[0], 1e-9);
}

TEST(KioskSession, SigtermStopsCleanly) {
    const auto out = freshDir("sigterm");
    {
        std::ofstream f(out / "session.txt");
        f << "600000 quit\n";
    }
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
        const std::string board = (sourceDir() / "board" / "sim").string();
        const std::string script = (out / "session.txt").string();
        const std::string o = out.string();
        freopen("/dev/null", "w", stderr);
        execl(PUPPET_KIOSK_BIN, PUPPET_KIOSK_BIN, "--board", board.c_str(), "--script",
              script.c_str(), "--out", o.c_str(), "--every", "0", static_cast<char*>(nullptr));
        _exit(127);
    }
    std::this_thread::sleep_for(std::chrono::seconds(4));
    kill(pid, SIGTERM);
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0);
    const std::string all = readAll(out / "events.jsonl");
    EXPECT_NE(all.find("\"state\": \"stopped\", \"detail\": \"signal SIGTERM"), std::string::npos)
        << all;
}

// A service manager's notify socket: a datagram socket bound at `path` (-1 on failure).
int bindNotifySocket(const std::string& path, int flags = SOCK_NONBLOCK) {
    const int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | flags, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
    if (fd >= 0 && bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
        close(fd);
        return -1;
    }
    return fd;
}

TEST(KioskSession, NotifiesSystemdAndFeedsTheWatchdog) {
    const auto out = freshDir("notify");
    const std::string sock = (out / "notify.sock").string();
    const int fd = bindNotifySocket(sock);
    ASSERT_GE(fd, 0);
    SessionOptions o;
    o.env["NOTIFY_SOCKET"] = sock;
    o.env["WATCHDOG_USEC"] = "300000";
    o.args = {"--every", "0"};
    // Read as systemd does, while the kiosk runs (a datagram queue holds only a few).
    std::string got;
    std::atomic<bool> done{false};
    std::thread reader([&] {
        char buf[512];
        while (!done.load()) {
            const ssize_t n = recv(fd, buf, sizeof buf, 0);
            if (n > 0) {
                got += std::string(buf, static_cast<std::size_t>(n)) + "|";
            } else {
                std::this_thread::sleep_for(std::chrono::milliseconds(2));
            }
        }
    });
    const Session s = runSession("4000 quit\n", out / "run", o);
    done = true;
    reader.join();
    char last[512];
    for (ssize_t n = 0; (n = recv(fd, last, sizeof last, 0)) > 0;) {
        got += std::string(last, static_cast<std::size_t>(n)) + "|";
    }
    close(fd);
    ASSERT_EQ(s.exitCode, 0) << s.dump();
#if PUPPET_HAVE_SYSTEMD
    EXPECT_NE(got.find("READY=1"), std::string::npos) << got;
    EXPECT_NE(got.find("WATCHDOG=1"), std::string::npos) << got;
    EXPECT_NE(got.find("STOPPING=1"), std::string::npos) << got;
#else
    GTEST_SKIP() << "built without libsystemd";
#endif
}

TEST(KioskSession, TheWatchdogReachesAManagerThatReExecuted) {
    // systemd re-executing itself makes its notify socket anew at the same path: the kiosk's
    // connected socket goes stale, and it must connect again or the watchdog would starve.
    const auto out = freshDir("notify-reexec");
    const std::string sock = (out / "notify.sock").string();
    int fd = bindNotifySocket(sock);
    ASSERT_GE(fd, 0);
    SessionOptions o;
    o.env["NOTIFY_SOCKET"] = sock;
    o.env["WATCHDOG_USEC"] = "300000";
    o.args = {"--every", "0"};
    std::string after;
    std::atomic<bool> done{false};
    std::thread manager([&] {
        char buf[512];
        bool reexecuted = false;
        while (!done.load()) {
            const ssize_t n = recv(fd, buf, sizeof buf, 0);
            if (n <= 0) {
                std::this_thread::sleep_for(std::chrono::milliseconds(2));
                continue;
            }
            const std::string got(buf, static_cast<std::size_t>(n));
            if (reexecuted) {
                after += got + "|";
            } else if (got.find("WATCHDOG=1") != std::string::npos) {
                // The first feed arrived: now the manager re-executes.
                close(fd);
                unlink(sock.c_str());
                fd = bindNotifySocket(sock);
                reexecuted = true;
            }
        }
    });
    const Session s = runSession("20000 quit\n", out / "run", o);
    done = true;
    manager.join();
    close(fd);
    ASSERT_EQ(s.exitCode, 0) << s.dump();
#if PUPPET_HAVE_SYSTEMD
    EXPECT_NE(after.find("WATCHDOG=1"), std::string::npos)
        << "nothing reached the new socket: " << after;
#else
    GTEST_SKIP() << "built without libsystemd";
#endif
}

TEST(KioskSession, AServiceManagerThatNeverReadsCannotStallTheLoop) {
    // A hung manager: the socket exists, its queue fills and is never read. The kiosk drops
    // what it cannot send (the log says so once) and still ends its session on time.
    const auto out = freshDir("notify-stuck");
    const std::string sock = (out / "notify.sock").string();
    const int fd = bindNotifySocket(sock, 0);
    ASSERT_GE(fd, 0);
    SessionOptions o;
    o.env["NOTIFY_SOCKET"] = sock;
    o.env["WATCHDOG_USEC"] = "30000";  // a feed every 10 ms: the queue fills within a second
    o.args = {"--every", "0"};
    const auto t0 = std::chrono::steady_clock::now();
    const Session s = runSession("3000 quit\n", out / "run", o);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    close(fd);
    ASSERT_EQ(s.exitCode, 0) << s.dump();
    EXPECT_LT(wall, 60.0) << "the session of 3 s took " << wall << " s";
#if PUPPET_HAVE_SYSTEMD
    EXPECT_NE(s.log.find("did not take a notification"), std::string::npos) << s.log;
#endif
}

TEST(KioskSession, ADisplayThatFailsEveryFrameIsLoggedSparinglyAndStopsTheWatchdog) {
    // 12 s of frames that cannot begin (a lost DRM master): the log says so when it starts and
    // every 10 s, not 60 times a second; after 10 s the watchdog is no longer fed (systemd then
    // restarts the kiosk); when frames work again the kiosk says so and carries on.
    const auto out = freshDir("display-fault");
    const Session s =
        runSession("1000 display fail\n13000 display ok\n15000 quit\n", out, framesOff());
    ASSERT_EQ(s.exitCode, 0) << s.log;
    std::size_t failures = 0;
    for (std::size_t at = 0; (at = s.log.find("scripted fault", at)) != std::string::npos; ++at) {
        ++failures;
    }
    EXPECT_GE(failures, 2u) << s.log;
    EXPECT_LE(failures, 3u) << s.log;
    EXPECT_NE(s.log.find("the watchdog is no longer fed"), std::string::npos) << s.log;
    EXPECT_NE(s.log.find("frames are shown again after"), std::string::npos) << s.log;
}

TEST(KioskSession, ADisplayScriptLineNeedsFailOrOk) {
    const auto out = freshDir("display-bad");
    const Session s = runSession("10 display flicker\n20 quit\n", out);
    EXPECT_EQ(s.exitCode, 2);
    EXPECT_NE(s.log.find("display fail|ok"), std::string::npos) << s.log;
}

TEST(KioskSession, BadScriptsAndBoardsAreRefusedWithTheReason) {
    const auto out = freshDir("bad");
    const Session s = runSession("10 quit\n5 quit\n", out);
    EXPECT_EQ(s.exitCode, 2);
    EXPECT_NE(s.log.find("line 2"), std::string::npos) << s.log;
    // A simulated session is a test: its board must be the one it names (a kiosk without a
    // script runs on a stand-in instead: BoardFallback in BoardConfigTest).
    SessionOptions o;
    o.board = out / "no-board";
    const Session b = runSession("10 quit\n", out / "b", o);
    EXPECT_EQ(b.exitCode, 1);
    EXPECT_NE(b.log.find("no board config"), std::string::npos) << b.log;
}

}  // namespace
}  // namespace puppet::testing
