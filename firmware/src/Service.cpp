#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <deque>
#include <mutex>
#include <stdexcept>
#include <sys/signalfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <puppet/firmware/Service.hpp>

#if PUPPET_HAVE_SYSTEMD
#include <systemd/sd-daemon.h>
#include <systemd/sd-journal.h>
#endif

namespace puppet::firmware {

namespace {

// A datagram socket connected to $NOTIFY_SOCKET: a path, or an abstract name written "@name".
// `quiet`: a reconnection on the frame loop, where only the caller reports (once).
drivers::UniqueFd connectNotifySocket(const char* path, bool quiet = false) {
    const std::string_view where = path != nullptr ? path : "";
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    if (where.size() < 2 || where.size() >= sizeof addr.sun_path ||
        (where[0] != '/' && where[0] != '@')) {
        if (!quiet) {
            log::warning("service",
                         "NOTIFY_SOCKET '" + std::string(where) + "' is not a socket path");
        }
        return {};
    }
    where.copy(addr.sun_path, where.size());
    if (addr.sun_path[0] == '@') {
        addr.sun_path[0] = '\0';
    }
    drivers::UniqueFd fd(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
    if (!fd) {
        if (!quiet) {
            log::warning("service", "notify socket: " + drivers::errnoText(errno));
        }
        return {};
    }
    const auto len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + where.size());
    if (::connect(fd.get(), reinterpret_cast<const sockaddr*>(&addr), len) != 0) {
        if (quiet) {
            return {};
        }
        log::warning("service",
                     "notify socket " + std::string(where) + ": " + drivers::errnoText(errno));
        return {};
    }
    return fd;
}

}  // namespace

Service::Service(int overrideMs) {
    const char* sock = std::getenv("NOTIFY_SOCKET");
    notifySocket_ = sock != nullptr && *sock != '\0';
    if (notifySocket_) {
        socket_ = connectNotifySocket(sock);
    }
    if (overrideMs > 0) {
        interval_ = std::chrono::milliseconds(overrideMs);
        return;
    }
#if PUPPET_HAVE_SYSTEMD
    std::uint64_t usec = 0;
    if (sd_watchdog_enabled(0, &usec) > 0) {
        interval_ = std::chrono::microseconds(usec);
    }
#endif
}

void Service::notify(std::string_view message) {
    if (!notifySocket_) {
        return;
    }
    // No allocation and no blocking: this runs on the frame loop (WATCHDOG=1).
    const auto send = [&] {
        return socket_ && ::send(socket_.get(), message.data(), message.size(),
                                 MSG_DONTWAIT | MSG_NOSIGNAL) >= 0;
    };
    if (send()) {
        return;
    }
    // No socket (an earlier reconnect failed): errno is whatever the last system call left,
    // so it is not asked; the socket is looked for again.
    int e = socket_ ? errno : ENOTCONN;
    if (e != EAGAIN) {  // (EWOULDBLOCK is EAGAIN on Linux): a full queue, not a lost socket
        // The manager's socket went away and came back (systemd re-executed itself): connect
        // again, once, as sd_notify would.
        socket_ = connectNotifySocket(std::getenv("NOTIFY_SOCKET"), true);
        if (send()) {
            return;
        }
        e = errno;
    }
    if (dropped_++ == 0) {
        log::warning("service", "the service manager did not take a notification (" +
                                    drivers::errnoText(e) + "); later drops are counted");
    }
}

void Service::ready(std::string_view s) {
    notify("READY=1\nSTATUS=" + std::string(s));
    log::info("service", "ready: " + std::string(s));
}

void Service::status(std::string_view s) {
    notify("STATUS=" + std::string(s));
}

void Service::stopping() {
    notify("STOPPING=1");
}

void Service::feed(drivers::Instant now) {
    if (interval_.count() <= 0) {
        return;
    }
    if (feeds_ > 0 && now - lastFeed_ < interval_ / 3) {
        return;
    }
    lastFeed_ = now;
    ++feeds_;
    notify("WATCHDOG=1");
}

void blockTerminationSignals() {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGHUP);
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

SignalWatch::SignalWatch(drivers::EventLoop& loop, Handler handler) : handler_(std::move(handler)) {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGHUP);
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
    fd_.reset(signalfd(-1, &set, SFD_NONBLOCK | SFD_CLOEXEC));
    if (!fd_) {
        throw std::runtime_error("signalfd: " + drivers::errnoText(errno));
    }
    watch_ = std::make_unique<drivers::FdWatch>(loop, fd_.get(), POLLIN, [this](short) {
        signalfd_siginfo info{};
        while (::read(fd_.get(), &info, sizeof info) == static_cast<ssize_t>(sizeof info)) {
            handler_(static_cast<int>(info.ssi_signo));
        }
    });
}

SignalWatch::~SignalWatch() {
    watch_.reset();
}

