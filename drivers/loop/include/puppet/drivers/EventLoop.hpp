#pragma once

// The one event loop of the kiosk (after libcamera's EventDispatcherPoll): every device wakes a
// single ppoll() through a file descriptor, and timers run on a Clock. Backends register their fds
// with FdWatch and their deadlines with Timer; both are RAII registrations that must not outlive
// the loop. Everything except post() and stop() runs on the loop's thread.
//
// With a FakeClock nothing sleeps on timers: runOnce(0) fires the timers due at the fake "now",
// and runFakeTime() steps the fake clock from deadline to deadline.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <poll.h>
#include <vector>

#include <puppet/base/Result.hpp>
#include <puppet/drivers/Clock.hpp>
#include <puppet/drivers/UniqueFd.hpp>

namespace puppet::drivers {

class FdWatch;
class Timer;

class EventLoop {
public:
    // Borrows `clock` for the loop's lifetime.
    explicit EventLoop(const Clock& clock = monotonicClock());
    EventLoop(const EventLoop&) = delete;
    EventLoop& operator=(const EventLoop&) = delete;
    ~EventLoop();

    const Clock& clock() const { return clock_; }
    Instant now() const { return clock_.now(); }

    // One round: waits until an fd is ready, the next timer is due or `maxWait` passed (whichever
    // comes first; 0 polls without waiting), then dispatches fd callbacks, due timers and posted
    // tasks. Returns how many callbacks ran, or an error if ppoll itself failed.
    Result<std::size_t> runOnce(Duration maxWait);
    // Rounds until stop(). Returns the number of rounds.
    Result<std::size_t> run();
    // Rounds until `d` has passed on the loop's clock (or stop()).
    Status runFor(Duration d);

    // Thread-safe: wakes the loop, which then returns from run().
    void stop();
    bool stopRequested() const;
    // Thread-safe: `task` runs on the loop's thread in the next round (cross-thread wake-up
    // through an eventfd).
    void post(std::function<void()> task);

    // The earliest armed timer, if any.
    std::optional<Instant> nextDeadline() const;
    std::size_t watchCount() const;

    // Counters for tests and the diagnostics screen.
    struct Stats {
        std::uint64_t rounds = 0;
        std::uint64_t fdCallbacks = 0;
        std::uint64_t timerCallbacks = 0;
        std::uint64_t postedTasks = 0;
        std::uint64_t invalidFds = 0;  // POLLNVAL: an fd closed before its watch was removed
    };
    const Stats& stats() const { return stats_; }

private:
    friend class FdWatch;
    friend class Timer;
    void add(FdWatch* w);
    void remove(FdWatch* w);
    void arm(Timer* t);
    void disarm(Timer* t);
    std::size_t fireTimers();
    std::size_t runPosted();

    const Clock& clock_;
    UniqueFd wakeFd_;  // eventfd for post() and stop()
    std::vector<FdWatch*> watches_;
    std::vector<FdWatch*> dispatching_;  // snapshot of watches_ for one round; removed -> nullptr
    bool inDispatch_ = false;
    bool watchesChanged_ = false;
    std::vector<pollfd> pollFds_;  // rebuilt each round, capacity reused
    std::vector<Timer*> timers_;   // armed timers, unsorted (a kiosk has a handful)
    std::uint64_t timerSerial_ = 0;
    mutable std::mutex postMutex_;
    std::vector<std::function<void()>> posted_;
    std::vector<std::function<void()>> running_;
    bool stop_ = false;  // guarded by postMutex_
    Stats stats_;
};

// Watches one borrowed fd for poll events (POLLIN, POLLOUT, POLLPRI). The callback receives the
// revents, which can include POLLERR and POLLHUP (a device unplugged, a pipe's writer gone).
// Destroy the watch before closing the fd.
class FdWatch {
public:
    using Callback = std::function<void(short revents)>;
    FdWatch(EventLoop& loop, int fd, short events, Callback callback);
    FdWatch(const FdWatch&) = delete;
    FdWatch& operator=(const FdWatch&) = delete;
    ~FdWatch();

    int fd() const { return fd_; }
    short events() const { return events_; }
    // 0 pauses the watch (the fd stays registered but is never reported).
    void setEvents(short events);

private:
    friend class EventLoop;
    EventLoop& loop_;
    int fd_;
    short events_;
    Callback callback_;
};

// A one-shot timer on the loop's clock; start() again to re-arm (periodic users re-arm from the
// callback). Destroying it disarms it.
class Timer {
public:
    using Callback = std::function<void()>;
    Timer(EventLoop& loop, Callback callback);
    Timer(const Timer&) = delete;
    Timer& operator=(const Timer&) = delete;
    ~Timer();

    void start(Duration after);
    void startAt(Instant deadline);
    void stop();
    bool active() const { return active_; }
    Instant deadline() const { return deadline_; }

private:
    friend class EventLoop;
    EventLoop& loop_;
    Callback callback_;
    Instant deadline_{};
    std::uint64_t serial_ = 0;  // arming order: equal deadlines fire first-armed first
    bool active_ = false;
};

// Test driver for a loop on a FakeClock: dispatches what is ready, then moves the clock to each
// timer deadline within `d` in turn (running what became due), and finally to now + d. Nothing
// sleeps. Fails if the loop keeps finding work at one instant (a callback storm).
Status runFakeTime(EventLoop& loop, FakeClock& clock, Duration d);

}  // namespace puppet::drivers
