#include <atomic>
#include <chrono>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

#include <gtest/gtest.h>

#include <puppet/drivers/Device.hpp>
#include <puppet/drivers/EventFd.hpp>
#include <puppet/drivers/EventLoop.hpp>
#include <puppet/drivers/TimerFd.hpp>

namespace puppet::drivers {
namespace {

using namespace std::chrono_literals;

void writeByte(int fd) {
    const char c = 'x';
    ASSERT_EQ(::write(fd, &c, 1), 1);
}

TEST(EventLoop, ReadablePipeWakesItsWatchOnly) {
    FakeClock clock;
    EventLoop loop(clock);
    Pipe a = makePipe();
    Pipe b = makePipe();
    int aCalls = 0;
    int bCalls = 0;
    short aEvents = 0;
    FdWatch wa(loop, a.read.get(), POLLIN, [&](short ev) {
        ++aCalls;
        aEvents = ev;
        char c;
        ASSERT_EQ(::read(a.read.get(), &c, 1), 1);
    });
    FdWatch wb(loop, b.read.get(), POLLIN, [&](short) { ++bCalls; });
    auto idle = loop.runOnce(0ns);
    ASSERT_TRUE(idle);
    EXPECT_EQ(*idle, 0u);
    writeByte(a.write.get());
    auto r = loop.runOnce(1s);
    ASSERT_TRUE(r);
    EXPECT_EQ(*r, 1u);
    EXPECT_EQ(aCalls, 1);
    EXPECT_EQ(bCalls, 0);
    EXPECT_TRUE(aEvents & POLLIN);
}

TEST(EventLoop, ClosedWriterReportsHangUp) {
    EventLoop loop;
    Pipe p = makePipe();
    short seen = 0;
    std::optional<FdWatch> w;
    w.emplace(loop, p.read.get(), POLLIN, [&](short ev) {
        seen = ev;
        w.reset();  // a device tearing itself down from its own callback
    });
    p.write.reset();
    ASSERT_TRUE(loop.runOnce(1s));
    EXPECT_TRUE(seen & POLLHUP);
    EXPECT_EQ(loop.watchCount(), 0u);
}

TEST(EventLoop, WatchRemovedByAnEarlierCallbackIsNotCalled) {
    EventLoop loop;
    Pipe a = makePipe();
    Pipe b = makePipe();
    int bCalls = 0;
    std::unique_ptr<FdWatch> wb;
    FdWatch wa(loop, a.read.get(), POLLIN, [&](short) { wb.reset(); });  // dispatched first
    wb = std::make_unique<FdWatch>(loop, b.read.get(), POLLIN, [&](short) { ++bCalls; });
    writeByte(a.write.get());
    writeByte(b.write.get());
    ASSERT_TRUE(loop.runOnce(1s));
    EXPECT_EQ(bCalls, 0);
}

TEST(EventLoop, PausedWatchIsNotReported) {
    EventLoop loop;
    Pipe a = makePipe();
    int calls = 0;
    FdWatch w(loop, a.read.get(), POLLIN, [&](short) { ++calls; });
    w.setEvents(0);
    writeByte(a.write.get());
    ASSERT_TRUE(loop.runOnce(0ns));
    EXPECT_EQ(calls, 0);
    w.setEvents(POLLIN);
    ASSERT_TRUE(loop.runOnce(0ns));
    EXPECT_EQ(calls, 1);
}

TEST(EventLoop, ClosedFdIsReportedInvalidAndPaused) {
    EventLoop loop;
    Pipe a = makePipe();
    const int fd = a.read.get();
    int calls = 0;
    FdWatch w(loop, fd, POLLIN, [&](short ev) {
        ++calls;
        EXPECT_TRUE(ev & POLLNVAL);
    });
    a.read.reset();  // bug under test: closed before its watch
    ASSERT_TRUE(loop.runOnce(0ns));
    ASSERT_TRUE(loop.runOnce(0ns));
    EXPECT_EQ(calls, 1);
    EXPECT_EQ(loop.stats().invalidFds, 1u);
    EXPECT_EQ(w.events(), 0);
}

TEST(EventLoop, TimersFireAtTheirDeadlineInOrder) {
    FakeClock clock;
    EventLoop loop(clock);
    std::vector<std::string> fired;
    Timer late(loop, [&] { fired.push_back("late"); });
    Timer early(loop, [&] { fired.push_back("early"); });
    Timer cancelled(loop, [&] { fired.push_back("cancelled"); });
    late.start(30ms);
    early.start(10ms);
    cancelled.start(20ms);
    cancelled.stop();
    EXPECT_EQ(loop.nextDeadline(), clock.now() + 10ms);
    clock.advance(9ms);
    ASSERT_TRUE(loop.runOnce(0ns));
    EXPECT_TRUE(fired.empty());
    clock.advance(1ms);
    ASSERT_TRUE(loop.runOnce(0ns));
    ASSERT_EQ(fired, std::vector<std::string>{"early"});
    EXPECT_FALSE(early.active());
    clock.advance(100ms);
    ASSERT_TRUE(loop.runOnce(0ns));
    EXPECT_EQ(fired, (std::vector<std::string>{"early", "late"}));
    EXPECT_FALSE(loop.nextDeadline());
}

TEST(EventLoop, TimerRearmedAtNowWaitsForTheNextRound) {
    FakeClock clock;
    EventLoop loop(clock);
    int calls = 0;
    std::optional<Timer> t;
    t.emplace(loop, [&] {
        ++calls;
        t->start(0ns);
    });
    t->start(0ns);
    ASSERT_TRUE(loop.runOnce(0ns));
    EXPECT_EQ(calls, 1);
    ASSERT_TRUE(loop.runOnce(0ns));
    EXPECT_EQ(calls, 2);
    t->stop();
}

TEST(EventLoop, DestroyedTimerNeverFires) {
    FakeClock clock;
    EventLoop loop(clock);
    int calls = 0;
    {
        Timer t(loop, [&] { ++calls; });
        t.start(1ms);
    }
    clock.advance(1s);
    ASSERT_TRUE(loop.runOnce(0ns));
    EXPECT_EQ(calls, 0);
    EXPECT_FALSE(loop.nextDeadline());
}

TEST(EventLoop, FakeTimeStepsThroughEveryDeadline) {
    FakeClock clock;
    EventLoop loop(clock);
    const Instant start = clock.now();
    std::vector<Duration> at;
    std::optional<Timer> tick;
    tick.emplace(loop, [&] {
        at.push_back(clock.now() - start);
        if (at.size() < 5) {
            tick->start(100ms);
        }
    });
    tick->start(100ms);
    ASSERT_TRUE(runFakeTime(loop, clock, 1s));
    ASSERT_EQ(at.size(), 5u);
    for (std::size_t i = 0; i < at.size(); ++i) {
        EXPECT_EQ(at[i], 100ms * static_cast<int>(i + 1));
    }
    EXPECT_EQ(clock.now() - start, 1s);
}

TEST(EventLoop, RealTimerWaitsOnTheMonotonicClock) {
    EventLoop loop;
    bool fired = false;
    Timer t(loop, [&] { fired = true; });
    const Instant start = loop.now();
    t.start(5ms);
    while (!fired) {
        ASSERT_TRUE(loop.runOnce(1s));
    }
    EXPECT_GE(loop.now() - start, 5ms);
}

TEST(EventLoop, PostFromAnotherThreadRunsOnTheLoopThread) {
    EventLoop loop;
    std::atomic<int> value{0};
    std::thread::id ranOn;
    std::thread worker([&] {
        loop.post([&] {
            value = 42;
            ranOn = std::this_thread::get_id();
            loop.stop();
        });
    });
    auto rounds = loop.run();
    worker.join();
    ASSERT_TRUE(rounds);
    EXPECT_EQ(value.load(), 42);
    EXPECT_EQ(ranOn, std::this_thread::get_id());
    EXPECT_EQ(loop.stats().postedTasks, 1u);
    EXPECT_FALSE(loop.stopRequested());  // run() clears it so the loop can run again
}

TEST(EventLoop, StopFromAnotherThreadEndsRun) {
    EventLoop loop;
    std::thread stopper([&] {
        std::this_thread::sleep_for(2ms);
        loop.stop();
    });
    auto rounds = loop.run();
    stopper.join();
    ASSERT_TRUE(rounds);
    EXPECT_GE(*rounds, 1u);
}

TEST(EventLoop, EventFdWakesAndCounts) {
    EventLoop loop;
    EventFd ev;
    std::uint64_t got = 0;
    FdWatch w(loop, ev.fd(), POLLIN, [&](short) { got = ev.drain(); });
    ev.signal();
    ev.signal(2);
    ASSERT_TRUE(loop.runOnce(1s));
    EXPECT_EQ(got, 3u);
    EXPECT_EQ(ev.drain(), 0u);
}

TEST(EventLoop, TimerFdExpiresThroughTheLoop) {
    EventLoop loop;
    TimerFd tfd;
    std::uint64_t expirations = 0;
    FdWatch w(loop, tfd.fd(), POLLIN, [&](short) { expirations += tfd.expirations(); });
    tfd.arm(1ms, 1ms);
    while (expirations < 3) {
        ASSERT_TRUE(loop.runOnce(1s));
    }
    tfd.disarm();
    EXPECT_GE(expirations, 3u);
}

TEST(Clock, PlausibleTimestampRejectsAnotherClockBase) {
    const Instant now = Instant{} + 5000s;
    EXPECT_EQ(plausibleTimestamp(now - 3ms, now), now - 3ms);
    // A CLOCK_REALTIME stamp (decades away) falls back to now.
    EXPECT_EQ(plausibleTimestamp(Instant{} + 1700000000s, now), now);
    timeval tv{};
    toTimeval(Instant{} + 12s + 345678us, tv);
    EXPECT_EQ(tv.tv_sec, 12);
    EXPECT_EQ(tv.tv_usec, 345678);
    EXPECT_EQ(fromTimeval(tv), Instant{} + 12s + 345678us);
}

struct Thing {
    std::string from;
};
struct ThingConfig {
    bool v4l2Works = false;
};

std::vector<Backend<Thing, ThingConfig>> thingBackends() {
    return {
        {"fancy", false,
         [](EventLoop&, const ThingConfig&) -> std::unique_ptr<Thing> {
             throw std::runtime_error("no fancy hardware");
         }},
        {"v4l2", true,
         [](EventLoop&, const ThingConfig& c) -> std::unique_ptr<Thing> {
             if (!c.v4l2Works) {
                 throw std::runtime_error("/dev/video0: No such file or directory");
             }
             return std::make_unique<Thing>(Thing{"v4l2"});
         }},
        {"null", false,
         [](EventLoop&, const ThingConfig&) {
             return std::make_unique<Thing>(Thing{"null"});
         }},
    };
}

TEST(Backends, ForcedBackendFailsThenLikelyThenNull) {
    EventLoop loop;
    const auto backends = thingBackends();
    const std::span<const Backend<Thing, ThingConfig>> list(backends);
    auto a = openFirst(list, "fancy", loop, ThingConfig{true}, "thing");
    ASSERT_TRUE(a.device);
    EXPECT_EQ(a.backend, "v4l2");
    ASSERT_EQ(a.failures.size(), 1u);
    EXPECT_EQ(a.failures[0], "fancy: no fancy hardware");

    auto b = openFirst(list, "auto", loop, ThingConfig{false}, "thing");
    ASSERT_TRUE(b.device);
    EXPECT_EQ(b.device->from, "null");
    // "fancy" is not likely, so auto does not try it.
    ASSERT_EQ(b.failures.size(), 1u);
    EXPECT_EQ(b.failures[0], "v4l2: /dev/video0: No such file or directory");

    auto c = openFirst(list, "libcamera", loop, ThingConfig{false}, "thing");
    ASSERT_TRUE(c.device);
    EXPECT_EQ(c.backend, "null");
    ASSERT_EQ(c.failures.size(), 2u);
    EXPECT_NE(c.failures[0].find("not built into this firmware"), std::string::npos);
    EXPECT_NE(c.failures[0].find("fancy v4l2 null"), std::string::npos);

    auto d = openFirst(list, "null", loop, ThingConfig{true}, "thing");
    EXPECT_EQ(d.backend, "null");
    EXPECT_TRUE(d.failures.empty());
}

}  // namespace
}  // namespace puppet::drivers
