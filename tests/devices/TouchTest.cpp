#include <chrono>
#include <cmath>
#include <string>
#include <unistd.h>
#include <vector>

#include <gtest/gtest.h>

#include <puppet/display/Rotation.hpp>
#include <puppet/drivers/EvdevTouch.hpp>
#include <puppet/drivers/FakeTouchDevice.hpp>
#include <puppet/drivers/MultiTouch.hpp>
#include <puppet/drivers/Touch.hpp>
#include <puppet/drivers/TouchCalibration.hpp>
#include <puppet/testing/TestData.hpp>

namespace puppet::drivers {
namespace {

using namespace std::chrono_literals;

TouchRecording recording(const std::string& name) {
    auto r = loadEvemuRecording(testing::sourceDir() / "tests/devices/touch" / name);
    EXPECT_TRUE(r) << (r ? "" : r.error().message);
    return r ? *r : TouchRecording{};
}

// "down 311 400 240" lines for every change the state machine reports.
std::vector<std::string> feedAll(MtStateMachine& mt, const std::vector<input_event>& events,
                                 MtStateQuery* query = nullptr) {
    std::vector<std::string> out;
    for (const auto& ev : events) {
        if (mt.feed(ev, query)) {
            for (const auto& c : mt.changes()) {
                out.push_back(std::string(name(c.phase)) + " s" + std::to_string(c.slot) + " id" +
                              std::to_string(c.trackingId) + " " + std::to_string(c.x) + "," +
                              std::to_string(c.y));
            }
        }
    }
    return out;
}

TEST(TouchRecordingFile, DescribesTheDeviceThroughLibevdev) {
    const auto rec = recording("tap.evemu");
    EXPECT_EQ(rec.caps.name, "FT5406 memory based driver");
    EXPECT_TRUE(rec.caps.multitouch);
    EXPECT_TRUE(rec.caps.direct);
    EXPECT_EQ(rec.caps.slots, 10);
    EXPECT_EQ(rec.caps.x.maximum, 799);
    EXPECT_EQ(rec.caps.y.maximum, 479);
    EXPECT_EQ(rec.events.size(), 15u);
    EXPECT_EQ(eventTime(rec.events.front()), Instant{} + 4512s);
    const auto single = recording("single-touch.evemu");
    EXPECT_FALSE(single.caps.multitouch);
    EXPECT_TRUE(single.caps.direct);  // a resistive panel is still a touchscreen
    EXPECT_EQ(single.caps.x.maximum, 4095);
}

TEST(TouchRecordingFile, ParseErrorsNameTheLine) {
    auto bad = parseEvemuRecording("N: x\nA: 35 0 799 0 0 0\nE: 1.5 0003 0035\n");
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.error().message.find("line 3"), std::string::npos) << bad.error().message;
    auto stamp = parseEvemuRecording("A: 35 0 799 0 0 0\nA: 36 0 9 0 0 0\nE: 1,5 0003 0035 1\n");
    ASSERT_FALSE(stamp);
    EXPECT_NE(stamp.error().message.find("bad timestamp"), std::string::npos);
    auto none = parseEvemuRecording("N: x\nA: 35 0 799 0 0 0\n");
    ASSERT_FALSE(none);
    EXPECT_NE(none.error().message.find("no events"), std::string::npos);
    auto noAxes = parseEvemuRecording("E: 0.000001 0000 0000 0000\n");
    ASSERT_FALSE(noAxes);
    EXPECT_NE(noAxes.error().message.find("no touch position axes"), std::string::npos);
}

TEST(TouchProtocolB, RecordedTapIsDownMovesUp) {
    const auto rec = recording("tap.evemu");
    MtStateMachine mt(rec.caps);
    const std::vector<std::string> expected = {"down s0 id311 400,240", "move s0 id311 401,240",
                                               "move s0 id311 401,241", "move s0 id311 400,241",
                                               "up s0 id311 400,241"};
    EXPECT_EQ(feedAll(mt, rec.events), expected);
    EXPECT_EQ(mt.activeContacts(), 0);
    EXPECT_EQ(mt.stats().frames, 5u);
}

TEST(TouchProtocolB, RecordedTwoFingersWithATrackingIdChangeInOneFrame) {
    const auto rec = recording("two-fingers.evemu");
    MtStateMachine mt(rec.caps);
    const std::vector<std::string> expected = {
        "down s0 id400 200,200", "down s1 id401 600,300", "move s0 id400 210,200",
        "move s1 id401 590,290", "up s0 id400 210,200",
        // slot 1 got a new tracking id without a -1 in between: the old contact ends first
        "up s1 id401 590,290", "down s1 id402 700,100", "up s1 id402 700,100"};
    EXPECT_EQ(feedAll(mt, rec.events), expected);
}

class ScriptedQuery final : public MtStateQuery {
public:
    MtSnapshot state;
    int calls = 0;
    bool query(MtSnapshot& out) override {
        ++calls;
        out.currentSlot = state.currentSlot;
        for (std::size_t i = 0; i < out.slots.size() && i < state.slots.size(); ++i) {
            out.slots[i] = state.slots[i];
        }
        return true;
    }
};

TEST(TouchProtocolB, SynDroppedDiscardsToTheReportThenResyncsFromTheDevice) {
    const auto rec = recording("overrun.evemu");
    MtStateMachine mt(rec.caps);
    ScriptedQuery query;
    query.state.slots.resize(10);
    // What the kernel holds when the driver asks: the first finger lifted, another one down.
    query.state.slots[1] = {777, 640, 410};
    query.state.currentSlot = 1;
    const auto changes = feedAll(mt, rec.events, &query);
    const std::vector<std::string> expected = {
        "down s0 id500 100,100", "move s0 id500 120,100",
        // the frame after SYN_DROPPED (x 650, y 420) is discarded, then the device is asked
        "up s0 id500 120,100", "down s1 id777 640,410",
        // the stream goes on in slot 1 (the current slot after the resync)
        "move s1 id777 660,410", "up s1 id777 660,410"};
    EXPECT_EQ(changes, expected);
    EXPECT_EQ(query.calls, 1);
    EXPECT_EQ(mt.stats().dropped, 1u);
    EXPECT_EQ(mt.stats().resyncs, 1u);
    EXPECT_EQ(mt.stats().discarded, 2u);
}

TEST(TouchProtocolB, SynDroppedWithoutQueryCancelsAndIgnoresTheStaleSlot) {
    const auto rec = recording("overrun.evemu");
    MtStateMachine mt(rec.caps);
    const std::vector<std::string> expected = {"down s0 id500 100,100", "move s0 id500 120,100",
                                               "cancel s0 id500 120,100"};
    // The finger still down keeps moving, but without a tracking id it is not reported.
    EXPECT_EQ(feedAll(mt, rec.events, nullptr), expected);
    EXPECT_EQ(mt.activeContacts(), 0);
}

TEST(TouchProtocolB, SlotsBeyondTheDeviceAreIgnored) {
    TouchCaps caps = fakeTouchCaps();
    caps.slots = 2;
    MtStateMachine mt(caps);
    const Instant t = Instant{} + 10s;
    const std::vector<input_event> events = {
        makeEvent(t, EV_ABS, ABS_MT_SLOT, 5),         makeEvent(t, EV_ABS, ABS_MT_TRACKING_ID, 9),
        makeEvent(t, EV_ABS, ABS_MT_POSITION_X, 1),   makeEvent(t, EV_ABS, ABS_MT_SLOT, 1),
        makeEvent(t, EV_ABS, ABS_MT_TRACKING_ID, 10), makeEvent(t, EV_ABS, ABS_MT_POSITION_X, 7),
        makeEvent(t, EV_ABS, ABS_MT_POSITION_Y, 8),   makeEvent(t, EV_SYN, SYN_REPORT, 0)};
    EXPECT_EQ(feedAll(mt, events), std::vector<std::string>{"down s1 id10 7,8"});
    EXPECT_EQ(mt.stats().outOfRange, 3u);
}

TEST(TouchProtocolB, SingleTouchDeviceReadsAsSlotZero) {
    const auto rec = recording("single-touch.evemu");
    MtStateMachine mt(rec.caps);
    const auto changes = feedAll(mt, rec.events);
    ASSERT_EQ(changes.size(), 7u);
    EXPECT_EQ(changes.front(), "down s0 id1 2048,1024");
    EXPECT_EQ(changes[5], "move s0 id1 3048,1024");
    EXPECT_EQ(changes.back(), "up s0 id1 3048,1024");
}

TouchCaps panel() {
    return fakeTouchCaps();
}  // 0..799 x 0..479

TEST(TouchCalibrationTransform, IdentityMapsThePanelOntoTheDisplay) {
    TouchCalibration cal;
    cal.displayWidth = 1600;
    cal.displayHeight = 960;
    auto t = TouchTransform::make(panel(), cal);
    ASSERT_TRUE(t);
    float x = 0, y = 0;
    t->apply(0, 0, x, y);
    EXPECT_FLOAT_EQ(x, 0);
    EXPECT_FLOAT_EQ(y, 0);
    t->apply(400, 240, x, y);
    EXPECT_NEAR(x, 1600.0 * 400 / 799, 1e-3);
    EXPECT_NEAR(y, 960.0 * 240 / 479, 1e-3);
    t->apply(799, 479, x, y);
    EXPECT_LT(x, 1600.0f);
    EXPECT_GT(x, 1599.0f);
    t->apply(5000, -20, x, y);  // out of range: clamped onto the screen
    EXPECT_LT(x, 1600.0f);
    EXPECT_FLOAT_EQ(y, 0);
}

TEST(TouchCalibrationTransform, ATouchLandsOnThePictureShownUnderTheFinger) {
    // The finger is on a panel pixel; the picture there is the logical pixel the display maps to
    // it (display::toPhysical, the same map the renderer's clip transform makes). Touch must
    // report that logical pixel at every rotation.
    const display::Size physical{800, 480};
    for (int rotation : {0, 90, 180, 270}) {
        const auto r = display::parseRotation(rotation);
        ASSERT_TRUE(r);
        const display::Size logical = display::logicalSize(physical, *r);
        TouchCalibration cal;
        cal.rotation = rotation;
        cal.displayWidth = logical.width;
        cal.displayHeight = logical.height;
        auto t = TouchTransform::make(panel(), cal);
        ASSERT_TRUE(t);
        // A logical button's centre, and where on the panel it is drawn.
        for (const glm::dvec2 button : {glm::dvec2(60, 90), glm::dvec2(300.5, 20.5),
                                        glm::dvec2(logical.width - 30.0, logical.height - 70.0)}) {
            const glm::dvec2 shown = display::toPhysical(button, physical, *r);
            // The raw reading of a finger there (panel(): 0..799 by 0..479 over the panel).
            const int rawX = static_cast<int>(std::lround(shown.x / 800.0 * 799.0));
            const int rawY = static_cast<int>(std::lround(shown.y / 480.0 * 479.0));
            float x = 0, y = 0;
            t->apply(rawX, rawY, x, y);
            EXPECT_NEAR(x, button.x, 1.5) << rotation << " degrees, button " << button.x << ","
                                          << button.y;
            EXPECT_NEAR(y, button.y, 1.5) << rotation << " degrees, button " << button.x << ","
                                          << button.y;
        }
    }
}

TEST(TouchCalibrationTransform, AffineMatrixIsSolvedFromPointsAndApplied) {
    // A panel glued with its axes swapped and a 5 % offset: target = (v + 0.05, u).
    const std::array<double, 6> truth = {0, 1, 0.05, 1, 0, 0};
    std::vector<CalibrationPoint> points;
    for (const auto& [u, v] : {std::pair{0.1, 0.1}, {0.9, 0.1}, {0.9, 0.9}, {0.1, 0.9}}) {
        points.push_back(
            {u, v, truth[0] * u + truth[1] * v + truth[2], truth[3] * u + truth[4] * v + truth[5]});
    }
    auto m = solveCalibration(points);
    ASSERT_TRUE(m) << m.error().message;
    for (std::size_t i = 0; i < 6; ++i) {
        EXPECT_NEAR((*m)[i], truth[i], 1e-9) << i;
    }
    TouchCalibration cal;
    cal.matrix = *m;
    auto t = TouchTransform::make(panel(), cal);
    ASSERT_TRUE(t);
    float x = 0, y = 0;
    t->apply(0, 240, x, y);  // u = 0, v ~ 0.5 -> (0.55, 0)
    EXPECT_NEAR(x, 0.551 * 800, 1.0);
    EXPECT_NEAR(y, 0, 0.01);
    const std::vector<CalibrationPoint> line = {{0, 0, 0, 0}, {0.5, 0.5, 0, 0}, {1, 1, 0, 0}};
    EXPECT_FALSE(solveCalibration(line));
    EXPECT_FALSE(solveCalibration(std::span(points).first(2)));
}

TEST(TouchCalibrationTransform, InvalidSettingsAreRefusedWithTheReason) {
    TouchCalibration cal;
    cal.rotation = 45;
    auto r = TouchTransform::make(panel(), cal);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("rotation 45"), std::string::npos);
    cal.rotation = 0;
    cal.matrix = {1, 0, 0, 2, 0, 0};
    EXPECT_NE(TouchTransform::make(panel(), cal).error().message.find("singular"),
              std::string::npos);
    cal.matrix = {1, 0, 0, 0, 1, 0};
    cal.displayWidth = 0;
    EXPECT_FALSE(TouchTransform::make(panel(), cal));
    cal.displayWidth = 800;
    TouchCaps flat = panel();
    flat.x.maximum = flat.x.minimum;
    EXPECT_NE(TouchTransform::make(flat, cal).error().message.find("empty range"),
              std::string::npos);
}

