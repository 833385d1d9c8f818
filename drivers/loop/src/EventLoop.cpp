#include <algorithm>
#include <cassert>
#include <cerrno>
#include <limits>
#include <string>
#include <sys/eventfd.h>
#include <system_error>
#include <time.h>
#include <unistd.h>
#include <utility>

#include <puppet/base/Log.hpp>
#include <puppet/drivers/EventLoop.hpp>

namespace puppet::drivers {

namespace {

constexpr std::string_view kComponent = "loop";

void drainEventFd(int fd) {
    std::uint64_t value = 0;
    while (::read(fd, &value, sizeof value) == static_cast<ssize_t>(sizeof value)) {
    }
}

}  // namespace

EventLoop::EventLoop(const Clock& clock) : clock_(clock) {
    wakeFd_.reset(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC));
    if (!wakeFd_) {
        throw std::system_error(errno, std::generic_category(), "eventfd for the event loop");
    }
    pollFds_.reserve(16);
    watches_.reserve(16);
    dispatching_.reserve(16);
    timers_.reserve(16);
}

EventLoop::~EventLoop() {
    // Watches and timers are owned by the devices, which must be destroyed before their loop.
    assert(watches_.empty() && "an FdWatch outlived its EventLoop");
    assert(timers_.empty() && "a Timer outlived its EventLoop");
}

void EventLoop::add(FdWatch* w) {
    watches_.push_back(w);
    watchesChanged_ = true;
}

void EventLoop::remove(FdWatch* w) {
    std::erase(watches_, w);
    if (inDispatch_) {
        std::replace(dispatching_.begin(), dispatching_.end(), w, static_cast<FdWatch*>(nullptr));
    }
    watchesChanged_ = true;
}

void EventLoop::arm(Timer* t) {
    if (std::find(timers_.begin(), timers_.end(), t) == timers_.end()) {
        timers_.push_back(t);
    }
}

void EventLoop::disarm(Timer* t) {
    std::erase(timers_, t);
}

std::optional<Instant> EventLoop::nextDeadline() const {
    std::optional<Instant> best;
    for (const Timer* t : timers_) {
        if (!best || t->deadline_ < *best) {
            best = t->deadline_;
        }
    }
    return best;
}

std::size_t EventLoop::watchCount() const {
    return watches_.size();
}

void EventLoop::stop() {
    {
        std::lock_guard lock(postMutex_);
        stop_ = true;
    }
    const std::uint64_t one = 1;
    [[maybe_unused]] const auto n = ::write(wakeFd_.get(), &one, sizeof one);
}

bool EventLoop::stopRequested() const {
    std::lock_guard lock(postMutex_);
    return stop_;
}

void EventLoop::post(std::function<void()> task) {
    {
        std::lock_guard lock(postMutex_);
        posted_.push_back(std::move(task));
    }
    const std::uint64_t one = 1;
    // EAGAIN means the counter is saturated, which still wakes the loop.
    [[maybe_unused]] const auto n = ::write(wakeFd_.get(), &one, sizeof one);
}

std::size_t EventLoop::runPosted() {
    {
        std::lock_guard lock(postMutex_);
        if (posted_.empty()) {
            return 0;
        }
        running_.swap(posted_);
    }
    const std::size_t n = running_.size();
    for (auto& task : running_) {
        task();
    }
    running_.clear();
    stats_.postedTasks += n;
    return n;
}

std::size_t EventLoop::fireTimers() {
    const Instant now = clock_.now();
    // Timers armed by the callbacks of this round wait for the next round, so a callback that
    // re-arms itself at "now" cannot starve the fds.
    const std::uint64_t serialLimit = timerSerial_;
    std::size_t fired = 0;
    for (;;) {
        Timer* due = nullptr;
        for (Timer* t : timers_) {
            if (t->deadline_ <= now && t->serial_ <= serialLimit &&
                (!due || t->deadline_ < due->deadline_ ||
                 (t->deadline_ == due->deadline_ && t->serial_ < due->serial_))) {
                due = t;
            }
        }
        if (!due) {
            break;
        }
        due->active_ = false;
        disarm(due);
        ++fired;
        // A copy, so the callback may destroy its own timer (a [this] lambda is stored inline:
        // no allocation).
        if (const Timer::Callback cb = due->callback_) {
            cb();
        }
    }
    stats_.timerCallbacks += fired;
    return fired;
}

