#pragma once

// Life as a systemd service (board/rpi5/paper-puppet.service, Type=notify): readiness, the
// watchdog the frame loop feeds, a status line, a clean stop on SIGTERM/SIGINT (through a
// signalfd in the event loop), and log lines to the journal with their component as a field.
// Notifications are datagrams on $NOTIFY_SOCKET (the sd_notify(3) protocol), sent on one
// non-blocking socket opened at start: a busy or hung manager can never stall the frame loop (a
// message it cannot take is dropped, counted and logged once). libsystemd, when the build has it
// (PUPPET_HAVE_SYSTEMD), gives the watchdog interval and the journal. Outside systemd these calls
// do nothing.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <puppet/base/Log.hpp>
#include <puppet/drivers/Clock.hpp>
#include <puppet/drivers/EventLoop.hpp>
#include <puppet/drivers/UniqueFd.hpp>

namespace puppet::firmware {

class Service {
public:
    // Reads WATCHDOG_USEC/WATCHDOG_PID (sd_watchdog_enabled). `overrideMs` > 0 forces an
    // interval (for tests and boards that use a hardware watchdog through systemd).
    explicit Service(int overrideMs = 0);

    bool underSystemd() const { return notifySocket_; }
    // The watchdog interval systemd expects (0: no watchdog).
    std::chrono::microseconds watchdogInterval() const { return interval_; }

    void ready(std::string_view status);
    void status(std::string_view status);
    void stopping();
    // Feeds the watchdog at most every interval / 3 (called once per presented frame, so a
    // stuck frame loop stops feeding it and systemd restarts the kiosk).
    void feed(drivers::Instant now);
    std::size_t feeds() const { return feeds_; }
    std::size_t dropped() const { return dropped_; }  // messages the manager could not take

private:
    void notify(std::string_view message);

    bool notifySocket_ = false;
    drivers::UniqueFd socket_;
    std::size_t dropped_ = 0;
    std::chrono::microseconds interval_{0};
    drivers::Instant lastFeed_{};
    std::size_t feeds_ = 0;
};

// SIGTERM and SIGINT (and SIGHUP) through a signalfd watched by the loop: blocked for the whole
// process (call before any thread starts), delivered as a callback on the loop's thread.
class SignalWatch {
public:
    using Handler = std::function<void(int signal)>;
    SignalWatch(drivers::EventLoop& loop, Handler handler);
    ~SignalWatch();

private:
    drivers::UniqueFd fd_;
    std::unique_ptr<drivers::FdWatch> watch_;
    Handler handler_;
};
// Blocks the termination signals in the calling thread (threads started later inherit it).
void blockTerminationSignals();

// Where log lines go: the journal when stderr is connected to it (JOURNAL_STREAM) and the build
// has libsystemd, else stderr with a timestamp; optionally also a file. Every line is also kept
// in a ring of the latest lines for the staff screen. The file shares its disk with the gallery
// and the kiosk runs for months: past `maxFileBytes` it is renamed to FILE.1 (replacing the
// older one) and started again, so the log never holds more than twice that.
inline constexpr std::uint64_t kMaxLogFileBytes = 8ull << 20;
void installLogSink(const std::string& logFile = {}, std::uint64_t maxFileBytes = kMaxLogFileBytes);
std::vector<std::string> recentLogLines(std::size_t max = 200);
bool loggingToJournal();

}  // namespace puppet::firmware