// The real reader on the real loop, fed through a pipe by the fake device.
class EvdevTouch : public ::testing::Test {
protected:
    void SetUp() override { open(); }
    void open(TouchConfig config = {}) {
        config.calibration.displayWidth = 800;
        config.calibration.displayHeight = 480;
        config.evdev.reconnectInterval = 500ms;
        screen_ = std::make_unique<EvdevTouchscreen>(loop_, device_.opener(), config);
        screen_->setGestureHandler([this](const Gesture& g) { gestures_.push_back(g); });
        screen_->setStatusHandler([this](const DeviceEvent& e) { status_.push_back(e); });
        screen_->setContactHandler([this](std::span<const TouchContact> c) {
            contacts_.insert(contacts_.end(), c.begin(), c.end());
        });
    }
    void run(Duration d) { ASSERT_TRUE(runFakeTime(loop_, clock_, d)); }
    void replay(const std::string& file) {
        TouchReplay r(loop_, device_, recording(file));
        run(3s);
        EXPECT_TRUE(r.finished());
    }
    std::vector<GestureKind> kinds() const {
        std::vector<GestureKind> k;
        for (const auto& g : gestures_) {
            k.push_back(g.kind);
        }
        return k;
    }
    FakeClock clock_;
    EventLoop loop_{clock_};
    FakeTouchDevice device_{clock_};
    std::unique_ptr<EvdevTouchscreen> screen_;
    std::vector<Gesture> gestures_;
    std::vector<DeviceEvent> status_;
    std::vector<TouchContact> contacts_;
};

