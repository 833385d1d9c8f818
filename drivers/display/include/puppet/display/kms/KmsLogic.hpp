#pragma once

// The decisions of the DRM/KMS display that need no device: which connector and mode to use
// (from the board config), which CRTC drives it. Plain data in, choices out, so they are tested
// on fake connector lists (this machine has no /dev/dri).

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <puppet/base/Result.hpp>

namespace puppet::display::kms {

struct ModeInfo {
    int width = 0;
    int height = 0;
    double refreshHz = 0;
    bool preferred = false;  // DRM_MODE_TYPE_PREFERRED
    bool interlaced = false;
};

struct ConnectorInfo {
    std::uint32_t id = 0;
    std::string name;  // "HDMI-A-1", "DSI-1", ... (type name and type index)
    bool connected = false;
    std::vector<ModeInfo> modes;
    std::uint32_t possibleCrtcs = 0;  // union of its encoders' possible_crtcs (bit = CRTC index)
    int currentCrtc = -1;             // index of the CRTC driving it now, -1 if none
};

// "preferred", "WxH" or "WxH@Hz".
struct ModeRequest {
    bool preferred = true;
    int width = 0;
    int height = 0;
    double refreshHz = 0;  // 0: any rate (the highest wins)
};
Result<ModeRequest> parseMode(std::string_view text);

struct OutputChoice {
    std::size_t connector = 0;  // index into the list
    std::size_t mode = 0;       // index into its modes
};

// connector: "auto" (the first connected one, internal panels (DSI, eDP, DPI, LVDS) first) or
// a name. mode: as parseMode. Errors say what exists.
Result<OutputChoice> chooseOutput(const std::vector<ConnectorInfo>& connectors,
                                  std::string_view connector, std::string_view mode);

// The CRTC index for a connector: the one driving it now if allowed, else the lowest allowed
// index that is not in `busy` (bit mask).
Result<int> chooseCrtc(const ConnectorInfo& connector, std::uint32_t crtcCount,
                       std::uint32_t busy = 0);

std::string describe(const ModeInfo& mode);  // "1920x1080@60.00"

}  // namespace puppet::display::kms
