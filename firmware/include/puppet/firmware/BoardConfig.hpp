#pragma once

// A board's configuration: board/<name>/board.json (format in firmware/README.md). It names the
// driver of every device kind (with a fallback chain that ends in null/headless, so the kiosk
// always starts), the device paths, the GPIO lines of the buttons, the display connector and
// rotation, the touch calibration, the gallery folder and the kiosk's behaviour.
//
// Every path can be overridden by an environment variable (kPathOverrides lists them), and so
// can the camera's backend list (kBackendOverrides). A path string may use ${VAR} or
// ${VAR:-default}, where VAR is an environment variable or one of the built-in variables: board
// (the board folder), out (the --out folder, or a temporary one), build_assets (the build tree's
// generated assets), install_prefix. Relative paths are relative to the board folder.

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <puppet/base/Result.hpp>

namespace puppet::firmware {

struct DisplaySettings {
    std::vector<std::string> backends{"kms", "headless"};  // tried in order, then null
    int width = 800;  // physical px (headless, null; KMS uses its mode)
    int height = 480;
    int rotation = 0;  // degrees clockwise, 0/90/180/270
    double refreshHz = 60;
    int samples = 4;       // multisampling (smooth edges); 1 where it is slow (software GL)
    float anisotropy = 4;  // texture filtering of the stage floor; 1 where it is slow
    std::string kmsDevice = "auto";     // "/dev/dri/card1" or auto
    std::string kmsConnector = "auto";  // "DSI-1", "HDMI-A-1", auto
    std::string kmsMode = "preferred";
};

struct CameraSettings {
    std::vector<std::string> backends{"libcamera", "v4l2"};  // then null
    std::string device;     // V4L2 node ("/dev/video0", "/dev/v4l/by-id/..."), libcamera id
    int stillWidth = 4032;  // largest still wanted, px
    int stillHeight = 3024;
    int previewWidth = 640;
    int previewHeight = 480;
    double previewFps = 10;
};

struct ButtonSettings {
    std::string name;  // play, next, turn
    std::string line;  // GPIO line name or offset
    bool activeLow = true;
    std::string color = "#34b24a";  // the cap's colour: the screen shows the same colour
};

struct ButtonsSettings {
    std::vector<std::string> backends{"gpiod"};  // then null
    std::string chip = "gpiochip0";
    std::string bias = "as-is";  // as-is, pull-up, pull-down, disabled
    std::vector<ButtonSettings> buttons;
    int debounceMs = 20;
    int longPressMs = 800;
};

struct TouchSettings {
    std::vector<std::string> backends{"evdev"};  // then null
    std::string device;     // empty: the first direct-touch device whose name matches
    std::string nameMatch;  // e.g. "ft5x06", "Goodix"
    std::array<double, 6> calibration{1, 0, 0, 0, 1, 0};  // libinput matrix, normalised units
    int rotation = 0;                                     // degrees, like the display
};

// The smallest storage.max_bytes accepted: a few characters' worth.
inline constexpr std::uint64_t kMinGalleryBytes = 16ull << 20;

struct StorageSettings {
    std::string gallery = "/var/lib/paper-puppet/gallery";
    std::size_t maxEntries = 48;
    std::uint64_t maxBytes = 512ull << 20;
};

// What the kiosk does (times in milliseconds).
struct BehaviourSettings {
    std::string checkScreen = "auto";   // auto: only when unsure; always; never
    int checkTimeoutMs = 8000;          // Check goes on to Show by itself
    int showMinMs = 12000;              // a show runs at least this long
    int idleTimeoutMs = 30000;          // no input for this long: back to Attract
    int scanTimeoutMs = 45000;          // Scan without a page: back to Attract
    int problemTimeoutMs = 12000;       // a problem picture goes back by itself
    int understandTimeoutMs = 30000;    // a photo still being understood: a problem picture
    bool autoCapture = true;            // a steady page in Scan captures by itself
    int steadyMs = 1200;                // how long the page must stay still
    std::string clipSet = "all";        // "all" or a file name stem prefix ("dance", "walk")
    std::size_t attractCharacters = 5;  // gallery characters dancing in Attract
    double confidence = 0.3;            // understanding below this shows Check first
    int drawingPx = 640;  // the drawing's longer side in the rig (screen scale), 128..2048
    int watchdogMs = 0;   // 0: from systemd (WATCHDOG_USEC), else this
};

struct BoardConfig {
    std::string name;
    std::string description;
    std::filesystem::path folder;  // where board.json was read
    std::string assets;            // folder with clips/ and the demo drawing
    std::string logFile;           // empty: the journal (or stderr)
    DisplaySettings display;
    CameraSettings camera;
    ButtonsSettings buttons;
    TouchSettings touch;
    StorageSettings storage;
    BehaviourSettings kiosk;
    // What was read but not used (unknown keys), for the log and the staff screen.
    std::vector<std::string> warnings;
};

// The environment variables that override a path, and the key each overrides.
struct PathOverride {
    std::string_view env;
    std::string_view key;  // dotted JSON key in board.json
};
inline constexpr std::array<PathOverride, 9> kPathOverrides{{
    {"PUPPET_ASSETS_DIR", "assets"},
    {"PUPPET_GALLERY_DIR", "storage.gallery"},
    {"PUPPET_CAMERA_DEVICE", "camera.device"},
    {"PUPPET_TOUCH_DEVICE", "touch.device"},
    {"PUPPET_GPIO_CHIP", "buttons.chip"},
    {"PUPPET_DRM_DEVICE", "display.kms.device"},
    {"PUPPET_DRM_CONNECTOR", "display.kms.connector"},
    {"PUPPET_LOG_FILE", "log_file"},
    {"PUPPET_CLIP_SET", "kiosk.clip_set"},
}};

// The environment variables that replace a backend list: comma-separated names, e.g. "v4l2" for
// a USB camera on a board whose libcamera would claim it first.
inline constexpr std::array<PathOverride, 1> kBackendOverrides{{
    {"PUPPET_CAMERA_BACKEND", "camera.backend"},
}};

// Built-in ${...} variables (the environment is consulted for every other name).
using Variables = std::map<std::string, std::string, std::less<>>;

// Expands ${NAME} and ${NAME:-default}. Unknown names without a default are an error.
Result<std::string> expand(std::string_view text, const Variables& vars);

// Reads `board` (a folder holding board.json, or the json file itself), applies the environment
// overrides and expands every path. Errors name the key, e.g. "board.json: display.rotation: 45
// is not 0, 90, 180 or 270", or the variable of a backend override that names no backend.
Result<BoardConfig> loadBoard(const std::filesystem::path& board, const Variables& vars);

// The board the kiosk starts on. A board file that cannot be used (a typo, a value out of range,
// an unset ${VAR}) must not leave a black screen and a restart loop: then the packaged board of
// the name the file gives (packagedBoards/<name>), else the packaged `fallbackName`, else the
// built-in defaults (builtInBoard) are used. Each step's reason is appended to `notes`, for
// the log and the staff screen.
BoardConfig loadBoardOrFallback(const std::filesystem::path& board,
                                const std::filesystem::path& packagedBoards,
                                std::string_view fallbackName, const Variables& vars,
                                std::vector<std::string>& notes);

// The firmware's own defaults: every device found by scanning, no buttons (none can be
// guessed), the gallery in $STATE_DIRECTORY (or /var/lib/paper-puppet), the installed assets.
BoardConfig builtInBoard(const Variables& vars);

// The same from JSON text (folder: the board folder relative paths resolve against).
Result<BoardConfig> parseBoard(std::string_view json, const std::filesystem::path& folder,
                               const Variables& vars);

// "#rrggbb" -> {r, g, b}; false if malformed.
bool parseColor(std::string_view hex, std::array<std::uint8_t, 3>& rgb);

}  // namespace puppet::firmware