TEST(WaitingTouchscreen, APanelFoundAfterTheStartTakesOverWithItsGestures) {
    FakeClock clock;
    EventLoop loop(clock);
    FakeTouchDevice device(clock);
    device.unplug();  // not there at boot
    TouchConfig config;
    config.calibration.displayWidth = 800;
    config.calibration.displayHeight = 480;
    int looks = 0;
    WaitingTouchscreen screen(
        loop,
        [&](std::string& why) -> std::unique_ptr<Touchscreen> {
            ++looks;
            if (!device.plugged()) {
                why = "no touchscreen under /dev/input";
                return nullptr;
            }
            return std::make_unique<EvdevTouchscreen>(loop, device.opener(), config);
        },
        500ms);
    std::vector<Gesture> gestures;
    std::vector<DeviceEvent> status;
    screen.setGestureHandler([&](const Gesture& g) { gestures.push_back(g); });
    screen.setStatusHandler([&](const DeviceEvent& e) { status.push_back(e); });
    EXPECT_FALSE(screen.connected());
    EXPECT_EQ(screen.backendName(), "null");
    ASSERT_TRUE(runFakeTime(loop, clock, 1200ms));
    EXPECT_EQ(looks, 2);
    EXPECT_TRUE(status.empty()) << "finding nothing is not news";
    device.plug();
    ASSERT_TRUE(runFakeTime(loop, clock, 400ms));
    EXPECT_EQ(looks, 3);
    EXPECT_TRUE(screen.connected());
    EXPECT_EQ(screen.backendName(), "evdev");
    ASSERT_EQ(status.size(), 1u);
    EXPECT_EQ(status[0].kind, DeviceEventKind::Reconnected);
    device.down(0, 400, 240);
    device.frame();
    ASSERT_TRUE(runFakeTime(loop, clock, 50ms));
    device.up(0);
    device.frame();
    ASSERT_TRUE(runFakeTime(loop, clock, 500ms));
    ASSERT_FALSE(gestures.empty()) << "its gestures come through";
    EXPECT_EQ(gestures.back().kind, GestureKind::Tap);
    ASSERT_TRUE(runFakeTime(loop, clock, 3s));
    EXPECT_EQ(looks, 3) << "no more looking once found";
}

