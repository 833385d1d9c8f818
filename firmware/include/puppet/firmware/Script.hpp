#pragma once

// A simulated session (board/sim): one event a line, `<milliseconds> <device> <action> [args]`,
// '#' starts a comment, times never go backwards:
//   <ms> camera show IMAGE        the camera sees this photo (a path; relative to the script)
//   <ms> camera blank             the camera sees an empty sheet of paper
//   <ms> camera unplug | plug     the camera goes away / comes back
//   <ms> button NAME press|release
//   <ms> touch tap X Y            display px of the logical screen
//   <ms> touch drag X1 Y1 X2 Y2 [HOLD_MS]   the finger held still at X2 Y2 before it lifts
//   <ms> touch hold X Y MS        a finger held still for MS milliseconds (long press)
//   <ms> display fail | ok        every frame fails to begin (DRM master lost) / works again
//   <ms> power cut [N]            the power goes: the process dies at once (with N: after N more
//                                 file-system calls of the gallery, i.e. in the middle of a write)
//   <ms> quit                     a clean stop (as SIGTERM)
// Errors name the line and say what is wrong.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <puppet/base/Result.hpp>

namespace puppet::firmware {

enum class ScriptDevice { Camera, Button, Touch, Display, Power, Quit };

struct ScriptEvent {
    std::int64_t atMs = 0;
    ScriptDevice device = ScriptDevice::Quit;
    std::string
        action;        // show, blank, unplug, plug, press, release, tap, drag, hold, fail, ok, cut
    std::string name;  // the button's name; the image path for camera show
    std::vector<double> numbers;  // touch coordinates (and hold time); power cut's N
    int line = 0;                 // 1-based, for messages
};

struct Script {
    std::vector<ScriptEvent> events;  // by time, file order kept for equal times
    std::int64_t endMs() const { return events.empty() ? 0 : events.back().atMs; }
};

// `base`: the folder relative image paths resolve against.
Result<Script> parseScript(std::string_view text, const std::filesystem::path& base);
Result<Script> loadScript(const std::filesystem::path& file);

}  // namespace puppet::firmware
