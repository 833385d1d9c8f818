#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include <puppet/base/Text.hpp>
#include <puppet/drivers/TouchCalibration.hpp>
#include <puppet/firmware/BoardConfig.hpp>

namespace puppet::firmware {

namespace {

using nlohmann::json;

// Reads one object's keys. An unknown key is a warning, not an error (as systemd treats its
// unit files): a key from a newer firmware, met after a rollback, or a misspelt one must not
// stop the kiosk; the warning reaches the log and the staff screen, naming the key.
class Obj {
public:
    Obj(const json& j, std::string path, std::vector<std::string>& warnings)
        : j_(j), path_(std::move(path)), warnings_(warnings) {}

    // strict: an unknown key is an error (storage: a misspelt bound must not let the gallery
    // trim itself to the default at open).
    Status check(std::initializer_list<std::string_view> allowed, bool strict = false) const {
        if (!j_.is_object()) {
            return fail(Errc::ParseError, where("") + "is not an object");
        }
        for (const auto& [k, v] : j_.items()) {
            bool ok = false;
            for (auto a : allowed) {
                ok = ok || a == k;
            }
            if (!ok && strict) {
                return fail(Errc::ParseError, where(k) + "unknown key");
            }
            if (!ok) {
                warnings_.push_back(where(k) + "unknown key, ignored (misspelt, or meant for " +
                                    "another firmware version?)");
            }
        }
        return {};
    }
    bool has(const char* k) const { return j_.contains(k); }
    const json& at(const char* k) const { return j_.at(k); }
    Obj sub(const char* k) const { return Obj(j_.at(k), key(k), warnings_); }
    Obj child(const json& j, std::string path) const { return Obj(j, std::move(path), warnings_); }

    template <class T>
    Status get(const char* k, T& out) const {
        if (!j_.contains(k)) {
            return {};
        }
        const json& v = j_.at(k);
        try {
            if constexpr (std::is_same_v<T, bool>) {
                if (!v.is_boolean()) {
                    return fail(Errc::ParseError, where(k) + "must be true or false");
                }
            } else if constexpr (std::is_arithmetic_v<T>) {
                if (!v.is_number()) {
                    return fail(Errc::ParseError, where(k) + "must be a number");
                }
                if constexpr (std::is_integral_v<T>) {
                    if (!v.is_number_integer()) {
                        return fail(Errc::ParseError, where(k) + "must be a whole number");
                    }
                    // Checked before narrowing: 4294967396 must not pass as 100.
                    if (v.is_number_unsigned()) {
                        if (v.get<std::uint64_t>() >
                            static_cast<std::uint64_t>(std::numeric_limits<T>::max())) {
                            return fail(Errc::ParseError, where(k) + "is too large");
                        }
                    } else {
                        const auto i = v.get<std::int64_t>();
                        if constexpr (std::is_unsigned_v<T>) {
                            if (i < 0) {
                                return fail(Errc::ParseError, where(k) + "must not be negative");
                            }
                        } else if (i < static_cast<std::int64_t>(std::numeric_limits<T>::min()) ||
                                   i > static_cast<std::int64_t>(std::numeric_limits<T>::max())) {
                            return fail(Errc::ParseError, where(k) + "is out of range");
                        }
                    }
                } else if (!std::isfinite(v.get<double>())) {
                    return fail(Errc::ParseError, where(k) + "must be a finite number");
                }
            } else if constexpr (std::is_same_v<T, std::string>) {
                if (!v.is_string()) {
                    return fail(Errc::ParseError, where(k) + "must be a string");
                }
            }
            out = v.get<T>();
        } catch (const json::exception& e) {
            return fail(Errc::ParseError, where(k) + e.what());
        }
        return {};
    }

