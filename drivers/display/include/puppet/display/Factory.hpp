#pragma once

// Opening a display with a fallback chain (rpicam-apps' make_preview): the forced backend if
// one is named, then the likely ones in order, then null, which always opens. Each failure is
// logged (component "display") and reported, so the kiosk always starts and says why it shows
// nothing.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <puppet/base/Result.hpp>
#include <puppet/display/Display.hpp>
#include <puppet/display/Rotation.hpp>

namespace puppet::display {

struct DisplayConfig {
    std::string backend = "auto";  // "auto" or a backend name ("kms", "headless", "null")
    Size size{1920, 1080};         // physical px (headless, null; KMS takes its mode's size)
    Rotation rotation = Rotation::R0;
    int samples = 4;          // multisampling (smooth edges); clamped to what the GPU has
    double refreshHz = 60.0;  // null display pacing
    bool paced = true;        // null display: sleep to the refresh rate
    // KMS (the board config): the card ("auto": the first card with a connected output),
    // the connector ("auto" or a name like "HDMI-A-1", "DSI-1") and the mode ("preferred",
    // "WxH" or "WxH@Hz").
    std::string kmsDevice = "auto";
    std::string kmsConnector = "auto";
    std::string kmsMode = "preferred";
};

using OpenFn = std::function<Result<std::unique_ptr<Display>>(const DisplayConfig&)>;

struct Backend {
    std::string name;
    OpenFn open;
};

struct OpenAttempt {
    std::string backend;
    std::string error;  // empty: this one opened
};

// Never fails: the null display ends the chain. `attempts` (optional) receives every try.
std::unique_ptr<Display> openDisplay(const DisplayConfig& config,
                                     const std::vector<Backend>& likely,
                                     std::vector<OpenAttempt>* attempts = nullptr);

}  // namespace puppet::display
