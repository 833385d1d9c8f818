#pragma once

// The session's record: DIR/events.jsonl, one JSON object a line,
//   {"t_ms": 1523, "state": "capture", "detail": "..."}
// for every state change and every problem shown (and a few facts a tester needs, such as the
// clip a show starts with). t_ms is milliseconds of the kiosk's clock since start. Lines are
// flushed as they are written, so a power cut loses at most the line being written. Also kept
// in memory for the staff screen and tests.

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include <puppet/base/Result.hpp>

namespace puppet::firmware {

struct LoggedEvent {
    std::int64_t tMs = 0;
    std::string state;
    std::string detail;
};

class EventLog {
public:
    EventLog() = default;
    ~EventLog();
    EventLog(const EventLog&) = delete;
    EventLog& operator=(const EventLog&) = delete;

    // Starts writing `file` (truncated). Without open(), events are only kept in memory.
    Status open(const std::filesystem::path& file);
    void add(std::int64_t tMs, std::string_view state, std::string_view detail = {});

    std::vector<LoggedEvent> events() const;
    std::size_t size() const;

    // A JSON string literal for `s` (quotes included), escaping what JSON requires.
    static std::string quote(std::string_view s);

private:
    mutable std::mutex mutex_;
    std::FILE* file_ = nullptr;
    std::vector<LoggedEvent> events_;  // the newest kMaxKept
};

}  // namespace puppet::firmware
