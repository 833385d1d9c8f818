#include <charconv>
#include <cmath>
#include <cstdio>
#include <optional>

#include <puppet/display/kms/KmsLogic.hpp>

namespace puppet::display::kms {

namespace {

bool internalPanel(const std::string& name) {
    for (const char* p : {"DSI", "eDP", "DPI", "LVDS"}) {
        if (name.rfind(p, 0) == 0) {
            return true;
        }
    }
    return false;
}

std::string listModes(const ConnectorInfo& c) {
    std::string s;
    for (const ModeInfo& m : c.modes) {
        s += (s.empty() ? "" : ", ") + describe(m) + (m.preferred ? " (preferred)" : "");
    }
    return s.empty() ? "none" : s;
}

}  // namespace

std::string describe(const ModeInfo& m) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%dx%d@%.2f%s", m.width, m.height, m.refreshHz,
                  m.interlaced ? "i" : "");
    return buf;
}

Result<ModeRequest> parseMode(std::string_view text) {
    ModeRequest r;
    if (text.empty() || text == "preferred" || text == "auto") {
        return r;
    }
    r.preferred = false;
    const char* p = text.data();
    const char* end = text.data() + text.size();
    auto bad = [&] {
        return fail(Errc::ParseError,
                    "display mode '" + std::string(text) + "' is not preferred, WxH or WxH@Hz");
    };
    auto [p1, e1] = std::from_chars(p, end, r.width);
    if (e1 != std::errc{} || p1 == end || *p1 != 'x') {
        return bad();
    }
    auto [p2, e2] = std::from_chars(p1 + 1, end, r.height);
    if (e2 != std::errc{}) {
        return bad();
    }
    if (p2 != end) {
        if (*p2 != '@') {
            return bad();
        }
        auto [p3, e3] = std::from_chars(p2 + 1, end, r.refreshHz);
        if (e3 != std::errc{} || p3 != end || !(r.refreshHz > 0)) {
            return bad();
        }
    }
    if (r.width <= 0 || r.height <= 0) {
        return bad();
    }
    return r;
}

Result<OutputChoice> chooseOutput(const std::vector<ConnectorInfo>& connectors,
                                  std::string_view connector, std::string_view mode) {
    auto request = parseMode(mode);
    if (!request) {
        return tl::unexpected(request.error());
    }
    std::string seen, connected;
    for (const auto& c : connectors) {
        seen += (seen.empty() ? "" : ", ") + c.name + (c.connected ? "" : " (disconnected)");
        if (c.connected) {
            connected += (connected.empty() ? "" : ", ") + c.name;
        }
    }
    if (seen.empty()) {
        seen = "none";
    }
    if (connected.empty()) {
        connected = "none";
    }
    // A technician reads these in the journal: say where the connector is chosen.
    const std::string choose = "; choose one with PUPPET_DRM_CONNECTOR or display.kms.connector";
    std::optional<std::size_t> pick;
    if (connector.empty() || connector == "auto") {
        for (int pass = 0; pass < 2 && !pick; ++pass) {
            for (std::size_t i = 0; i < connectors.size(); ++i) {
                const auto& c = connectors[i];
                if (c.connected && !c.modes.empty() && (pass == 1 || internalPanel(c.name))) {
                    pick = i;
                    break;
                }
            }
        }
        if (!pick) {
            return fail(Errc::NotFound, "no connected display (connectors: " + seen + ")");
        }
    } else {
        for (std::size_t i = 0; i < connectors.size(); ++i) {
            if (connectors[i].name == connector) {
                pick = i;
            }
        }
        if (!pick) {
            return fail(Errc::NotFound, "no connector " + std::string(connector) +
                                            " (connectors: " + seen + choose + ")");
        }
        if (!connectors[*pick].connected) {
            return fail(Errc::NotFound, std::string(connector) +
                                            " has nothing connected (connected: " + connected +
                                            choose + ")");
        }
    }
    const ConnectorInfo& c = connectors[*pick];
    std::optional<std::size_t> m;
    for (std::size_t i = 0; i < c.modes.size(); ++i) {
        const ModeInfo& mi = c.modes[i];
        if (request->preferred) {
            if (mi.preferred) {
                m = i;
                break;
            }
            continue;
        }
        if (mi.width != request->width || mi.height != request->height || mi.interlaced) {
            continue;
        }
        if (request->refreshHz > 0) {
            if (std::abs(mi.refreshHz - request->refreshHz) < 0.5 &&
                (!m || std::abs(mi.refreshHz - request->refreshHz) <
                           std::abs(c.modes[*m].refreshHz - request->refreshHz))) {
                m = i;
            }
        } else if (!m || mi.refreshHz > c.modes[*m].refreshHz) {
            m = i;
        }
    }
    if (!m && request->preferred && !c.modes.empty()) {
        m = 0;  // no preferred flag: the driver lists the best mode first
    }
    if (!m) {
        return fail(Errc::NotFound, c.name + " has no mode " + std::string(mode) +
                                        " (modes: " + listModes(c) + ")");
    }
    return OutputChoice{*pick, *m};
}

Result<int> chooseCrtc(const ConnectorInfo& connector, std::uint32_t crtcCount,
                       std::uint32_t busy) {
    const std::uint32_t allowed =
        connector.possibleCrtcs & (crtcCount >= 32 ? 0xffffffffu : ((1u << crtcCount) - 1u));
    if (connector.currentCrtc >= 0 && connector.currentCrtc < 32 &&
        (allowed >> connector.currentCrtc & 1u) != 0) {
        return connector.currentCrtc;
    }
    for (int i = 0; i < 32; ++i) {
        if ((allowed >> i & 1u) != 0 && (busy >> i & 1u) == 0) {
            return i;
        }
    }
    return fail(Errc::NotFound, "no free CRTC can drive " + connector.name);
}

}  // namespace puppet::display::kms