TEST_F(EvdevTouch, FakeDeviceIsDescribedByLibevdev) {
    EXPECT_EQ(screen_->caps().name, "Fake FT5406 touchscreen");
    EXPECT_EQ(screen_->caps().slots, 10);
    EXPECT_TRUE(screen_->caps().multitouch);
    EXPECT_TRUE(screen_->connected());
    EXPECT_EQ(screen_->backendName(), "evdev");
}

TEST_F(EvdevTouch, RecordedTapGivesOneTap) {
    replay("tap.evemu");
    ASSERT_EQ(kinds(), std::vector<GestureKind>{GestureKind::Tap});
    EXPECT_NEAR(gestures_[0].x, 400.5, 1.0);
    EXPECT_NEAR(gestures_[0].y, 240.5, 1.0);
    EXPECT_EQ(gestures_[0].duration, 110ms);
    EXPECT_EQ(contacts_.size(), 5u);
}

TEST_F(EvdevTouch, RecordedDragGivesStartMovesAndEnd) {
    replay("drag.evemu");
    ASSERT_GE(gestures_.size(), 3u);
    EXPECT_EQ(gestures_.front().kind, GestureKind::DragStart);
    EXPECT_EQ(gestures_.back().kind, GestureKind::DragEnd);
    for (std::size_t i = 1; i + 1 < gestures_.size(); ++i) {
        EXPECT_EQ(gestures_[i].kind, GestureKind::DragMove);
    }
    // The drag starts once the finger has left the 16 px slop: the first step is 22 px away.
    EXPECT_NEAR(gestures_.front().startX, 100.1, 0.5);
    EXPECT_NEAR(gestures_.front().x, 120.2, 0.5);
    EXPECT_NEAR(gestures_.back().x, 500.6, 0.5);
    EXPECT_NEAR(gestures_.back().y, 300.6, 0.5);
    EXPECT_EQ(gestures_.back().duration, 21 * 16ms);
}

