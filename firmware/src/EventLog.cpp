#include <cerrno>
#include <cstring>

#include <puppet/firmware/EventLog.hpp>

namespace puppet::firmware {

namespace {
constexpr std::size_t kMaxKept = 4096;
}

EventLog::~EventLog() {
    if (file_ != nullptr) {
        std::fclose(file_);
    }
}

Status EventLog::open(const std::filesystem::path& file) {
    const std::lock_guard lock(mutex_);
    std::error_code ec;
    if (file.has_parent_path()) {
        std::filesystem::create_directories(file.parent_path(), ec);
    }
    std::FILE* f = std::fopen(file.c_str(), "w");
    if (f == nullptr) {
        return fail(Errc::IoError, "cannot write " + file.string() + ": " + std::strerror(errno));
    }
    if (file_ != nullptr) {
        std::fclose(file_);
    }
    file_ = f;
    return {};
}

std::string EventLog::quote(std::string_view s) {
    std::string out;
    out.reserve(s.size() + 2);
    out += '"';
    for (const char c : s) {
        switch (c) {
            case '"':
                out += "\\\"";
                break;
            case '\\':
                out += "\\\\";
                break;
            case '\n':
                out += "\\n";
                break;
            case '\r':
                out += "\\r";
                break;
            case '\t':
                out += "\\t";
                break;
            default:
                if (static_cast<unsigned char>(c) < 0x20) {
                    char buf[8];
                    std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
                    out += buf;
                } else {
                    out += c;
                }
        }
    }
    out += '"';
    return out;
}

void EventLog::add(std::int64_t tMs, std::string_view state, std::string_view detail) {
    std::string line = "{\"t_ms\": " + std::to_string(tMs) + ", \"state\": " + quote(state);
    if (!detail.empty()) {
        line += ", \"detail\": " + quote(detail);
    }
    line += "}\n";
    const std::lock_guard lock(mutex_);
    if (file_ != nullptr) {
        std::fputs(line.c_str(), file_);
        std::fflush(file_);
    }
    if (events_.size() >= kMaxKept) {
        events_.erase(events_.begin(), events_.begin() + kMaxKept / 4);
    }
    events_.push_back({tMs, std::string(state), std::string(detail)});
}

std::vector<LoggedEvent> EventLog::events() const {
    const std::lock_guard lock(mutex_);
    return events_;
}

std::size_t EventLog::size() const {
    const std::lock_guard lock(mutex_);
    return events_.size();
}

}  // namespace puppet::firmware
