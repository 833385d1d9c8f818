#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include <puppet/drivers/Buttons.hpp>
#include <puppet/testing/ScratchDir.hpp>

#if PUPPET_HAVE_GPIOD
#include <puppet/drivers/GpiodButtons.hpp>
#endif

namespace puppet::drivers {
namespace {

using namespace std::chrono_literals;

struct Seen {
    std::string name;
    ButtonAction action;
    Duration at;  // since the script started
    Duration held;
    bool wasLong;
};

class ButtonScript : public ::testing::Test {
protected:
    std::vector<Seen> run(const std::string& script, Duration total,
                          std::vector<ButtonLine> lines = {{"capture", "17", true},
                                                           {"next", "27", true}}) {
        ScriptedButtonsConfig config;
        config.script = script;
        config.buttons = std::move(lines);
        config.timing.debounce = 20ms;
        config.timing.longPress = 800ms;
        const Instant start = clock_.now();
        ScriptedButtons buttons(loop_, config);
        std::vector<Seen> seen;
        buttons.setHandler([&](const ButtonEvent& e) {
            seen.push_back(
                Seen{std::string(e.name), e.action, e.time - start, e.held, e.wasLongPress});
            // Events come when they are due on the loop's clock, never early.
            EXPECT_GE(clock_.now(), e.time);
        });
        EXPECT_TRUE(runFakeTime(loop_, clock_, total));
        EXPECT_TRUE(buttons.finished());
        return seen;
    }
    FakeClock clock_;
    EventLoop loop_{clock_};
};

TEST_F(ButtonScript, BouncesCollapseToOnePressAndOneRelease) {
    const auto seen = run(R"(
        # contact bounce on press (3 ms) and on release (4 ms)
        100 capture down
        101 capture up
        102 capture down
        103 capture up
        104 capture down
        300 capture up
        302 capture down
        304 capture up
    )",
                          2s);
    ASSERT_EQ(seen.size(), 2u);
    EXPECT_EQ(seen[0].action, ButtonAction::Press);
    EXPECT_EQ(seen[0].at, 104ms);  // the edge that began the stable level
    EXPECT_EQ(seen[1].action, ButtonAction::Release);
    EXPECT_EQ(seen[1].at, 304ms);
    EXPECT_EQ(seen[1].held, 200ms);
    EXPECT_FALSE(seen[1].wasLong);
}

TEST_F(ButtonScript, GlitchShorterThanTheDebounceIsIgnored) {
    const auto seen = run("100 capture down\n119 capture up\n500 next down\n519.9 next up\n", 1s);
    EXPECT_TRUE(seen.empty());
}

TEST_F(ButtonScript, LevelHeldForExactlyTheDebounceCounts) {
    const auto seen = run("100 capture down\n120 capture up\n", 1s);
    ASSERT_EQ(seen.size(), 2u);
    EXPECT_EQ(seen[0].at, 100ms);
    EXPECT_EQ(seen[1].at, 120ms);
}

TEST_F(ButtonScript, LongPressFiresOnceAtTheThreshold) {
    const auto seen = run("100 capture down\n2100 capture up\n", 3s);
    ASSERT_EQ(seen.size(), 3u);
    EXPECT_EQ(seen[0].action, ButtonAction::Press);
    EXPECT_EQ(seen[1].action, ButtonAction::LongPress);
    EXPECT_EQ(seen[1].at, 900ms);
    EXPECT_EQ(seen[1].held, 800ms);
    EXPECT_EQ(seen[2].action, ButtonAction::Release);
    EXPECT_EQ(seen[2].held, 2000ms);
    EXPECT_TRUE(seen[2].wasLong);
}

TEST_F(ButtonScript, PressJustShortOfTheThresholdIsNotLong) {
    const auto seen = run("100 capture down\n899 capture up\n", 3s);
    ASSERT_EQ(seen.size(), 2u);
    EXPECT_EQ(seen[1].action, ButtonAction::Release);
    EXPECT_FALSE(seen[1].wasLong);
    // A bounce in the middle of a long hold does not restart the long-press count.
    const auto bounced =
        run("100 capture down\n500 capture up\n505 capture down\n1500 capture up\n", 2s);
    ASSERT_EQ(bounced.size(), 3u);
    EXPECT_EQ(bounced[1].action, ButtonAction::LongPress);
    EXPECT_EQ(bounced[1].at, 900ms);
    // A bounce right at the threshold delays the long-press until it is known to be one.
    const auto late =
        run("100 capture down\n890 capture up\n905 capture down\n1500 capture up\n", 2s);
    ASSERT_EQ(late.size(), 3u);
    EXPECT_EQ(late[1].action, ButtonAction::LongPress);
    EXPECT_EQ(late[1].at, 900ms);
}

TEST_F(ButtonScript, PhysicalLevelsGoThroughActiveLow) {
    // "capture" is active-low (pressed = low), "next" active-high (pressed = high).
    const auto seen = run("0 capture low\n100 capture high\n200 next high\n300 next 0\n", 1s,
                          {{"capture", "17", true}, {"next", "27", false}});
    ASSERT_EQ(seen.size(), 4u);
    EXPECT_EQ(seen[0].name, "capture");
    EXPECT_EQ(seen[0].action, ButtonAction::Press);
    EXPECT_EQ(seen[1].action, ButtonAction::Release);
    EXPECT_EQ(seen[2].name, "next");
    EXPECT_EQ(seen[2].action, ButtonAction::Press);
    EXPECT_EQ(seen[3].action, ButtonAction::Release);
}

TEST_F(ButtonScript, ButtonsAreIndependent) {
    const auto seen =
        run("100 capture down\n105 next down\n110 next up\n115 next down\n"
            "300 capture up\n400 next up\n",
            1s);
    ASSERT_EQ(seen.size(), 4u);
    EXPECT_EQ(seen[0].name, "capture");
    EXPECT_EQ(seen[0].at, 100ms);
    EXPECT_EQ(seen[1].name, "next");
    EXPECT_EQ(seen[1].at, 115ms);
    EXPECT_EQ(seen[2].name, "capture");
    EXPECT_EQ(seen[3].name, "next");
    EXPECT_EQ(seen[3].held, 285ms);
}

TEST(ButtonDebouncer, ALevelReadAfterLostEdgesEndsThePressWithoutAFalseLongPress) {
    // A bouncy press while the loop was busy: the kernel queued the first edges and dropped the
    // rest, the release among them. The line's level read after the queue was drained is up.
    FakeClock clock;
    EventLoop loop(clock);
    ButtonTiming timing;
    timing.debounce = 20ms;
    timing.longPress = 800ms;
    ButtonDebouncer d(loop, {"capture"}, timing);
    std::vector<ButtonAction> seen;
    d.setHandler([&](const ButtonEvent& e) { seen.push_back(e.action); });
    d.setInitial(0, false);
    const Instant t0 = clock.now();
    d.onLevel(0, true, t0);            // the queued edges: down ... (the up that followed was lost)
    d.onLevelRead(0, true, t0 + 5ms);  // read while still down: no new edge
    ASSERT_TRUE(runFakeTime(loop, clock, 100ms));
    ASSERT_EQ(seen, std::vector<ButtonAction>{ButtonAction::Press}) << "pressed at t0 + 20 ms";
    d.onLevelRead(0, false, clock.now());  // the level after the lost release
    ASSERT_TRUE(runFakeTime(loop, clock, 2s));
    EXPECT_EQ(seen, (std::vector<ButtonAction>{ButtonAction::Press, ButtonAction::Release}))
        << "released, and no long press 800 ms later";
    EXPECT_FALSE(d.pressed(0));
}

TEST(ButtonDebouncer, AnUnchangedLevelReadDoesNotDelayTheEdge) {
    FakeClock clock;
    EventLoop loop(clock);
    ButtonTiming timing;
    timing.debounce = 20ms;
    ButtonDebouncer d(loop, {"capture"}, timing);
    std::vector<Instant> at;
    d.setHandler([&](const ButtonEvent& e) { at.push_back(e.time); });
    d.setInitial(0, false);
    const Instant t0 = clock.now();
    d.onLevel(0, true, t0);
    d.onLevelRead(0, true, t0 + 15ms);  // the same level: not an edge
    ASSERT_TRUE(runFakeTime(loop, clock, 21ms));
    ASSERT_EQ(at.size(), 1u) << "settled 20 ms after the edge, not after the read";
    EXPECT_EQ(at[0], t0);
}

TEST(ButtonScriptParse, ErrorsNameTheLineAndTheProblem) {
    const std::vector<ButtonLine> lines = {{"capture", "17", true}};
    auto expectError = [&](const std::string& text, const std::string& part) {
        auto r = parseButtonScript(text, lines);
        ASSERT_FALSE(r) << text;
        EXPECT_EQ(r.error().code, Errc::ParseError);
        EXPECT_NE(r.error().message.find(part), std::string::npos) << r.error().message;
    };
    expectError("10 capture down\n5 capture up\n", "line 2");
    expectError("10 capture down\n5 capture up\n", "before");
    expectError("10 shutter down\n", "no button named 'shutter'");
    expectError("10 capture sideways\n", "level 'sideways'");
    expectError("\n\nabc capture down\n", "line 3");
    expectError("10 capture\n", "expected");
    expectError("10 capture down now\n", "unexpected 'now'");
    expectError("-4 capture down\n", "not a time");
    auto ok = parseButtonScript("# only a comment\n\n  5.5 capture down # trailing\n", lines);
    ASSERT_TRUE(ok) << ok.error().message;
    ASSERT_EQ(ok->size(), 1u);
    EXPECT_EQ((*ok)[0].at, 5500us);
    EXPECT_TRUE((*ok)[0].pressed);
}

TEST(ButtonsFactory, MissingGpioChipIsReportedAndTheKioskRunsOnNull) {
    EventLoop loop;
    ButtonsConfig config;
    config.gpio.chip = "/dev/gpiochip-that-does-not-exist";
    config.gpio.buttons = {{"capture", "17", true}};
    auto opened = openButtons(loop, config);
    ASSERT_TRUE(opened.device);
    EXPECT_EQ(opened.backend, "null");
    EXPECT_EQ(opened.device->backendName(), "null");
#if PUPPET_HAVE_GPIOD
    ASSERT_EQ(opened.failures.size(), 1u);
    EXPECT_NE(opened.failures[0].find("gpiod: GPIO chip '/dev/gpiochip-that-does-not-exist'"),
              std::string::npos)
        << opened.failures[0];
    // Looked for again (a USB GPIO adapter that enumerates late), under the configured names.
    auto* waiting = dynamic_cast<WaitingButtons*>(opened.device.get());
    ASSERT_NE(waiting, nullptr);
    EXPECT_FALSE(waiting->connected());
    EXPECT_EQ(opened.device->names(), std::vector<std::string>{"capture"});
#else
    EXPECT_TRUE(opened.device->names().empty());
#endif
}

// Buttons a test presses and unplugs.
class FakeButtons final : public Buttons {
public:
    explicit FakeButtons(std::vector<std::string> names) : names_(std::move(names)) {}
    std::string_view backendName() const override { return "fake"; }
    const std::vector<std::string>& names() const override { return names_; }
    bool pressed(std::size_t button) const override { return button == down_; }
    void press(std::size_t button, Instant t) {
        down_ = button;
        emit(ButtonEvent{button, names_[button], ButtonAction::Press, t, {}, false});
    }
    void unplug(Instant t) { report(DeviceEventKind::Error, "its GPIO line stopped", t); }

private:
    std::vector<std::string> names_;
    std::size_t down_ = 99;
};

TEST(WaitingButtons, FindsButtonsThatComeLateAndAgainAfterTheyGo) {
    FakeClock clock;
    EventLoop loop(clock);
    int opens = 0;
    bool available = false;
    FakeButtons* current = nullptr;
    auto open = [&](std::string& why) -> std::unique_ptr<Buttons> {
        ++opens;
        if (!available) {
            why = "no chip";
            return nullptr;
        }
        // The adapter came back with one line missing: "next" only.
        auto b = std::make_unique<FakeButtons>(std::vector<std::string>{"next"});
        current = b.get();
        return b;
    };
    WaitingButtons buttons(loop, open, {"play", "next", "turn"}, nullptr, "no chip at start");
    std::vector<DeviceEvent> status;
    std::vector<std::pair<std::size_t, std::string>> pressed;
    buttons.setStatusHandler([&](const DeviceEvent& e) { status.push_back(e); });
    buttons.setHandler(
        [&](const ButtonEvent& e) { pressed.emplace_back(e.button, std::string(e.name)); });
    ASSERT_TRUE(runFakeTime(loop, clock, 2500ms));
    EXPECT_EQ(opens, 2);
    EXPECT_FALSE(buttons.connected());
    available = true;
    ASSERT_TRUE(runFakeTime(loop, clock, 1s));
    ASSERT_TRUE(buttons.connected());
    EXPECT_EQ(buttons.backendName(), "fake");
    ASSERT_EQ(status.size(), 1u);
    EXPECT_EQ(status[0].kind, DeviceEventKind::Reconnected);
    // Its events carry the configured index and name.
    current->press(0, clock.now());
    ASSERT_EQ(pressed.size(), 1u);
    EXPECT_EQ(pressed[0], (std::pair<std::size_t, std::string>{1, "next"}));
    EXPECT_TRUE(buttons.pressed(1));
    EXPECT_FALSE(buttons.pressed(0));
    // Unplugged: let go (outside the inner buttons' own callback) and looked for again.
    available = false;
    current->unplug(clock.now());
    ASSERT_TRUE(runFakeTime(loop, clock, 10ms));
    EXPECT_FALSE(buttons.connected());
    EXPECT_EQ(status.back().kind, DeviceEventKind::Disconnected);
    const int before = opens;
    ASSERT_TRUE(runFakeTime(loop, clock, 3s));
    EXPECT_EQ(opens, before + 3);
    available = true;
    ASSERT_TRUE(runFakeTime(loop, clock, 1s));
    EXPECT_TRUE(buttons.connected());
    EXPECT_EQ(status.back().kind, DeviceEventKind::Reconnected);
}

TEST(ButtonsFactory, ForcedScriptFromAFile) {
    FakeClock clock;
    EventLoop loop(clock);
    const puppet::testing::ScratchDir scratch("puppet-buttons");
    const auto path = scratch / "script.txt";
    std::ofstream(path) << "10 play down\n60 play up\n";
    ButtonsConfig config;
    config.backend = "script";
    config.script.scriptPath = path.string();
    config.script.buttons = {{"play", "5", true}};
    auto opened = openButtons(loop, config);
    ASSERT_TRUE(opened.device);
    EXPECT_EQ(opened.backend, "script");
    int presses = 0;
    opened.device->setHandler(
        [&](const ButtonEvent& e) { presses += e.action == ButtonAction::Press; });
    ASSERT_TRUE(runFakeTime(loop, clock, 1s));
    EXPECT_EQ(presses, 1);

    config.script.scriptPath = "/nonexistent/script.txt";
    auto fallback = openButtons(loop, config);
    EXPECT_EQ(fallback.backend, "null");
    ASSERT_FALSE(fallback.failures.empty());
    EXPECT_NE(fallback.failures[0].find("cannot read the button script"), std::string::npos);
}

#if PUPPET_HAVE_GPIOD
TEST(GpioButtons, LineSpecIsAnOffsetOrAName) {
    EXPECT_EQ(parseLineOffset("17"), 17u);
    EXPECT_EQ(parseLineOffset("0"), 0u);
    EXPECT_FALSE(parseLineOffset("GPIO17"));
    EXPECT_FALSE(parseLineOffset("17a"));
    EXPECT_FALSE(parseLineOffset(""));
    EXPECT_FALSE(parseLineOffset("-1"));
}

TEST(GpioButtons, NoConfiguredButtonsIsAnError) {
    EventLoop loop;
    GpioButtonsConfig config;
    try {
        GpiodButtons b(loop, config);
        FAIL() << "expected an exception";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("no buttons are configured"), std::string::npos);
    }
}
#endif

}  // namespace
}  // namespace puppet::drivers