TEST_F(EvdevTouch, RecordedLongPressFiresAtTheThresholdDespiteJitter) {
    const Instant start = clock_.now();
    replay("longpress.evemu");
    ASSERT_EQ(kinds(), std::vector<GestureKind>{GestureKind::LongPress});
    EXPECT_EQ(gestures_[0].time - start, 650ms);
    EXPECT_EQ(gestures_[0].duration, 650ms);
}

TEST_F(EvdevTouch, SecondFingerDoesNotDisturbTheFirstFingersTap) {
    device_.down(0, 300, 300);
    device_.frame();
    run(30ms);
    device_.down(1, 700, 100);  // a second finger lands and drags far
    device_.frame();
    run(20ms);
    device_.move(1, 100, 400);
    device_.frame();
    run(20ms);
    device_.up(0);
    device_.frame();
    run(20ms);
    device_.up(1);
    device_.frame();
    run(20ms);
    ASSERT_EQ(kinds(), std::vector<GestureKind>{GestureKind::Tap});
    EXPECT_NEAR(gestures_[0].x, 300.4, 0.5);
}

TEST_F(EvdevTouch, OverrunIsResynchronisedFromTheDevice) {
    device_.down(0, 100, 100);
    device_.frame();
    run(16ms);
    device_.loseRecords();  // the reader fell behind: these never arrive
    device_.move(0, 150, 100);
    device_.frame();
    device_.up(0);
    device_.frame();
    device_.down(1, 600, 400);
    device_.frame();
    device_.overrun();          // SYN_DROPPED in their place
    device_.move(1, 610, 400);  // part of the frame the reader must discard
    device_.frame();
    run(16ms);
    ASSERT_EQ(screen_->protocolStats().dropped, 1u);
    ASSERT_EQ(screen_->protocolStats().resyncs, 1u);
    ASSERT_GE(contacts_.size(), 3u);
    EXPECT_EQ(contacts_[1].phase, ContactPhase::Up);
    EXPECT_EQ(contacts_[1].slot, 0);
    EXPECT_EQ(contacts_[2].phase, ContactPhase::Down);
    EXPECT_EQ(contacts_[2].slot, 1);
    EXPECT_NEAR(contacts_[2].x, 610.8, 0.5);  // the kernel's position at resync time
    ASSERT_EQ(status_.size(), 1u);
    EXPECT_EQ(status_[0].kind, DeviceEventKind::Dropped);
    // The contact continues normally afterwards.
    device_.move(1, 620, 400);
    device_.frame();
    run(16ms);
    EXPECT_EQ(contacts_.back().phase, ContactPhase::Move);
    EXPECT_EQ(contacts_.back().slot, 1);
}

