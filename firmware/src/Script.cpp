#include <cmath>
#include <fstream>
#include <sstream>

#include <puppet/base/Text.hpp>
#include <puppet/firmware/Script.hpp>

namespace puppet::firmware {

Result<Script> parseScript(std::string_view text, const std::filesystem::path& base) {
    Script script;
    int lineNo = 0;
    std::int64_t last = 0;
    std::size_t pos = 0;
    while (pos <= text.size()) {
        std::size_t nl = text.find('\n', pos);
        if (nl == std::string_view::npos) {
            nl = text.size();
        }
        std::string_view line = text.substr(pos, nl - pos);
        pos = nl + 1;
        ++lineNo;
        if (const std::size_t hash = line.find('#'); hash != std::string_view::npos) {
            line = line.substr(0, hash);
        }
        if (!line.empty() && line.back() == '\r') {
            line.remove_suffix(1);
        }
        const auto w = fields(line);
        if (w.empty()) {
            if (nl == text.size()) {
                break;
            }
            continue;
        }
        const std::string where = "script line " + std::to_string(lineNo) + ": ";
        double ms = 0;
        if (!parseFinite(w[0], ms) || ms < 0 || ms > 1e10) {
            return fail(Errc::ParseError,
                        where + "\"" + std::string(w[0]) + "\" is not a time in milliseconds");
        }
        if (w.size() < 2) {
            return fail(Errc::ParseError, where + "a device is missing after the time");
        }
        ScriptEvent e;
        e.atMs = static_cast<std::int64_t>(std::llround(ms));
        e.line = lineNo;
        if (e.atMs < last) {
            return fail(Errc::ParseError, where + "time " + std::to_string(e.atMs) +
                                              " ms is before the previous line's " +
                                              std::to_string(last) + " ms");
        }
        last = e.atMs;
        const std::string_view dev = w[1];
        const std::string_view act = w.size() > 2 ? w[2] : std::string_view{};
        auto wantArgs = [&](std::size_t n, const char* usage) -> Status {
            if (w.size() != n) {
                return fail(Errc::ParseError, where + "expected \"" + usage + "\"");
            }
            return {};
        };
        auto numbersFrom = [&](std::size_t first) -> Status {
            for (std::size_t i = first; i < w.size(); ++i) {
                double v = 0;
                if (!parseFinite(w[i], v)) {
                    return fail(Errc::ParseError,
                                where + "\"" + std::string(w[i]) + "\" is not a number");
                }
                e.numbers.push_back(v);
            }
            return {};
        };
        if (dev == "camera") {
            e.device = ScriptDevice::Camera;
            e.action = std::string(act);
            if (act == "show") {
                if (w.size() < 4) {
                    return fail(Errc::ParseError, where + "expected \"camera show IMAGE\"");
                }
                // A path may contain spaces: everything after "show".
                const std::size_t at = static_cast<std::size_t>(w[3].data() - line.data());
                std::string_view rest = line.substr(at);
                while (!rest.empty() && (rest.back() == ' ' || rest.back() == '\t')) {
                    rest.remove_suffix(1);
                }
                std::filesystem::path p{std::string(rest)};
                if (p.is_relative()) {
                    p = base / p;
                }
                e.name = p.string();
            } else if (act == "blank" || act == "unplug" || act == "plug") {
                if (auto st = wantArgs(3, "camera blank|unplug|plug"); !st) {
                    return tl::unexpected(st.error());
                }
            } else {
                return fail(Errc::ParseError, where + "camera action \"" + std::string(act) +
                                                  "\" is not show, blank, unplug or plug");
            }
        } else if (dev == "button") {
            e.device = ScriptDevice::Button;
            if (w.size() != 4 || (w[3] != "press" && w[3] != "release")) {
                return fail(Errc::ParseError, where + "expected \"button NAME press|release\"");
            }
            e.name = std::string(w[2]);
            e.action = std::string(w[3]);
        } else if (dev == "touch") {
            e.device = ScriptDevice::Touch;
            e.action = std::string(act);
            std::size_t want = 0;
            const char* usage = "";
            if (act == "tap") {
                want = 5;
                usage = "touch tap X Y";
            } else if (act == "drag") {
                want = w.size() == 8 ? 8 : 7;  // an optional hold at the end, before the lift
                usage = "touch drag X1 Y1 X2 Y2 [HOLD_MS]";
            } else if (act == "hold") {
                want = 6;
                usage = "touch hold X Y MS";
            } else {
                return fail(Errc::ParseError, where + "touch action \"" + std::string(act) +
                                                  "\" is not tap, drag or hold");
            }
            if (auto st = wantArgs(want, usage); !st) {
                return tl::unexpected(st.error());
            }
            if (auto st = numbersFrom(3); !st) {
                return tl::unexpected(st.error());
            }
            for (double v : e.numbers) {
                if (v < 0) {
                    return fail(Errc::ParseError, where + "touch coordinates must not be negative");
                }
            }
        } else if (dev == "display") {
            e.device = ScriptDevice::Display;
            e.action = std::string(act);
            if ((act != "fail" && act != "ok") || w.size() != 3) {
                return fail(Errc::ParseError, where + "expected \"display fail|ok\"");
            }
        } else if (dev == "power") {
            e.device = ScriptDevice::Power;
            e.action = std::string(act);
            if (act != "cut" || w.size() > 4) {
                return fail(Errc::ParseError, where + "expected \"power cut [N]\"");
            }
            if (auto st = numbersFrom(3); !st) {
                return tl::unexpected(st.error());
            }
            if (!e.numbers.empty() && (e.numbers[0] < 0 || e.numbers[0] > 1e6)) {
                return fail(Errc::ParseError, where + "power cut N must be 0..1000000");
            }
        } else if (dev == "quit") {
            e.device = ScriptDevice::Quit;
            e.action = "quit";
            if (w.size() != 2) {
                return fail(Errc::ParseError, where + "\"quit\" takes no arguments");
            }
        } else {
            return fail(Errc::ParseError,
                        where + "device \"" + std::string(dev) +
                            "\" is not camera, button, touch, display, power or quit");
        }
        script.events.push_back(std::move(e));
        if (nl == text.size()) {
            break;
        }
    }
    return script;
}

Result<Script> loadScript(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) {
        return fail(Errc::NotFound, "cannot read the script " + file.string());
    }
    std::ostringstream s;
    s << in.rdbuf();
    if (s.str().size() > (64u << 20)) {
        return fail(Errc::TooLarge, file.string() + " is larger than 64 MiB");
    }
    auto parsed = parseScript(s.str(), file.parent_path());
    if (!parsed) {
        return fail(parsed.error().code, file.string() + ": " + parsed.error().message);
    }
    return parsed;
}

}  // namespace puppet::firmware