namespace {

std::mutex gRingMutex;
std::deque<std::string> gRing;
constexpr std::size_t kRingSize = 400;
std::FILE* gLogFile = nullptr;
std::string gLogPath;
std::uint64_t gLogBytes = 0;  // in the current file
std::uint64_t gLogMax = kMaxLogFileBytes;
std::atomic<bool> gJournal{false};

// Under gRingMutex.
void openLogFile() {
    gLogFile = std::fopen(gLogPath.c_str(), "a");
    if (gLogFile == nullptr) {
        std::fprintf(stderr, "puppet-kiosk: cannot open the log file %s: %s\n", gLogPath.c_str(),
                     std::strerror(errno));
        return;
    }
    const long at = std::ftell(gLogFile);
    gLogBytes = at > 0 ? static_cast<std::uint64_t>(at) : 0;
}

// Under gRingMutex: FILE -> FILE.1, and a new FILE.
void rotateLogFile() {
    std::fclose(gLogFile);
    gLogFile = nullptr;
    const std::string older = gLogPath + ".1";
    if (std::rename(gLogPath.c_str(), older.c_str()) != 0) {
        std::fprintf(stderr, "puppet-kiosk: cannot rotate the log file %s: %s\n", gLogPath.c_str(),
                     std::strerror(errno));
        // Not growing without bound either: start it again.
        gLogFile = std::fopen(gLogPath.c_str(), "w");
        gLogBytes = 0;
        return;
    }
    openLogFile();
}

void remember(log::Level level, std::string_view component, std::string_view message,
              const char* stamp) {
    std::string line = std::string(stamp) + " " + log::name(level) + " " + std::string(component) +
                       ": " + std::string(message);
    const std::lock_guard lock(gRingMutex);
    if (gLogFile != nullptr) {
        if (gLogBytes + line.size() + 1 > gLogMax && gLogBytes > 0) {
            rotateLogFile();
        }
        if (gLogFile != nullptr && std::fprintf(gLogFile, "%s\n", line.c_str()) > 0) {
            gLogBytes += line.size() + 1;
            std::fflush(gLogFile);
        }
    }
    gRing.push_back(std::move(line));
    while (gRing.size() > kRingSize) {
        gRing.pop_front();
    }
}

void stamp(char (&buf)[32]) {
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    tm parts{};
    localtime_r(&ts.tv_sec, &parts);
    const std::size_t n = std::strftime(buf, sizeof buf, "%H:%M:%S", &parts);
    std::snprintf(buf + n, sizeof buf - n, ".%03ld", ts.tv_nsec / 1000000);
}

void stderrSink(log::Level level, std::string_view component, std::string_view message) {
    char t[32];
    stamp(t);
    std::fprintf(stderr, "%s [%s] %.*s: %.*s\n", t, log::name(level),
                 static_cast<int>(component.size()), component.data(),
                 static_cast<int>(message.size()), message.data());
    remember(level, component, message, t);
}

#if PUPPET_HAVE_SYSTEMD
void journalSink(log::Level level, std::string_view component, std::string_view message) {
    const int priority = level == log::Level::Error     ? 3
                         : level == log::Level::Warning ? 4
                         : level == log::Level::Info    ? 6
                                                        : 7;
    sd_journal_send("MESSAGE=%.*s: %.*s", static_cast<int>(component.size()), component.data(),
                    static_cast<int>(message.size()), message.data(), "PRIORITY=%d", priority,
                    "PUPPET_COMPONENT=%.*s", static_cast<int>(component.size()), component.data(),
                    "SYSLOG_IDENTIFIER=paper-puppet", nullptr);
    char t[32];
    stamp(t);
    remember(level, component, message, t);
}

// systemd sets JOURNAL_STREAM=<dev>:<inode> of the stream it connected stderr to.
bool stderrIsJournal() {
    const char* js = std::getenv("JOURNAL_STREAM");
    if (js == nullptr) {
        return false;
    }
    unsigned long long dev = 0, ino = 0;
    if (std::sscanf(js, "%llu:%llu", &dev, &ino) != 2) {
        return false;
    }
    struct stat st {};
    return fstat(STDERR_FILENO, &st) == 0 && st.st_dev == dev && st.st_ino == ino;
}
#endif

}  // namespace

void installLogSink(const std::string& logFile, std::uint64_t maxFileBytes) {
    {
        const std::lock_guard lock(gRingMutex);
        if (gLogFile != nullptr) {
            std::fclose(gLogFile);
            gLogFile = nullptr;
        }
        gLogPath = logFile;
        gLogMax = std::max<std::uint64_t>(maxFileBytes, 1024);
        gLogBytes = 0;
        if (!logFile.empty()) {
            openLogFile();
        }
    }
#if PUPPET_HAVE_SYSTEMD
    if (stderrIsJournal()) {
        gJournal = true;
        log::setSink(&journalSink);
        return;
    }
#endif
    gJournal = false;
    log::setSink(&stderrSink);
}

std::vector<std::string> recentLogLines(std::size_t max) {
    const std::lock_guard lock(gRingMutex);
    const std::size_t n = std::min(max, gRing.size());
    return {gRing.end() - static_cast<std::ptrdiff_t>(n), gRing.end()};
}

bool loggingToJournal() {
    return gJournal.load();
}

}  // namespace puppet::firmware