    // A backend list: "name" or ["a", "b"].
    Status getList(const char* k, std::vector<std::string>& out) const {
        if (!j_.contains(k)) {
            return {};
        }
        const json& v = j_.at(k);
        out.clear();
        if (v.is_string()) {
            out.push_back(v.get<std::string>());
            return {};
        }
        if (!v.is_array() || v.empty()) {
            return fail(Errc::ParseError, where(k) + "must be a name or a list of names");
        }
        for (const json& e : v) {
            if (!e.is_string()) {
                return fail(Errc::ParseError, where(k) + "must list names (strings)");
            }
            out.push_back(e.get<std::string>());
        }
        return {};
    }

    std::string key(std::string_view k) const {
        return path_.empty() ? std::string(k) : path_ + "." + std::string(k);
    }
    std::string where(std::string_view k) const {
        return "board.json: " +
               (k.empty() ? (path_.empty() ? std::string("(top)") : path_) : key(k)) + ": ";
    }

private:
    const json& j_;
    std::string path_;
    std::vector<std::string>& warnings_;
};

Status checkRotation(int degrees, const std::string& key) {
    if (degrees != 0 && degrees != 90 && degrees != 180 && degrees != 270) {
        return fail(Errc::ParseError, "board.json: " + key + ": " + std::to_string(degrees) +
                                          " is not 0, 90, 180 or 270");
    }
    return {};
}

// Applies a PUPPET_* environment override to a dotted key of the raw JSON.
void applyOverride(json& root, std::string_view key, json value) {
    json* node = &root;
    std::size_t start = 0;
    while (true) {
        const std::size_t dot = key.find('.', start);
        const std::string part(
            key.substr(start, dot == std::string_view::npos ? key.size() - start : dot - start));
        if (dot == std::string_view::npos) {
            (*node)[part] = std::move(value);
            return;
        }
        if (!node->contains(part) || !(*node)[part].is_object()) {
            (*node)[part] = json::object();
        }
        node = &(*node)[part];
        start = dot + 1;
    }
}

// "v4l2, libcamera" -> ["v4l2", "libcamera"]; blanks around names and empty items are dropped.
json splitNames(std::string_view text) {
    json names = json::array();
    while (!text.empty()) {
        const std::size_t comma = text.find(',');
        const std::string_view item = trim(text.substr(0, comma));
        text = comma == std::string_view::npos ? std::string_view() : text.substr(comma + 1);
        if (!item.empty()) {
            names.push_back(std::string(item));
        }
    }
    return names;
}

Result<std::string> expandPath(const std::string& raw, const std::filesystem::path& folder,
                               const Variables& vars, bool resolveRelative) {
    auto e = expand(raw, vars);
    if (!e) {
        return e;
    }
    if (e->empty() || !resolveRelative) {
        return e;
    }
    std::filesystem::path p(*e);
    if (p.is_relative()) {
        p = folder / p;
    }
    return p.lexically_normal().string();
}

}  // namespace

bool parseColor(std::string_view hex, std::array<std::uint8_t, 3>& rgb) {
    if (hex.size() != 7 || hex[0] != '#') {
        return false;
    }
    for (int i = 0; i < 3; ++i) {
        int v = 0;
        for (int k = 0; k < 2; ++k) {
            const char c = hex[static_cast<std::size_t>(1 + 2 * i + k)];
            int d = 0;
            if (c >= '0' && c <= '9') {
                d = c - '0';
            } else if (c >= 'a' && c <= 'f') {
                d = c - 'a' + 10;
            } else if (c >= 'A' && c <= 'F') {
                d = c - 'A' + 10;
            } else {
                return false;
            }
            v = v * 16 + d;
        }
        rgb[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v);
    }
    return true;
}

Result<std::string> expand(std::string_view text, const Variables& vars) {
    std::string out;
    std::size_t i = 0;
    while (i < text.size()) {
        if (text[i] == '$' && i + 1 < text.size() && text[i + 1] == '{') {
            // The matching brace: a default may hold ${...} itself.
            std::size_t close = std::string_view::npos;
            int depth = 0;
            for (std::size_t k = i + 2; k < text.size(); ++k) {
                if (text[k] == '{' && k > 0 && text[k - 1] == '$') {
                    ++depth;
                } else if (text[k] == '}') {
                    if (depth == 0) {
                        close = k;
                        break;
                    }
                    --depth;
                }
            }
            if (close == std::string_view::npos) {
                return fail(Errc::ParseError, "unterminated ${ in \"" + std::string(text) + "\"");
            }
            std::string_view body = text.substr(i + 2, close - i - 2);
            std::string_view name = body;
            std::optional<std::string_view> fallback;
            if (const std::size_t d = body.find(":-"); d != std::string_view::npos) {
                name = body.substr(0, d);
                fallback = body.substr(d + 2);
            }
            std::string value;
            bool found = false;
            if (auto it = vars.find(name); it != vars.end() && !it->second.empty()) {
                value = it->second;
                found = true;
            } else if (const char* env = std::getenv(std::string(name).c_str());
                       env != nullptr && *env != '\0') {
                value = env;
                found = true;
            }
            if (!found) {
                if (!fallback) {
                    return fail(Errc::NotFound, "${" + std::string(name) + "} is not set (in \"" +
                                                    std::string(text) +
                                                    "\"; give a default with ${NAME:-value})");
                }
                auto inner = expand(*fallback, vars);
                if (!inner) {
                    return inner;
                }
                value = *inner;
            }
            out += value;
            i = close + 1;
        } else {
            out += text[i++];
        }
    }
    return out;
}

Result<BoardConfig> parseBoard(std::string_view text, const std::filesystem::path& folder,
                               const Variables& vars) {
    json root;
    try {
        root = json::parse(text.begin(), text.end());
    } catch (const json::parse_error& e) {
        return fail(Errc::ParseError, std::string("board.json: ") + e.what());
    }
    if (!root.is_object()) {
        return fail(Errc::ParseError, "board.json: the top level must be an object");
    }
    for (const PathOverride& o : kPathOverrides) {
        if (const char* v = std::getenv(std::string(o.env).c_str()); v != nullptr && *v != '\0') {
            applyOverride(root, o.key, v);
        }
    }
    for (const PathOverride& o : kBackendOverrides) {
        if (const char* v = std::getenv(std::string(o.env).c_str()); v != nullptr && *v != '\0') {
            json names = splitNames(v);
            if (names.empty()) {
                // Else the board's list would be used and the technician's choice ignored.
                return fail(Errc::ParseError,
                            std::string(o.env) + "=\"" + v + "\" names no backend (e.g. v4l2)");
            }
            applyOverride(root, o.key, std::move(names));
        }
    }

    BoardConfig c;
    c.folder = folder;
    Obj top(root, "", c.warnings);
    PUPPET_TRY(top.check({"board", "description", "assets", "log_file", "display", "camera",
                          "buttons", "touch", "storage", "kiosk"}));
    PUPPET_TRY(top.get("board", c.name));
    PUPPET_TRY(top.get("description", c.description));
    PUPPET_TRY(top.get("assets", c.assets));
    PUPPET_TRY(top.get("log_file", c.logFile));
    if (c.name.empty()) {
        return fail(Errc::ParseError, "board.json: board: the board needs a name");
    }

    if (top.has("display")) {
        Obj d = top.sub("display");
        DisplaySettings& s = c.display;
        PUPPET_TRY(d.check({"backend", "width", "height", "rotation", "refresh_hz", "samples",
                            "anisotropy", "kms"}));
        PUPPET_TRY(d.getList("backend", s.backends));
        PUPPET_TRY(d.get("anisotropy", s.anisotropy));
        PUPPET_TRY(d.get("width", s.width));
        PUPPET_TRY(d.get("height", s.height));
        PUPPET_TRY(d.get("rotation", s.rotation));
        PUPPET_TRY(d.get("refresh_hz", s.refreshHz));
        PUPPET_TRY(d.get("samples", s.samples));
        PUPPET_TRY(checkRotation(s.rotation, "display.rotation"));
        if (s.width < 64 || s.height < 64 || s.width > 8192 || s.height > 8192) {
            return fail(Errc::ParseError, "board.json: display: size " + std::to_string(s.width) +
                                              "x" + std::to_string(s.height) +
                                              " is outside 64..8192 px");
        }
        if (!(s.refreshHz >= 1 && s.refreshHz <= 240)) {
            return fail(Errc::ParseError, "board.json: display.refresh_hz: must be 1..240");
        }
        if (s.samples < 1 || s.samples > 16) {
            return fail(Errc::ParseError, "board.json: display.samples: must be 1..16");
        }
        if (!(s.anisotropy >= 1 && s.anisotropy <= 16)) {
            return fail(Errc::ParseError, "board.json: display.anisotropy: must be 1..16");
        }
        if (d.has("kms")) {
            Obj k = d.sub("kms");
            PUPPET_TRY(k.check({"device", "connector", "mode"}));
            PUPPET_TRY(k.get("device", s.kmsDevice));
            PUPPET_TRY(k.get("connector", s.kmsConnector));
            PUPPET_TRY(k.get("mode", s.kmsMode));
        }
    }
    if (top.has("camera")) {
        Obj d = top.sub("camera");
        CameraSettings& s = c.camera;
        PUPPET_TRY(d.check({"backend", "device", "still", "preview", "preview_fps"}));
        PUPPET_TRY(d.getList("backend", s.backends));
        PUPPET_TRY(d.get("device", s.device));
        PUPPET_TRY(d.get("preview_fps", s.previewFps));
        for (const char* k : {"still", "preview"}) {
            if (!d.has(k)) {
                continue;
            }
            const json& v = d.at(k);
            if (!v.is_array() || v.size() != 2 || !v[0].is_number_integer() ||
                !v[1].is_number_integer() || v[0].get<int>() < 16 || v[1].get<int>() < 16) {
                return fail(Errc::ParseError, d.where(k) + "must be [width, height] in px");
            }
            int& w = std::string_view(k) == "still" ? s.stillWidth : s.previewWidth;
            int& h = std::string_view(k) == "still" ? s.stillHeight : s.previewHeight;
            w = v[0].get<int>();
            h = v[1].get<int>();
        }
        if (!(s.previewFps > 0 && s.previewFps <= 60)) {
            return fail(Errc::ParseError, "board.json: camera.preview_fps: must be in (0, 60]");
        }
    }
    if (top.has("buttons")) {
        Obj d = top.sub("buttons");
        ButtonsSettings& s = c.buttons;
        PUPPET_TRY(d.check({"backend", "chip", "bias", "lines", "debounce_ms", "long_press_ms"}));
        PUPPET_TRY(d.get("bias", s.bias));
        if (s.bias != "as-is" && s.bias != "pull-up" && s.bias != "pull-down" &&
            s.bias != "disabled") {
            return fail(Errc::ParseError, "board.json: buttons.bias: \"" + s.bias +
                                              "\" is not as-is, pull-up, pull-down or disabled");
        }
        PUPPET_TRY(d.getList("backend", s.backends));
        PUPPET_TRY(d.get("chip", s.chip));
        PUPPET_TRY(d.get("debounce_ms", s.debounceMs));
        PUPPET_TRY(d.get("long_press_ms", s.longPressMs));
        if (d.has("lines")) {
            const json& lines = d.at("lines");
            if (!lines.is_object()) {
                return fail(Errc::ParseError,
                            "board.json: buttons.lines: must map button names to lines");
            }
            for (const auto& [name, v] : lines.items()) {
                Obj b = d.child(v, "buttons.lines." + name);
                PUPPET_TRY(b.check({"line", "active_low", "color"}));
                ButtonSettings bs;
                bs.name = name;
                PUPPET_TRY(b.get("line", bs.line));
                PUPPET_TRY(b.get("active_low", bs.activeLow));
                PUPPET_TRY(b.get("color", bs.color));
                std::array<std::uint8_t, 3> rgb{};
                if (!parseColor(bs.color, rgb)) {
                    return fail(Errc::ParseError,
                                b.where("color") + "\"" + bs.color + "\" is not #rrggbb");
                }
                s.buttons.push_back(bs);
            }
        }
        if (s.debounceMs < 0 || s.debounceMs > 500 || s.longPressMs < 100 ||
            s.longPressMs > 10000) {
            return fail(Errc::ParseError,
                        "board.json: buttons: debounce_ms must be 0..500 and long_press_ms "
                        "100..10000");
        }
    }
    if (top.has("touch")) {
        Obj d = top.sub("touch");
        TouchSettings& s = c.touch;
        PUPPET_TRY(d.check({"backend", "device", "name_match", "calibration", "rotation"}));
        PUPPET_TRY(d.getList("backend", s.backends));
        PUPPET_TRY(d.get("device", s.device));
        PUPPET_TRY(d.get("name_match", s.nameMatch));
        PUPPET_TRY(d.get("rotation", s.rotation));
        PUPPET_TRY(checkRotation(s.rotation, "touch.rotation"));
        if (d.has("calibration")) {
            const json& m = d.at("calibration");
            if (!m.is_array() || m.size() != 6) {
                return fail(Errc::ParseError,
                            "board.json: touch.calibration: must be 6 numbers [a b c d e f]");
            }
            for (std::size_t i = 0; i < 6; ++i) {
                if (!m[i].is_number()) {
                    return fail(Errc::ParseError,
                                "board.json: touch.calibration: must be 6 numbers");
                }
                s.calibration[i] = m[i].get<double>();
            }
            // Else the touch driver refuses it later and a working panel does nothing.
            if (auto st = drivers::checkCalibrationMatrix(s.calibration); !st) {
                return fail(Errc::ParseError,
                            "board.json: touch.calibration: " + st.error().message +
                                " (the identity is [1, 0, 0, 0, 1, 0])");
            }
        }
    }
    if (top.has("storage")) {
        Obj d = top.sub("storage");
        PUPPET_TRY(d.check({"gallery", "max_entries", "max_bytes"}, true));
        PUPPET_TRY(d.get("gallery", c.storage.gallery));
        PUPPET_TRY(d.get("max_entries", c.storage.maxEntries));
        PUPPET_TRY(d.get("max_bytes", c.storage.maxBytes));
        if (c.storage.maxEntries < 1) {
            return fail(Errc::ParseError, "board.json: storage.max_entries: must be at least 1");
        }
        // The gallery deletes its oldest characters down to the bounds when it opens: a unit
        // slip ("512" meant as MB, or 0 meant as "no limit") must not empty it.
        if (c.storage.maxBytes < kMinGalleryBytes) {
            return fail(Errc::ParseError,
                        "board.json: storage.max_bytes: " + std::to_string(c.storage.maxBytes) +
                            " is below 16 MiB (" + std::to_string(kMinGalleryBytes) +
                            "); it is in bytes, e.g. 536870912 for 512 MiB");
        }
    }
    if (top.has("kiosk")) {
        Obj d = top.sub("kiosk");
        BehaviourSettings& s = c.kiosk;
        PUPPET_TRY(d.check({"check_screen", "check_timeout_ms", "show_min_ms", "idle_timeout_ms",
                            "scan_timeout_ms", "problem_timeout_ms", "understand_timeout_ms",
                            "auto_capture", "steady_ms", "clip_set", "attract_characters",
                            "confidence", "watchdog_ms", "drawing_px"}));
        PUPPET_TRY(d.get("drawing_px", s.drawingPx));
        // At 2048 a rig's textures (the page, front and back of each feet variant) stay well
        // within what a rig file holds (64 Mpx), so every character saved loads again.
        if (s.drawingPx < 128 || s.drawingPx > 2048) {
            return fail(Errc::ParseError, "board.json: kiosk.drawing_px: must be 128..2048");
        }
        PUPPET_TRY(d.get("check_screen", s.checkScreen));
        PUPPET_TRY(d.get("check_timeout_ms", s.checkTimeoutMs));
        PUPPET_TRY(d.get("show_min_ms", s.showMinMs));
        PUPPET_TRY(d.get("idle_timeout_ms", s.idleTimeoutMs));
        PUPPET_TRY(d.get("scan_timeout_ms", s.scanTimeoutMs));
        PUPPET_TRY(d.get("problem_timeout_ms", s.problemTimeoutMs));
        PUPPET_TRY(d.get("understand_timeout_ms", s.understandTimeoutMs));
        PUPPET_TRY(d.get("auto_capture", s.autoCapture));
        PUPPET_TRY(d.get("steady_ms", s.steadyMs));
        PUPPET_TRY(d.get("clip_set", s.clipSet));
        PUPPET_TRY(d.get("attract_characters", s.attractCharacters));
        PUPPET_TRY(d.get("confidence", s.confidence));
        PUPPET_TRY(d.get("watchdog_ms", s.watchdogMs));
        if (s.checkScreen != "auto" && s.checkScreen != "always" && s.checkScreen != "never") {
            return fail(Errc::ParseError, "board.json: kiosk.check_screen: \"" + s.checkScreen +
                                              "\" is not auto, always or never");
        }
        for (int ms : {s.checkTimeoutMs, s.showMinMs, s.idleTimeoutMs, s.scanTimeoutMs,
                       s.problemTimeoutMs, s.understandTimeoutMs, s.steadyMs}) {
            if (ms < 100 || ms > 3'600'000) {
                return fail(Errc::ParseError,
                            "board.json: kiosk: every *_ms time must be 100..3600000");
            }
        }
        if (s.attractCharacters < 1 || s.attractCharacters > 16) {
            return fail(Errc::ParseError, "board.json: kiosk.attract_characters: must be 1..16");
        }
        if (!(s.confidence >= 0 && s.confidence <= 1)) {
            return fail(Errc::ParseError,
                        "board.json: kiosk.confidence: must be 0..1 (0.6, not 60)");
        }
    }

    // Paths: expand variables, resolve relative to the board folder.
    auto path = [&](std::string& p, const char* key, bool relative) -> Status {
        auto e = expandPath(p, folder, vars, relative);
        if (!e) {
            return fail(e.error().code,
                        std::string("board.json: ") + key + ": " + e.error().message);
        }
        p = *e;
        return {};
    };
    PUPPET_TRY(path(c.assets, "assets", true));
    PUPPET_TRY(path(c.logFile, "log_file", true));
    PUPPET_TRY(path(c.storage.gallery, "storage.gallery", true));
    PUPPET_TRY(path(c.camera.device, "camera.device", false));
    PUPPET_TRY(path(c.touch.device, "touch.device", false));
    PUPPET_TRY(path(c.buttons.chip, "buttons.chip", false));
    PUPPET_TRY(path(c.display.kmsDevice, "display.kms.device", false));
    PUPPET_TRY(path(c.display.kmsConnector, "display.kms.connector", false));
    PUPPET_TRY(path(c.kiosk.clipSet, "kiosk.clip_set", false));
    return c;
}

Result<BoardConfig> loadBoard(const std::filesystem::path& board, const Variables& vars) {
    std::filesystem::path file = board;
    std::error_code ec;
    if (std::filesystem::is_directory(board, ec)) {
        file = board / "board.json";
    }
    std::ifstream in(file, std::ios::binary);
    if (!in) {
        return fail(Errc::NotFound, "no board config at " + file.string());
    }
    std::ostringstream text;
    text << in.rdbuf();
    if (text.str().size() > (1u << 20)) {
        return fail(Errc::TooLarge, file.string() + " is larger than 1 MiB");
    }
    Variables v = vars;
    const std::filesystem::path folder =
        std::filesystem::absolute(file.parent_path().empty() ? "." : file.parent_path(), ec)
            .lexically_normal();
    v.emplace("board", folder.string());
    auto c = parseBoard(text.str(), folder, v);
    if (!c) {
        return fail(c.error().code, file.string() + ": " + c.error().message);
    }
    return c;
}

BoardConfig builtInBoard(const Variables& vars) {
    BoardConfig c;
    c.name = "built-in";
    c.description = "the firmware's own defaults (no board file could be used)";
    const auto prefix = vars.find("install_prefix");
    c.assets =
        (prefix != vars.end() ? prefix->second : std::string("/usr")) + "/share/paper-puppet";
    const char* state = std::getenv("STATE_DIRECTORY");
    c.storage.gallery =
        std::string(state != nullptr && *state == '/' ? state : "/var/lib/paper-puppet") +
        "/gallery";
    // The technician's overrides still hold (one of them may be why no board could be read:
    // the others are kept), taken as they are, without ${...}.
    const auto env = [](std::string_view name) -> const char* {
        const char* v = std::getenv(std::string(name).c_str());
        return v != nullptr && *v != '\0' ? v : nullptr;
    };
    for (const PathOverride& o : kPathOverrides) {
        const char* v = env(o.env);
        if (v == nullptr || std::string_view(v).find("${") != std::string_view::npos) {
            continue;
        }
        std::string* field = o.key == "assets"                  ? &c.assets
                             : o.key == "storage.gallery"       ? &c.storage.gallery
                             : o.key == "camera.device"         ? &c.camera.device
                             : o.key == "touch.device"          ? &c.touch.device
                             : o.key == "buttons.chip"          ? &c.buttons.chip
                             : o.key == "display.kms.device"    ? &c.display.kmsDevice
                             : o.key == "display.kms.connector" ? &c.display.kmsConnector
                             : o.key == "log_file"              ? &c.logFile
                             : o.key == "kiosk.clip_set"        ? &c.kiosk.clipSet
                                                                : nullptr;
        if (field != nullptr) {
            *field = v;
        }
    }
    if (const char* v = env("PUPPET_CAMERA_BACKEND")) {
        std::vector<std::string> names;
        for (const auto& n : splitNames(v)) {
            names.push_back(n.get<std::string>());
        }
        if (!names.empty()) {
            c.camera.backends = std::move(names);
        }
    }
    return c;
}

BoardConfig loadBoardOrFallback(const std::filesystem::path& board,
                                const std::filesystem::path& packagedBoards,
                                std::string_view fallbackName, const Variables& vars,
                                std::vector<std::string>& notes) {
    auto c = loadBoard(board, vars);
    if (c) {
        return std::move(*c);
    }
    notes.push_back(c.error().message);
    std::error_code ec;
    const auto folder = packagedBoards / std::string(fallbackName);
    const bool same = std::filesystem::weakly_canonical(folder, ec) ==
                          std::filesystem::weakly_canonical(board, ec) ||
                      std::filesystem::weakly_canonical(folder / "board.json", ec) ==
                          std::filesystem::weakly_canonical(board, ec);
    BoardConfig fallback;
    bool packaged = false;
    // Never the simulated board: its devices are scripts and its gallery a temporary folder.
    if (!same && fallbackName != "sim" && !fallbackName.empty()) {
        auto p = loadBoard(folder, vars);
        if (p) {
            fallback = std::move(*p);
            packaged = true;
            notes.push_back("running on the packaged board " + folder.string() +
                            " instead; fix the board file and restart the kiosk");
        } else if (p.error().code != Errc::NotFound) {
            notes.push_back(p.error().message);
        }
    }
    if (!packaged) {
        fallback = builtInBoard(vars);
        notes.push_back(
            "running on the built-in defaults instead (no buttons; the first camera, touchscreen "
            "and display found); fix the board file and restart the kiosk");
    }
    // A stand-in, not the technician's board: the gallery is not trimmed to the stand-in's
    // bounds (it deletes its oldest characters down to them when it opens), and the display
    // takes whatever connector is connected (the stand-in's may name another panel).
    fallback.storage.maxEntries = std::numeric_limits<std::size_t>::max();
    fallback.storage.maxBytes = std::numeric_limits<std::uint64_t>::max();
    fallback.display.kmsConnector = "auto";
    notes.push_back("the gallery keeps every character until the board file is fixed");
    return fallback;
}

}  // namespace puppet::firmware