TEST_F(EvdevTouch, OverrunWithoutAnswerCancelsTheDrag) {
    device_.setQueryable(false);
    device_.down(0, 100, 100);
    device_.frame();
    run(16ms);
    device_.move(0, 200, 100);
    device_.frame();
    run(16ms);
    ASSERT_EQ(kinds(), std::vector<GestureKind>{GestureKind::DragStart});
    device_.loseRecords();
    device_.move(0, 250, 100);
    device_.frame();
    device_.overrun();
    device_.frame();
    run(16ms);
    EXPECT_EQ(kinds(), (std::vector<GestureKind>{GestureKind::DragStart, GestureKind::Cancel}));
    // The still-down finger is ignored until it lifts; the next touch is a new gesture.
    device_.move(0, 260, 100);
    device_.frame();
    device_.up(0);
    device_.frame();
    run(16ms);
    device_.down(0, 400, 400);
    device_.frame();
    run(50ms);
    device_.up(0);
    device_.frame();
    run(16ms);
    EXPECT_EQ(kinds(), (std::vector<GestureKind>{GestureKind::DragStart, GestureKind::Cancel,
                                                 GestureKind::Tap}));
}

TEST_F(EvdevTouch, DeviceThatDisappearsAndComesBack) {
    device_.down(0, 100, 100);
    device_.frame();
    run(16ms);
    device_.move(0, 300, 100);
    device_.frame();
    run(16ms);
    device_.unplug();  // USB cable pulled mid-drag
    run(16ms);
    EXPECT_FALSE(screen_->connected());
    EXPECT_EQ(kinds(), (std::vector<GestureKind>{GestureKind::DragStart, GestureKind::Cancel}));
    ASSERT_EQ(status_.size(), 1u);
    EXPECT_EQ(status_[0].kind, DeviceEventKind::Disconnected);
    EXPECT_NE(status_[0].message.find("retrying every 500 ms"), std::string::npos)
        << status_[0].message;
    run(2s);  // retries fail while unplugged
    EXPECT_EQ(device_.opens(), 1);
    device_.plug();
    run(600ms);
    EXPECT_TRUE(screen_->connected());
    EXPECT_EQ(device_.opens(), 2);
    EXPECT_EQ(screen_->reconnects(), 1u);
    ASSERT_EQ(status_.size(), 2u);
    EXPECT_EQ(status_[1].kind, DeviceEventKind::Reconnected);
    device_.down(0, 50, 60);
    device_.frame();
    run(40ms);
    device_.up(0);
    device_.frame();
    run(16ms);
    EXPECT_EQ(gestures_.back().kind, GestureKind::Tap);
}

