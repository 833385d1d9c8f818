#include <string>

#include <puppet/base/Log.hpp>
#include <puppet/drivers/Device.hpp>

namespace puppet::drivers {

const char* name(DeviceEventKind kind) {
    switch (kind) {
        case DeviceEventKind::Connected:
            return "connected";
        case DeviceEventKind::Disconnected:
            return "disconnected";
        case DeviceEventKind::Reconnected:
            return "reconnected";
        case DeviceEventKind::Timeout:
            return "timeout";
        case DeviceEventKind::Dropped:
            return "dropped";
        case DeviceEventKind::Error:
            return "error";
    }
    return "unknown";
}

namespace detail {

void logBackendFailure(std::string_view kind, std::string_view backend, std::string_view why) {
    log::warning(kind, std::string(backend) + " backend unavailable: " + std::string(why));
}

void logBackendChosen(std::string_view kind, std::string_view backend, std::size_t failures) {
    log::info(kind, "using the " + std::string(backend) + " backend" +
                        (failures ? " (after " + std::to_string(failures) + " failed)" : ""));
}

void logStillMissing(std::string_view kind, std::string_view why) {
    log::debug(kind, "still not there: " + std::string(why));
}

}  // namespace detail

}  // namespace puppet::drivers
