// Unit tests of the kiosk's parts that need no display: the session script, the sim clock, the
// event log, the worker, the pictures, the painter, the PNG writer, the power switch.

#include <chrono>
#include <cstdio>
#include <fstream>
#include <set>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <puppet/annotation/Understand.hpp>
#include <puppet/drivers/MemoryFileSystem.hpp>
#include <puppet/firmware/Devices.hpp>
#include <puppet/firmware/EventLog.hpp>
#include <puppet/firmware/Painter.hpp>
#include <puppet/firmware/Pictures.hpp>
#include <puppet/firmware/Recorder.hpp>
#include <puppet/firmware/Script.hpp>
#include <puppet/firmware/SimClock.hpp>
#include <puppet/firmware/Worker.hpp>
#include <puppet/scene/DrawList.hpp>
#include <puppet/testing/Allocations.hpp>
#include <puppet/testing/ScratchDir.hpp>

#include "../image/Synthetic.hpp"

namespace puppet::firmware {
namespace {

using namespace std::chrono_literals;

// --- script -------------------------------------------------------------------------------------

TEST(Script, ParsesEveryAction) {
    auto s = parseScript(R"(# a session
0 camera show photos/char 4.png
10 camera blank
20 camera unplug
30 camera plug
1500 button play press
1600 button play release
2000 touch tap 400 240
2100 touch drag 10 20 300 40
2150 touch drag 10 20 300 40 9000
2200 touch hold 5 5 3500
3000 power cut
3001 power cut 4
20000 quit
)",
                         "/base");
    ASSERT_TRUE(s) << s.error().message;
    ASSERT_EQ(s->events.size(), 13u);
    EXPECT_EQ(s->events[0].device, ScriptDevice::Camera);
    EXPECT_EQ(s->events[0].action, "show");
    EXPECT_EQ(s->events[0].name, "/base/photos/char 4.png");
    EXPECT_EQ(s->events[4].device, ScriptDevice::Button);
    EXPECT_EQ(s->events[4].name, "play");
    EXPECT_EQ(s->events[4].action, "press");
    EXPECT_EQ(s->events[4].atMs, 1500);
    EXPECT_EQ(s->events[6].numbers, (std::vector<double>{400, 240}));
    EXPECT_EQ(s->events[7].numbers, (std::vector<double>{10, 20, 300, 40}));
    EXPECT_EQ(s->events[8].numbers, (std::vector<double>{10, 20, 300, 40, 9000}));
    EXPECT_EQ(s->events[9].action, "hold");
    EXPECT_TRUE(s->events[10].numbers.empty());
    EXPECT_EQ(s->events[11].numbers, std::vector<double>{4});
    EXPECT_EQ(s->events[12].device, ScriptDevice::Quit);
    EXPECT_EQ(s->endMs(), 20000);
    EXPECT_EQ(s->events[5].line, 7);
}

TEST(Script, AbsoluteImagePathsStay) {
    auto s = parseScript("0 camera show /data/x.png\n", "/base");
    ASSERT_TRUE(s);
    EXPECT_EQ(s->events[0].name, "/data/x.png");
}

struct BadLine {
    const char* text;
    const char* message;
};
class ScriptErrors : public ::testing::TestWithParam<BadLine> {};

TEST_P(ScriptErrors, NameTheLine) {
    auto s = parseScript(GetParam().text, "/");
    ASSERT_FALSE(s) << GetParam().text;
    EXPECT_NE(s.error().message.find(GetParam().message), std::string::npos)
        << "got: " << s.error().message;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, ScriptErrors,
    ::testing::Values(BadLine{"abc camera blank", "line 1: \"abc\" is not a time"},
                      BadLine{"10 quit\n5 quit", "line 2: time 5 ms is before"},
                      BadLine{"0 toaster on", "device \"toaster\""},
                      BadLine{"0 camera zoom", "camera action \"zoom\""},
                      BadLine{"0 camera show", "camera show IMAGE"},
                      BadLine{"0 button play", "button NAME press|release"},
                      BadLine{"0 button play hold", "button NAME press|release"},
                      BadLine{"0 touch tap 1", "touch tap X Y"},
                      BadLine{"0 touch tap 1 y", "\"y\" is not a number"},
                      BadLine{"0 touch tap -1 2", "must not be negative"},
                      BadLine{"0 touch drag 1 2 3", "touch drag X1 Y1 X2 Y2 [HOLD_MS]"},
                      BadLine{"0 touch drag 1 2 3 4 5 6", "touch drag X1 Y1 X2 Y2 [HOLD_MS]"},
                      BadLine{"0 touch swipe 1 2", "touch action \"swipe\""},
                      BadLine{"0 power off", "power cut [N]"},
                      BadLine{"0 quit now", "\"quit\" takes no arguments"},
                      BadLine{"0", "a device is missing"}));

// --- the display chain ---------------------------------------------------------------------------

TEST(DisplayChain, TheBoardsOrderIsTriedWithTheBackendsThisBuildHas) {
    // The rpi5 order, with a KMS device that is not there: KMS must really be tried (its own
    // error), then headless, then null; the kiosk always gets a display.
    BoardConfig board;
    board.display.backends = {"kms", "headless"};
    board.display.kmsDevice = "/nonexistent/dri/card9";
    board.display.width = 64;
    board.display.height = 48;
    board.display.samples = 0;
    Devices d;
    openDisplayDevice(d, board);
    ASSERT_TRUE(d.display);
    ASSERT_FALSE(d.displayAttempts.empty());
    const std::string& kms = d.displayAttempts.front();
    EXPECT_EQ(kms.rfind("kms (", 0), 0u) << kms;
#if PUPPET_TEST_HAVE_KMS
    EXPECT_EQ(kms.find("not built"), std::string::npos) << kms;
    EXPECT_NE(kms.find("/nonexistent/dri/card9"), std::string::npos) << kms;
#else
    EXPECT_NE(kms.find("not built into this firmware"), std::string::npos) << kms;
#endif
#if PUPPET_TEST_HAVE_EGL
    ASSERT_GE(d.displayAttempts.size(), 2u);
    EXPECT_EQ(d.displayAttempts[1], "headless");
    EXPECT_EQ(d.display->name(), "headless");
#endif
}

// --- sim clock -----------------------------------------------------------------------------------

TEST(SimClock, SkipsAheadAndPausesWithoutGoingBack) {
    SimClock c;
    const auto a = c.now();
    c.skip(5s);
    const auto r0 = std::chrono::steady_clock::now();  // real time around b..d
    const auto b = c.now();
    EXPECT_GE(b - a, 5s);
    c.skip(-1s);  // ignored
    EXPECT_GE(c.now(), b);
    {
        const SimPause p(c, true);
        const auto p0 = c.now();
        std::this_thread::sleep_for(30ms);
        EXPECT_EQ(c.now(), p0);  // the simulation's own work takes no time
    }
    const auto d = c.now();
    const auto r1 = std::chrono::steady_clock::now();
    // It goes on from where it stood: of the real time from b to d, the 30 ms paused are not
    // counted (exactly, whatever the machine's load).
    EXPECT_LE(d - b, std::chrono::duration_cast<std::chrono::nanoseconds>(r1 - r0) - 30ms);
    std::this_thread::sleep_for(20ms);
    EXPECT_GE(c.now() - d, 18ms);
    {
        const SimPause none(c, false);  // not paused
        const auto e0 = c.now();
        std::this_thread::sleep_for(10ms);
        EXPECT_GT(c.now(), e0);
    }
}

TEST(SimClock, RealTimeFlowsWhenNothingIsSkipped) {
    SimClock c;
    const auto a = c.now();
    std::this_thread::sleep_for(30ms);
    EXPECT_GE(c.now() - a, 25ms);
}

// --- event log -----------------------------------------------------------------------------------

TEST(EventLog, WritesOneJsonObjectALine) {
    const puppet::testing::ScratchDir scratch("puppet-eventlog-test");
    const auto file = scratch / "events.jsonl";
    {
        EventLog log;
        ASSERT_TRUE(log.open(file));
        log.add(0, "attract");
        log.add(1523, "capture", "play pressed; \"quoted\"\nnew line\ttab \x01");
        EXPECT_EQ(log.size(), 2u);
        EXPECT_EQ(log.events()[1].state, "capture");
    }
    std::ifstream in(file);
    std::string line;
    std::vector<nlohmann::json> lines;
    while (std::getline(in, line)) {
        lines.push_back(nlohmann::json::parse(line));
    }
    ASSERT_EQ(lines.size(), 2u);
    EXPECT_EQ(lines[0]["t_ms"], 0);
    EXPECT_EQ(lines[0]["state"], "attract");
    EXPECT_FALSE(lines[0].contains("detail"));
    EXPECT_EQ(lines[1]["t_ms"], 1523);
    EXPECT_EQ(lines[1]["detail"], "play pressed; \"quoted\"\nnew line\ttab \x01");
}

TEST(EventLog, OpenFailsOnAnUnwritablePath) {
    EventLog log;
    EXPECT_FALSE(log.open("/proc/no/such/dir/events.jsonl"));
    log.add(1, "attract");  // still kept in memory
    EXPECT_EQ(log.size(), 1u);
}

// --- worker --------------------------------------------------------------------------------------

TEST(Worker, RunsJobsInOrderUrgentFirstAndSurvivesThrows) {
    Worker w("test");
    std::mutex m;
    std::vector<int> order;
    std::atomic<bool> gate{false}, started{false};
    w.submit([&] {
        started = true;
        while (!gate.load()) {
            std::this_thread::sleep_for(1ms);
        }
        const std::lock_guard l(m);
        order.push_back(0);
    });
    while (!started.load()) {
        std::this_thread::sleep_for(1ms);
    }
    w.submit([&] {
        const std::lock_guard l(m);
        order.push_back(1);
    });
    w.submit([] { throw std::runtime_error("boom"); });
    w.submitUrgent([&] {
        const std::lock_guard l(m);
        order.push_back(2);
    });
    EXPECT_TRUE(w.busy());
    gate = true;
    w.drain();
    EXPECT_FALSE(w.busy());
    EXPECT_EQ(order, (std::vector<int>{0, 2, 1}));
    EXPECT_EQ(w.failures(), 1u);
}

TEST(Worker, AJobThatThrowsTellsItsWaiter) {
    Worker w("test");
    std::string heard;
    int handled = 0;
    w.submit([] { throw std::runtime_error("out of memory in understand"); },
             [&](const std::string& what) {
                 heard = what;
                 ++handled;
             });
    w.submitUrgent([] { throw 42; },
                   [&](const std::string& what) {
                       EXPECT_EQ(what, "an unknown exception");
                       ++handled;
                   });
    w.submit([] {}, [&](const std::string&) { ADD_FAILURE() << "a job that ends is no failure"; });
    w.submit([] { throw std::logic_error("x"); },
             [](const std::string&) { throw std::runtime_error("the handler too"); });
    w.drain();
    EXPECT_EQ(heard, "out of memory in understand");
    EXPECT_EQ(handled, 2);
    EXPECT_EQ(w.failures(), 3u);
    bool ran = false;
    w.submit([&] { ran = true; });
    w.drain();
    EXPECT_TRUE(ran) << "the worker carries on";
}

// --- pictures and painter ------------------------------------------------------------------------

TEST(Pictures, ARefusedPhotoGetsThePictureOfWhatWouldFixIt) {
    // Real refusals of the understanding, each to the picture that tells the child what to do.
    // A figure too small once showed "more light": its message asks for "a darker pen".
    auto problem = [](const cv::Mat3b& photo) {
        auto u = annotation::understand(photo);
        EXPECT_FALSE(u);
        return u ? ProblemKind::Count : problemFor(u.error());
    };
    cv::Mat3b small = puppet::testing::blankPage({900, 1200});
    puppet::testing::FigureSpec f;
    f.top = {450, 500};
    f.height = 60;
    f.stroke = 2;
    puppet::testing::drawFigure(small, f);
    EXPECT_EQ(problem(small), ProblemKind::NoFigure);
    EXPECT_EQ(problem(puppet::testing::blankPage({900, 1200})), ProblemKind::NoFigure);
    EXPECT_EQ(problem(puppet::testing::blankPage({900, 1200}, {18, 18, 18})), ProblemKind::TooDark);
    cv::Mat3b page = puppet::testing::blankPage({900, 1200});
    puppet::testing::drawFigure(page, puppet::testing::FigureSpec{});
    cv::Mat3b blurred;
    cv::GaussianBlur(page, blurred, {0, 0}, 9.0);
    EXPECT_EQ(problem(blurred), ProblemKind::Blurred);
    EXPECT_EQ(problem(cv::Mat3b(900, 1200, cv::Vec3b(20, 90, 200))), ProblemKind::NoPage);
    // By the refusal or the code, whatever the words say.
    EXPECT_EQ(problemFor(Error{Errc::NoFigure, "too faint: use a darker pen"}),
              ProblemKind::NoFigure);
    EXPECT_EQ(problemFor(Error{Errc::BadImage, "x", Refusal::Blurred}), ProblemKind::Blurred);
    EXPECT_EQ(problemFor(Error{Errc::DeviceError, "the camera is dark"}), ProblemKind::CameraGone);
    EXPECT_EQ(problemFor(Error{Errc::Internal, "blurred"}), ProblemKind::Internal);
}

TEST(Pictures, EveryIconAndProblemIsDrawn) {
    PictureBook book(64, 240, 160);
    for (int i = 1; i < static_cast<int>(Icon::Count); ++i) {  // White is all opaque
        const cv::Mat4b m = book.iconImage(static_cast<Icon>(i));
        ASSERT_EQ(m.rows, 64);
        std::vector<cv::Mat> ch;
        cv::split(m, ch);
        const double cover = cv::mean(ch[3])[0] / 255.0;
        EXPECT_GT(cover, 0.05) << "icon " << i << " is almost empty";
        EXPECT_LT(cover, 0.95) << "icon " << i << " fills its square";
        EXPECT_EQ(book.icon(static_cast<Icon>(i)).width, 64);
    }
    std::set<std::uint64_t> keys;
    for (int i = 0; i < static_cast<int>(ProblemKind::Count); ++i) {
        const auto k = static_cast<ProblemKind>(i);
        const cv::Mat4b m = book.problemImage(k);
        ASSERT_EQ(m.cols, 240);
        ASSERT_EQ(m.rows, 160);
        keys.insert(book.problem(k).key);
        // Wordless scenes, each different from the others.
        for (int j = 0; j < i; ++j) {
            cv::Mat diff;
            cv::absdiff(m, book.problemImage(static_cast<ProblemKind>(j)), diff);
            EXPECT_GT(cv::mean(diff)[0] + cv::mean(diff)[1] + cv::mean(diff)[2], 3.0)
                << name(k) << " looks like " << name(static_cast<ProblemKind>(j));
        }
        EXPECT_NE(name(k), "unknown");
    }
    EXPECT_EQ(keys.size(), static_cast<std::size_t>(ProblemKind::Count));
}

TEST(Painter, AppendsValidCommandsAndAllocatesNothingOnceWarm) {
    PictureBook book(32, 64, 48);
    scene::DrawList list;
    Painter p;
    auto frame = [&] {
        list.clear();
        p.begin(list, 800, 480);
        p.quad(book.icon(Icon::Disc), {10, 10, 100, 100}, tint(52, 178, 74));
        p.rotated(book.icon(Icon::Star), {200, 200}, 40, 40, 0.5f, tint(255, 255, 255));
        p.line(book.icon(Icon::White), {0, 0}, {100, 50}, 4, tint(0, 0, 0));
        const glm::vec2 c[4] = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
        p.outline(book.icon(Icon::White), c, 2, tint(255, 0, 0));
        p.fit(book.problem(ProblemKind::TooDark), {0, 0, 800, 480}, tint(255, 255, 255));
        p.quad(book.icon(Icon::Disc), {0, 0, 10, 10}, tint(0, 0, 0, 0.0f));  // invisible: skipped
    };
    frame();
    ASSERT_TRUE(scene::validate(list));
    EXPECT_EQ(list.commands.size(), 1u + 1u + 1u + 4u + 1u);
    EXPECT_EQ(list.indices.size(), list.commands.size() * 6);
    EXPECT_EQ(list.transforms.size(), 1u);
    // The pixel transform maps the screen's corners to clip space.
    const glm::vec4 tl = list.transforms[0] * glm::vec4(0, 0, 0, 1);
    const glm::vec4 br = list.transforms[0] * glm::vec4(800, 480, 0, 1);
    EXPECT_FLOAT_EQ(tl.x, -1);
    EXPECT_FLOAT_EQ(tl.y, 1);
    EXPECT_FLOAT_EQ(br.x, 1);
    EXPECT_FLOAT_EQ(br.y, -1);
    puppet::testing::countThisThread();
    frame();
    puppet::testing::stopCounting();
    EXPECT_EQ(puppet::testing::countedAllocations(), 0u);
}

TEST(Painter, FitKeepsTheAspectRatio) {
    const Rect r = fitRect(200, 100, {0, 0, 100, 100});
    EXPECT_FLOAT_EQ(r.w, 100);
    EXPECT_FLOAT_EQ(r.h, 50);
    EXPECT_FLOAT_EQ(r.y, 25);
    const glm::vec4 t = tint(255, 255, 255, 0.5f);
    EXPECT_FLOAT_EQ(t.a, 0.5f);
    EXPECT_FLOAT_EQ(t.r, 0.5f);  // premultiplied
}

// --- PNG writer ----------------------------------------------------------------------------------

TEST(Recorder, WritesPngsThatReadBackExactly) {
    display::Image img;
    img.width = 37;
    img.height = 21;
    img.rgba.resize(37 * 21 * 4);
    for (std::size_t i = 0; i < img.rgba.size(); ++i) {
        img.rgba[i] = static_cast<std::uint8_t>((i * 7919) % 251);
    }
    const puppet::testing::ScratchDir scratch("puppet-recorder-test");
    const auto dir = scratch / "out";  // not there yet
    {
        auto r = Recorder::open(dir, 3);
        ASSERT_TRUE(r) << r.error().message;
        for (std::uint64_t n = 1; n <= 8; ++n) {
            display::Image& b = (*r)->acquire();
            b = img;
            (*r)->submit(n);
        }
        (*r)->flush();
        EXPECT_EQ((*r)->written(), 8u);
    }
    const cv::Mat m = cv::imread((dir / "frames" / "00008.png").string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(m.type(), CV_8UC3);
    ASSERT_EQ(m.cols, 37);
    for (int y = 0; y < 21; ++y) {
        for (int x = 0; x < 37; ++x) {
            const std::uint8_t* p = img.rgba.data() + (y * 37 + x) * 4;
            const cv::Vec3b v = m.at<cv::Vec3b>(y, x);
            ASSERT_EQ(v[2], p[0]);
            ASSERT_EQ(v[1], p[1]);
            ASSERT_EQ(v[0], p[2]);
        }
    }
}

// --- the power switch ----------------------------------------------------------------------------

TEST(PowerSwitch, CutsThePowerBetweenTwoCalls) {
    auto run = [] {
        PowerSwitchFileSystem fs(std::make_unique<drivers::MemoryFileSystem>());
        fs.cutAfter(2);
        (void)fs.makeDirectory("/a");
        (void)fs.makeDirectory("/b");
        std::fprintf(stderr, "still alive\n");
        (void)fs.makeDirectory("/c");  // the third call never returns
        std::fprintf(stderr, "after the cut\n");
        std::exit(0);
    };
    EXPECT_EXIT(run(), ::testing::ExitedWithCode(PowerSwitchFileSystem::kExitCode), "still alive");
}

TEST(PowerSwitch, PassesCallsThroughUntilArmed) {
    auto mem = std::make_unique<drivers::MemoryFileSystem>();
    drivers::MemoryFileSystem* m = mem.get();
    PowerSwitchFileSystem fs(std::move(mem));
    ASSERT_TRUE(fs.makeDirectory("/g"));
    const std::vector<std::uint8_t> bytes{1, 2, 3};
    auto w = drivers::writeFileAtomically(fs, "/g", "x", ".tmp-x", bytes);
    ASSERT_TRUE(w);
    EXPECT_EQ(*m->contents("/g/x"), bytes);
    EXPECT_GE(fs.calls(), 6u);
}

}  // namespace
}  // namespace puppet::firmware
