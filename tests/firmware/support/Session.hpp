#pragma once

// Whole kiosk sessions on the simulated board, run through the shipped program (puppet-kiosk
// --board board/sim --script FILE --out DIR), and what they left behind: events.jsonl, frames.

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace puppet::testing {

struct KioskEvent {
    std::int64_t tMs = 0;
    std::string state;
    std::string detail;
};

struct Session {
    int exitCode = -1;
    std::filesystem::path out;
    std::vector<KioskEvent> events;
    std::string log;  // the program's stderr

    // The distinct states in order of first appearance, joined by '>'.
    std::string states() const;
    // The first event at or after `from` whose state is `state` (and whose detail contains
    // `detail`, when given), or nullptr.
    const KioskEvent* find(const std::string& state, const std::string& detail = {},
                           std::size_t from = 0) const;
    std::size_t indexOf(const KioskEvent* e) const;
    // Number of events in `state` whose detail contains `detail`.
    std::size_t count(const std::string& state, const std::string& detail = {}) const;
    std::size_t frames() const;  // PNG files written
    std::string dump() const;    // events, for failure messages
};

struct SessionOptions {
    std::vector<std::string> args;           // more arguments
    std::map<std::string, std::string> env;  // more environment
    std::filesystem::path board;             // default: the source tree's board/sim
};

// The whole file (empty if it cannot be read).
std::string readAll(const std::filesystem::path& file);
// Options with no frames written (faster sessions).
SessionOptions framesOff();

// A fresh folder under the system's temporary folder (removed first if it exists).
std::filesystem::path freshDir(const std::string& name);

// Writes `script` to out/session.txt and runs the kiosk on it.
Session runSession(const std::string& script, const std::filesystem::path& out,
                   const SessionOptions& options = {});

// A number following `key` in `text` ("rss_kb 1234" -> 1234 for key "rss_kb "), if any.
std::optional<double> numberAfter(const std::string& text, const std::string& key);

}  // namespace puppet::testing
