#pragma once

// A tiny logging front end: the core writes through it, the firmware decides where lines go
// (stderr on the host, the journal on the board). Thread-safe; not for the frame loop's hot path.

#include <string_view>

namespace puppet::log {

enum class Level { Debug, Info, Warning, Error };

// The sink receives each finished line. It must be callable from any thread.
using Sink = void (*)(Level level, std::string_view component, std::string_view message);

void setSink(Sink sink);       // nullptr restores the default (stderr)
void setMinLevel(Level level);  // lines below it are dropped (default Info)
void write(Level level, std::string_view component, std::string_view message);

inline void debug(std::string_view component, std::string_view message) {
    write(Level::Debug, component, message);
}
inline void info(std::string_view component, std::string_view message) {
    write(Level::Info, component, message);
}
inline void warning(std::string_view component, std::string_view message) {
    write(Level::Warning, component, message);
}
inline void error(std::string_view component, std::string_view message) {
    write(Level::Error, component, message);
}

const char* name(Level level);

}  // namespace puppet::log
