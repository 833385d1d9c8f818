#pragma once

// What every device kind shares: the status events a device reports instead of crashing, and the
// backend registry behind each factory. A factory tries the configured backend, then the likely
// ones in order, then "null" (which cannot fail), logging each failure (after rpicam-apps'
// make_preview()), so the kiosk always starts.

#include <exception>
#include <functional>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <puppet/drivers/Clock.hpp>

namespace puppet::drivers {

class EventLoop;

enum class DeviceEventKind {
    Connected,     // the device is open and working
    Disconnected,  // it went away (unplugged, ENODEV); the driver keeps retrying
    Reconnected,   // it came back and was set up again
    Timeout,       // it stopped delivering (a camera with no frame for too long)
    Dropped,       // one unit of data was unusable and skipped (a corrupt frame, lost events)
    Error,         // an operation failed; the device may still work
};
const char* name(DeviceEventKind kind);

struct DeviceEvent {
    DeviceEventKind kind = DeviceEventKind::Error;
    std::string message;  // for the log and the maintenance screen
    Instant time{};
};
using DeviceEventHandler = std::function<void(const DeviceEvent&)>;

// One way to make a device of kind `Device` from its configuration `Config`. `make` may throw
// (std::exception) to say the backend cannot run here; the message says why.
template <class Device, class Config>
struct Backend {
    std::string_view name;
    bool likely = true;  // tried in "auto" order when the configured backend fails
    std::function<std::unique_ptr<Device>(EventLoop&, const Config&)> make;
};

// A device together with how it was chosen.
template <class Device>
struct Opened {
    std::unique_ptr<Device> device;
    std::string backend;                // the one that worked
    std::vector<std::string> failures;  // "v4l2: /dev/video0: No such file or directory", ...
};

namespace detail {
void logBackendFailure(std::string_view kind, std::string_view backend, std::string_view why);
void logBackendChosen(std::string_view kind, std::string_view backend, std::size_t failures);
void logStillMissing(std::string_view kind, std::string_view why);
}  // namespace detail

// One look of a device that waits for its hardware (WaitingCamera, WaitingButtons,
// WaitingTouchscreen): what `open(why)` returns, or nullptr when it returns none or throws. A
// new reason is kept in `lastWhy` and logged at debug (every second's look must not log).
template <class Device, class Open>
std::unique_ptr<Device> lookFor(Open& open, std::string& lastWhy, std::string_view kind) {
    std::string why;
    std::unique_ptr<Device> found;
    try {
        found = open(why);
    } catch (const std::exception& e) {
        why = e.what();
    }
    if (!found && !why.empty() && why != lastWhy) {
        detail::logStillMissing(kind, why);
        lastWhy = std::move(why);
    }
    return found;
}

// Tries `forced` first (unless empty or "auto"), then every likely backend in order, then the
// backend named "null" (which must be in the list and must not throw). `kind` names the device
// kind in log lines ("camera", "buttons", ...).
template <class Device, class Config>
Opened<Device> openFirst(std::span<const Backend<Device, Config>> backends, std::string_view forced,
                         EventLoop& loop, const Config& config, std::string_view kind) {
    Opened<Device> out;
    auto attempt = [&](const Backend<Device, Config>& b) -> bool {
        try {
            out.device = b.make(loop, config);
            if (!out.device) {
                throw std::runtime_error("backend returned no device");
            }
            out.backend = std::string(b.name);
            return true;
        } catch (const std::exception& e) {
            out.failures.push_back(std::string(b.name) + ": " + e.what());
            detail::logBackendFailure(kind, b.name, e.what());
            return false;
        }
    };
    const bool hasForced = !forced.empty() && forced != "auto";
    if (hasForced) {
        bool known = false;
        for (const auto& b : backends) {
            if (b.name == forced) {
                known = true;
                if (attempt(b)) {
                    detail::logBackendChosen(kind, out.backend, out.failures.size());
                    return out;
                }
            }
        }
        if (!known) {
            // Appends only: GCC 12's -Wrestrict misfires on `"literal" + std::string&&`.
            std::string why = "backend '";
            why.append(forced).append("' is not built into this firmware (built:");
            for (const auto& b : backends) {
                why.append(" ").append(b.name);
            }
            why.append(")");
            std::string failure(forced);
            failure.append(": ").append(why);
            out.failures.push_back(std::move(failure));
            detail::logBackendFailure(kind, forced, why);
        }
    }
    for (const auto& b : backends) {
        if (b.likely && b.name != "null" && !(hasForced && b.name == forced) && attempt(b)) {
            detail::logBackendChosen(kind, out.backend, out.failures.size());
            return out;
        }
    }
    for (const auto& b : backends) {
        if (b.name == "null" && attempt(b)) {
            detail::logBackendChosen(kind, out.backend, out.failures.size());
            return out;
        }
    }
    return out;  // no null backend in the list: device stays empty
}

}  // namespace puppet::drivers
