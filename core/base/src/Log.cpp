#include <puppet/base/Log.hpp>

#include <atomic>
#include <cstdio>
#include <mutex>

namespace puppet::log {

namespace {

void stderrSink(Level level, std::string_view component, std::string_view message) {
    std::fprintf(stderr, "[%s] %.*s: %.*s\n", name(level), static_cast<int>(component.size()),
                 component.data(), static_cast<int>(message.size()), message.data());
}

std::atomic<Sink> gSink{&stderrSink};
std::atomic<Level> gMinLevel{Level::Info};
std::mutex gMutex;

}  // namespace

void setSink(Sink sink) { gSink.store(sink ? sink : &stderrSink); }
void setMinLevel(Level level) { gMinLevel.store(level); }

void write(Level level, std::string_view component, std::string_view message) {
    if (level < gMinLevel.load()) {
        return;
    }
    const std::lock_guard lock(gMutex);
    gSink.load()(level, component, message);
}

const char* name(Level level) {
    switch (level) {
        case Level::Debug: return "debug";
        case Level::Info: return "info";
        case Level::Warning: return "warning";
        case Level::Error: return "error";
    }
    return "?";
}

}  // namespace puppet::log
