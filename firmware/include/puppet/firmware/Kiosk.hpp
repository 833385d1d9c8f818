#pragma once

// The kiosk: one event loop (camera, buttons, touch, display frames, timers, the worker's
// results), one state machine, one screen. States, as events.jsonl names them:
//   attract        the gallery's characters dance; a wordless hint shows what to do
//   scan           live preview, the page outlined; play (or a tap) captures, a steady page
//                  with a drawing captures by itself
//   capture        the still is being taken
//   understanding  the worker annotates the photo and builds the rig; a progress animation
//   check          the figure with its skeleton and cues, for a helper to correct; play (or the
//                  timeout) goes on
//   show           the child's character performs the clip set; next / turn; back to attract
//                  after inactivity (it joined the gallery meanwhile)
//   problem        a wordless picture of what went wrong and the way back
//   staff          the hidden maintenance screen
// Pressing play in attract with a page under the camera captures at once, and a confident
// understanding goes straight to show: the child never waits for a screen it does not need.

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include <puppet/drivers/Clock.hpp>
#include <puppet/firmware/BoardConfig.hpp>
#include <puppet/firmware/EventLog.hpp>
#include <puppet/firmware/Pictures.hpp>
#include <puppet/firmware/Script.hpp>

namespace puppet::firmware {

enum class State : std::uint8_t {
    Attract,
    Scan,
    Capture,
    Understanding,
    Check,
    Show,
    Problem,
    Staff
};
const char* name(State s);

struct KioskOptions {
    BoardConfig board;
    std::optional<Script> script;    // a simulated session (the sim clock is then used)
    std::filesystem::path out;       // events.jsonl and frames/; empty: nothing written
    std::uint64_t maxFrames = 0;     // stop after this many frames (0: run until quit)
    int every = 1;                   // write every Nth frame (0: none)
    bool simulatedTime = false;      // the SimClock (implied by a script)
    std::vector<std::string> notes;  // start-up problems found before the kiosk (the board file)
    // Tests: called on the loop's thread as each frame begins (true) and ends (false), with the
    // frame's number and the state (to count what a frame allocates).
    std::function<void(bool begin, std::uint64_t frame, State state)> frameProbe;
};

// Exit codes of run().
inline constexpr int kExitClean = 0;
inline constexpr int kExitStartFailed = 1;
inline constexpr int kExitInternal = 70;  // EX_SOFTWARE: a bug stopped the loop (logged)

class Kiosk {
public:
    explicit Kiosk(KioskOptions options);
    ~Kiosk();
    Kiosk(const Kiosk&) = delete;
    Kiosk& operator=(const Kiosk&) = delete;

    // Runs until quit, SIGTERM/SIGINT, the frame limit or the end of the script.
    int run();

    State state() const;
    const EventLog& events() const;
    std::uint64_t frames() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// The resident set size and its peak, kB (from /proc/self/status).
struct MemoryUse {
    long rssKb = 0;
    long peakKb = 0;
};
MemoryUse memoryUse();

}  // namespace puppet::firmware