TEST_F(EvdevTouch, RecordsSplitAcrossReadsAreReassembled) {
    Pipe p = makePipe();
    class PipeOpener final : public TouchDeviceOpener {
    public:
        explicit PipeOpener(UniqueFd fd) : fd_(std::move(fd)) {}
        Result<OpenedTouchDevice> open() override {
            if (!fd_) {
                return fail(Errc::NotFound, "used");
            }
            OpenedTouchDevice d;
            d.fd = std::move(fd_);
            d.caps = fakeTouchCaps();
            d.path = "pipe";
            return d;
        }
        std::string describe() const override { return "pipe"; }
        UniqueFd fd_;
    };
    TouchConfig config;
    EvdevTouchscreen screen(loop_, std::make_unique<PipeOpener>(std::move(p.read)), config);
    std::vector<TouchContact> seen;
    screen.setContactHandler(
        [&](std::span<const TouchContact> c) { seen.insert(seen.end(), c.begin(), c.end()); });
    const Instant t = clock_.now();
    const input_event evs[] = {
        makeEvent(t, EV_ABS, ABS_MT_TRACKING_ID, 3), makeEvent(t, EV_ABS, ABS_MT_POSITION_X, 400),
        makeEvent(t, EV_ABS, ABS_MT_POSITION_Y, 240), makeEvent(t, EV_SYN, SYN_REPORT, 0)};
    const auto* bytes = reinterpret_cast<const char*>(evs);
    const std::size_t half = sizeof evs / 2 + 5;  // in the middle of a record
    ASSERT_EQ(::write(p.write.get(), bytes, half), static_cast<ssize_t>(half));
    run(1ms);
    EXPECT_TRUE(seen.empty());
    ASSERT_EQ(::write(p.write.get(), bytes + half, sizeof evs - half),
              static_cast<ssize_t>(sizeof evs - half));
    run(1ms);
    ASSERT_EQ(seen.size(), 1u);
    EXPECT_EQ(seen[0].phase, ContactPhase::Down);
    EXPECT_NEAR(seen[0].x, 400.5, 0.5);
}

TEST_F(EvdevTouch, RotatedDisplayGetsRotatedContacts) {
    screen_.reset();
    TouchConfig config;
    config.calibration.rotation = 90;
    open(config);  // open() keeps the rotation but sets 800x480; swap for portrait:
    screen_.reset();
    config.calibration.displayWidth = 480;
    config.calibration.displayHeight = 800;
    screen_ = std::make_unique<EvdevTouchscreen>(loop_, device_.opener(), config);
    std::vector<TouchContact> seen;
    screen_->setContactHandler(
        [&](std::span<const TouchContact> c) { seen.insert(seen.end(), c.begin(), c.end()); });
    device_.down(0, 0, 0);
    device_.frame();
    run(1ms);
    ASSERT_EQ(seen.size(), 1u);
    // The picture turned clockwise shows its bottom-left corner at the panel's top-left.
    EXPECT_NEAR(seen[0].x, 0, 0.01);
    EXPECT_NEAR(seen[0].y, 800, 0.01);
}

TEST(TouchFactory, MissingDeviceFallsBackToNull) {
    EventLoop loop;
    TouchConfig config;
    config.evdev.device = "/dev/input/event-that-does-not-exist";
    auto opened = openTouchscreen(loop, config);
    ASSERT_TRUE(opened.device);
    EXPECT_EQ(opened.backend, "null");
    EXPECT_FALSE(opened.device->connected());
#if PUPPET_HAVE_EVDEV
    ASSERT_EQ(opened.failures.size(), 1u);
    EXPECT_NE(opened.failures[0].find("No such file or directory"), std::string::npos)
        << opened.failures[0];
#endif
}

}  // namespace
}  // namespace puppet::drivers