Result<std::size_t> EventLoop::runOnce(Duration maxWait) {
    ++stats_.rounds;
    pollFds_.clear();
    dispatching_.clear();
    pollFds_.push_back(pollfd{wakeFd_.get(), POLLIN, 0});
    dispatching_.push_back(nullptr);
    for (FdWatch* w : watches_) {
        if (w->events_ != 0) {
            pollFds_.push_back(pollfd{w->fd_, w->events_, 0});
            dispatching_.push_back(w);
        }
    }
    watchesChanged_ = false;

    Duration wait = maxWait;
    if (const auto next = nextDeadline()) {
        wait = std::min(wait, std::max(Duration::zero(), *next - clock_.now()));
    }
    {
        std::lock_guard lock(postMutex_);
        if (!posted_.empty() || stop_) {
            wait = Duration::zero();
        }
    }
    timespec ts{};
    timespec* tsp = nullptr;
    if (wait != Duration::max()) {
        wait = std::max(wait, Duration::zero());
        ts.tv_sec = static_cast<time_t>(wait.count() / 1000000000);
        ts.tv_nsec = static_cast<long>(wait.count() % 1000000000);
        tsp = &ts;
    }
    const int ready = ::ppoll(pollFds_.data(), pollFds_.size(), tsp, nullptr);
    if (ready < 0 && errno != EINTR) {
        const int err = errno;
        return fail(Errc::IoError, "ppoll over " + std::to_string(pollFds_.size()) +
                                       " fds failed: " + errnoText(err));
    }

    std::size_t ran = 0;
    if (ready > 0) {
        if (pollFds_[0].revents != 0) {
            drainEventFd(wakeFd_.get());
        }
        inDispatch_ = true;
        for (std::size_t i = 1; i < pollFds_.size(); ++i) {
            const short revents = pollFds_[i].revents;
            FdWatch* w = dispatching_[i];
            if (revents == 0 || w == nullptr) {
                continue;
            }
            if ((revents & POLLNVAL) != 0) {
                ++stats_.invalidFds;
                log::error(kComponent, "fd " + std::to_string(w->fd_) +
                                           " was closed while still watched; pausing its watch");
                w->events_ = 0;
            }
            ++ran;
            ++stats_.fdCallbacks;
            // A copy, so the callback may destroy any watch, its own included (a device tearing
            // itself down on POLLHUP).
            if (const FdWatch::Callback cb = w->callback_) {
                cb(revents);
            }
        }
        inDispatch_ = false;
    }
    ran += fireTimers();
    ran += runPosted();
    return ran;
}

Result<std::size_t> EventLoop::run() {
    std::size_t rounds = 0;
    while (!stopRequested()) {
        auto r = runOnce(Duration::max());
        if (!r) {
            return tl::unexpected(r.error());
        }
        ++rounds;
    }
    std::lock_guard lock(postMutex_);
    stop_ = false;
    return rounds;
}

Status EventLoop::runFor(Duration d) {
    const Instant end = clock_.now() + d;
    while (!stopRequested()) {
        const Instant now = clock_.now();
        if (now >= end) {
            break;
        }
        if (auto r = runOnce(end - now); !r) {
            return tl::unexpected(r.error());
        }
    }
    return {};
}

Status runFakeTime(EventLoop& loop, FakeClock& clock, Duration d) {
    constexpr int kMaxRoundsPerInstant = 10000;
    const Instant end = clock.now() + d;
    auto drain = [&]() -> Status {
        for (int i = 0; i < kMaxRoundsPerInstant; ++i) {
            auto r = loop.runOnce(Duration::zero());
            if (!r) {
                return tl::unexpected(r.error());
            }
            if (*r == 0) {
                return {};
            }
        }
        return fail(Errc::Internal, "the event loop kept finding work at one instant");
    };
    for (;;) {
        if (auto s = drain(); !s) {
            return s;
        }
        const auto next = loop.nextDeadline();
        if (!next || *next > end) {
            break;
        }
        clock.set(std::max(*next, clock.now()));
    }
    clock.set(end);
    return drain();
}

FdWatch::FdWatch(EventLoop& loop, int fd, short events, Callback callback)
    : loop_(loop), fd_(fd), events_(events), callback_(std::move(callback)) {
    loop_.add(this);
}

FdWatch::~FdWatch() {
    loop_.remove(this);
}

void FdWatch::setEvents(short events) {
    events_ = events;
}

Timer::Timer(EventLoop& loop, Callback callback) : loop_(loop), callback_(std::move(callback)) {}

Timer::~Timer() {
    stop();
}

void Timer::start(Duration after) {
    startAt(loop_.now() + after);
}

void Timer::startAt(Instant deadline) {
    deadline_ = deadline;
    serial_ = ++loop_.timerSerial_;
    active_ = true;
    loop_.arm(this);
}

void Timer::stop() {
    if (active_) {
        active_ = false;
        loop_.disarm(this);
    }
}

}  // namespace puppet::drivers
