#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include <puppet/firmware/BoardConfig.hpp>
#include <puppet/testing/ScratchDir.hpp>
#include <puppet/testing/TestData.hpp>

namespace puppet::firmware {
namespace {

Variables vars() {
    return {{"out", "/tmp/out-dir"}, {"build_assets", "/build/assets"}, {"install_prefix", "/usr"}};
}

// Sets (or, with nullptr, unsets) an environment variable for one scope, then restores it.
struct ScopedEnv {
    ScopedEnv(const char* name, const char* value) : name_(name) {
        if (const char* old = std::getenv(name)) {
            old_ = old;
        }
        if (value != nullptr) {
            setenv(name, value, 1);
        } else {
            unsetenv(name);
        }
    }
    ~ScopedEnv() {
        if (old_) {
            setenv(name_, old_->c_str(), 1);
        } else {
            unsetenv(name_);
        }
    }
    ScopedEnv(const ScopedEnv&) = delete;
    ScopedEnv& operator=(const ScopedEnv&) = delete;
    const char* name_;
    std::optional<std::string> old_;
};

// The variables a board reads, unset for a test of the boards' own values.
struct CleanBoardEnv {
    ScopedEnv a{"PUPPET_ASSETS_DIR", nullptr}, b{"PUPPET_GALLERY_DIR", nullptr},
        c{"PUPPET_CAMERA_DEVICE", nullptr}, d{"PUPPET_TOUCH_DEVICE", nullptr},
        e{"PUPPET_GPIO_CHIP", nullptr}, f{"PUPPET_DRM_DEVICE", nullptr},
        g{"PUPPET_DRM_CONNECTOR", nullptr}, h{"PUPPET_LOG_FILE", nullptr},
        i{"PUPPET_CLIP_SET", nullptr}, j{"PUPPET_CAMERA_BACKEND", nullptr},
        k{"STATE_DIRECTORY", nullptr};
};

TEST(BoardConfig, TheShippedBoardsLoad) {
    const CleanBoardEnv clean;
    for (const char* b : {"sim", "rpi5", "x86-kiosk"}) {
        auto c = loadBoard(puppet::testing::sourceDir() / "board" / b, vars());
        ASSERT_TRUE(c) << b << ": " << c.error().message;
        EXPECT_EQ(c->name, b);
        EXPECT_EQ(c->buttons.buttons.size(), 3u) << b;
        for (const char* n : {"play", "next", "turn"}) {
            bool found = false;
            for (const auto& bs : c->buttons.buttons) {
                found = found || bs.name == n;
            }
            EXPECT_TRUE(found) << b << " has no " << n << " button";
        }
    }
}

TEST(BoardConfig, SimRunsOnFakesHeadless) {
    const CleanBoardEnv clean;
    auto c = loadBoard(puppet::testing::sourceDir() / "board" / "sim", vars());
    ASSERT_TRUE(c) << c.error().message;
    EXPECT_EQ(c->display.backends, std::vector<std::string>{"headless"});
    EXPECT_EQ(c->camera.backends, std::vector<std::string>{"script"});
    EXPECT_EQ(c->buttons.backends, std::vector<std::string>{"script"});
    EXPECT_EQ(c->touch.backends, std::vector<std::string>{"script"});
    EXPECT_EQ(c->storage.gallery, "/tmp/out-dir/gallery");
    EXPECT_EQ(c->assets, "/build/assets");
}

TEST(BoardConfig, Rpi5NamesItsHardware) {
    const CleanBoardEnv clean;
    auto c = loadBoard(puppet::testing::sourceDir() / "board" / "rpi5", vars());
    ASSERT_TRUE(c) << c.error().message;
    EXPECT_EQ(c->display.kmsConnector, "DSI-1");
    EXPECT_EQ(c->display.backends.front(), "kms");
    EXPECT_EQ(c->camera.backends.front(), "libcamera");
    EXPECT_EQ(c->buttons.backends.front(), "gpiod");
    EXPECT_EQ(c->buttons.bias, "pull-up");
    EXPECT_EQ(c->touch.backends.front(), "evdev");
    EXPECT_EQ(c->assets, "/usr/share/paper-puppet");
}

TEST(BoardConfig, EveryPathHasAnEnvironmentOverride) {
    const CleanBoardEnv clean;
    ScopedEnv a("PUPPET_GALLERY_DIR", "/data/gallery");
    ScopedEnv b("PUPPET_CAMERA_DEVICE", "/dev/video7");
    ScopedEnv c("PUPPET_TOUCH_DEVICE", "/dev/input/event4");
    ScopedEnv d("PUPPET_GPIO_CHIP", "gpiochip9");
    ScopedEnv e("PUPPET_DRM_DEVICE", "/dev/dri/card2");
    ScopedEnv f("PUPPET_ASSETS_DIR", "/opt/assets");
    auto cfg = loadBoard(puppet::testing::sourceDir() / "board" / "rpi5", vars());
    ASSERT_TRUE(cfg) << cfg.error().message;
    EXPECT_EQ(cfg->storage.gallery, "/data/gallery");
    EXPECT_EQ(cfg->camera.device, "/dev/video7");
    EXPECT_EQ(cfg->touch.device, "/dev/input/event4");
    EXPECT_EQ(cfg->buttons.chip, "gpiochip9");
    EXPECT_EQ(cfg->display.kmsDevice, "/dev/dri/card2");
    EXPECT_EQ(cfg->assets, "/opt/assets");
}

TEST(BoardConfig, CameraBackendFromTheEnvironment) {
    const CleanBoardEnv clean;
    {
        // A USB camera on the Pi: V4L2 before the board's libcamera.
        ScopedEnv e("PUPPET_CAMERA_BACKEND", "v4l2");
        auto c = loadBoard(puppet::testing::sourceDir() / "board" / "rpi5", vars());
        ASSERT_TRUE(c) << c.error().message;
        EXPECT_EQ(c->camera.backends, std::vector<std::string>{"v4l2"});
    }
    {
        ScopedEnv e("PUPPET_CAMERA_BACKEND", " v4l2 ,libcamera,");
        auto c = parseBoard(R"({"board": "t"})", "/b", vars());
        ASSERT_TRUE(c) << c.error().message;
        EXPECT_EQ(c->camera.backends, (std::vector<std::string>{"v4l2", "libcamera"}));
    }
    {
        ScopedEnv e("PUPPET_CAMERA_BACKEND", " , ");
        auto c = parseBoard(R"({"board": "t"})", "/b", vars());
        ASSERT_FALSE(c);
        EXPECT_NE(c.error().message.find("PUPPET_CAMERA_BACKEND"), std::string::npos)
            << c.error().message;
    }
    auto c = loadBoard(puppet::testing::sourceDir() / "board" / "rpi5", vars());
    ASSERT_TRUE(c) << c.error().message;
    EXPECT_EQ(c->camera.backends, (std::vector<std::string>{"libcamera", "v4l2"}));
}

TEST(BoardConfig, StateDirectoryFromSystemd) {
    const CleanBoardEnv clean;
    ScopedEnv s("STATE_DIRECTORY", "/var/lib/paper-puppet-test");
    auto c = loadBoard(puppet::testing::sourceDir() / "board" / "rpi5", vars());
    ASSERT_TRUE(c) << c.error().message;
    EXPECT_EQ(c->storage.gallery, "/var/lib/paper-puppet-test/gallery");
}

TEST(BoardConfig, ExpandsVariablesWithDefaults) {
    const Variables v{{"out", "/o"}};
    EXPECT_EQ(*expand("${out}/g", v), "/o/g");
    EXPECT_EQ(*expand("${PUPPET_SURELY_UNSET_VAR:-/fallback}/x", v), "/fallback/x");
    EXPECT_EQ(*expand("${PUPPET_SURELY_UNSET_VAR:-${out}}", v), "/o");
    EXPECT_EQ(*expand("plain", v), "plain");
    auto missing = expand("${PUPPET_SURELY_UNSET_VAR}", v);
    ASSERT_FALSE(missing);
    EXPECT_NE(missing.error().message.find("PUPPET_SURELY_UNSET_VAR"), std::string::npos);
    EXPECT_FALSE(expand("${out", v));
}

TEST(BoardConfig, RelativePathsAreTheBoardFolders) {
    const CleanBoardEnv clean;
    auto c = parseBoard(R"({"board": "t", "storage": {"gallery": "g"}, "assets": "a"})",
                        "/boards/t", vars());
    ASSERT_TRUE(c) << c.error().message;
    EXPECT_EQ(c->storage.gallery, "/boards/t/g");
    EXPECT_EQ(c->assets, "/boards/t/a");
}

struct Bad {
    const char* json;
    const char* message;  // a part of the error
};

class BoardConfigErrors : public ::testing::TestWithParam<Bad> {};

TEST_P(BoardConfigErrors, SayExactlyWhatIsWrong) {
    auto c = parseBoard(GetParam().json, "/b", vars());
    ASSERT_FALSE(c) << GetParam().json;
    EXPECT_NE(c.error().message.find(GetParam().message), std::string::npos)
        << "got: " << c.error().message;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BoardConfigErrors,
    ::testing::Values(
        Bad{"{", "board.json"}, Bad{"[]", "top level must be an object"},
        Bad{R"({"display": {}})", "board: the board needs a name"},
        Bad{R"({"board": "x", "display": {"rotation": 45}})",
            "display.rotation: 45 is not 0, 90, 180 or 270"},
        Bad{R"({"board": "x", "display": {"width": "wide"}})", "display.width: must be a number"},
        Bad{R"({"board": "x", "display": {"width": 10}})", "outside 64..8192"},
        Bad{R"({"board": "x", "buttons": {"lines": {"play": {"color": "green"}}}})",
            "buttons.lines.play.color: \"green\" is not #rrggbb"},
        Bad{R"({"board": "x", "buttons": {"bias": "up"}})", "buttons.bias"},
        Bad{R"({"board": "x", "touch": {"calibration": [1, 0]}})", "touch.calibration"},
        Bad{R"({"board": "x", "kiosk": {"check_screen": "sometimes"}})",
            "kiosk.check_screen: \"sometimes\" is not auto, always or never"},
        Bad{R"({"board": "x", "kiosk": {"idle_timeout_ms": 5}})", "kiosk"},
        Bad{R"({"board": "x", "storage": {"max_entries": -3}})", "storage.max_entries"},
        Bad{R"({"board": "x", "storage": {"gallery": "${NOPE_NOT_SET_ANYWHERE}"}})",
            "storage.gallery"},
        // A unit slip would have the gallery delete all but its newest character at start.
        Bad{R"({"board": "x", "storage": {"max_bytes": 512}})", "storage.max_bytes: 512 is below"},
        Bad{R"({"board": "x", "storage": {"max_bytes": 0}})", "storage.max_bytes"},
        // 60 meant as a percent: every drawing would go through the check screen.
        Bad{R"({"board": "x", "kiosk": {"confidence": 60}})", "kiosk.confidence: must be 0..1"},
        // Refused later by the touch driver, the panel would do nothing.
        Bad{R"({"board": "x", "touch": {"calibration": [0, 0, 0, 0, 0, 0]}})",
            "touch.calibration: the touch calibration matrix is singular"},
        Bad{R"({"board": "x", "touch": {"calibration": [1, 2, 0, 2, 4, 0]}})", "singular"},
        // Not narrowed to 100 (4294967396 mod 2^32) and passed as valid.
        Bad{R"({"board": "x", "kiosk": {"idle_timeout_ms": 4294967396}})",
            "kiosk.idle_timeout_ms: is too large"},
        Bad{R"({"board": "x", "kiosk": {"idle_timeout_ms": -4294967196}})",
            "kiosk.idle_timeout_ms: is out of range"},
        Bad{R"({"board": "x", "buttons": {"debounce_ms": 2147483648}})",
            "buttons.debounce_ms: is too large"},
        Bad{R"({"board": "x", "display": {"samples": 0}})", "display.samples: must be 1..16"},
        Bad{R"({"board": "x", "display": {"anisotropy": 100}})", "display.anisotropy"}));

TEST(BoardConfig, ABoardThatLeavesOutTheConfidenceGetsTheOneThePackagedBoardsUse) {
    // The guides give 0.3 as the default; the built-in 0.6 sent every real drawing (their
    // confidence is 0.1 to 0.5) to the check screen on a board that left the key out.
    const CleanBoardEnv clean;
    auto bare = parseBoard(R"({"board": "x"})", "/b", vars());
    ASSERT_TRUE(bare) << bare.error().message;
    for (const char* b : {"sim", "rpi5", "x86-kiosk"}) {
        auto c = loadBoard(puppet::testing::sourceDir() / "board" / b, vars());
        ASSERT_TRUE(c) << b << ": " << c.error().message;
        EXPECT_DOUBLE_EQ(c->kiosk.confidence, bare->kiosk.confidence) << b;
    }
    EXPECT_DOUBLE_EQ(bare->kiosk.confidence, 0.3);
}

TEST(BoardConfig, UnknownKeysAreWarningsNamingTheKey) {
    // A key from a newer firmware (met after a rollback) or a misspelt one: the rest of the
    // board is used, and the warning names the key for the staff screen.
    auto c = parseBoard(
        R"({"board": "x", "displya": {}, "kiosk": {"new_thing": 1, "confidence": 0.5},
            "buttons": {"lines": {"play": {"line": "GPIO17", "glow": true}}}})",
        "/b", vars());
    ASSERT_TRUE(c) << c.error().message;
    EXPECT_DOUBLE_EQ(c->kiosk.confidence, 0.5);
    ASSERT_EQ(c->warnings.size(), 3u);
    EXPECT_NE(c->warnings[0].find("displya: unknown key"), std::string::npos) << c->warnings[0];
    std::string all;
    for (const auto& w : c->warnings) {
        all += w + "\n";
    }
    EXPECT_NE(all.find("kiosk.new_thing: unknown key"), std::string::npos) << all;
    EXPECT_NE(all.find("buttons.lines.play.glow: unknown key"), std::string::npos) << all;
    auto clean = loadBoard(puppet::testing::sourceDir() / "board" / "rpi5", vars());
    ASSERT_TRUE(clean);
    EXPECT_TRUE(clean->warnings.empty()) << clean->warnings.front();
}

class BoardFallback : public ::testing::Test {
protected:
    void SetUp() override { std::filesystem::create_directories(dir_ / "custom"); }
    std::filesystem::path write(const std::string& text) {
        std::ofstream(dir_ / "custom" / "board.json") << text;
        return dir_ / "custom";
    }
    std::filesystem::path packaged() const { return puppet::testing::sourceDir() / "board"; }
    CleanBoardEnv clean_;
    const puppet::testing::ScratchDir dir_{"puppet-board-fallback"};
};

TEST_F(BoardFallback, AGoodBoardIsUsedAsItIs) {
    std::vector<std::string> notes;
    const BoardConfig c =
        loadBoardOrFallback(packaged() / "sim", packaged(), "rpi5", vars(), notes);
    EXPECT_EQ(c.name, "sim");
    EXPECT_TRUE(notes.empty()) << notes.front();
}

TEST_F(BoardFallback, ABrokenBoardRunsOnThisMachinesPackagedBoardWithTheGalleryKept) {
    // The technician's copy of the Pi's board, keeping 200 characters, with a value out of range.
    std::ifstream in(packaged() / "rpi5" / "board.json");
    std::ostringstream read;
    read << in.rdbuf();
    std::string text = read.str();
    for (const auto& [from, to] :
         {std::pair<std::string, std::string>{"\"rotation\": 0,", "\"rotation\": 45,"},
          {"\"max_entries\": 48,", "\"max_entries\": 200,"}}) {
        ASSERT_NE(text.find(from), std::string::npos) << from;
        text.replace(text.find(from), from.size(), to);
    }
    std::vector<std::string> notes;
    const BoardConfig c = loadBoardOrFallback(write(text), packaged(), "rpi5", vars(), notes);
    EXPECT_EQ(c.name, "rpi5");
    EXPECT_EQ(c.buttons.buttons.size(), 3u);
    // A stand-in: the gallery must not be trimmed to the stand-in's 48 (it deletes the oldest
    // characters down to its bounds when it opens), and any connected panel is used.
    EXPECT_EQ(c.storage.maxEntries, std::numeric_limits<std::size_t>::max());
    EXPECT_EQ(c.storage.maxBytes, std::numeric_limits<std::uint64_t>::max());
    EXPECT_EQ(c.display.kmsConnector, "auto");
    ASSERT_EQ(notes.size(), 3u);
    EXPECT_NE(notes[0].find("display.rotation: 45"), std::string::npos) << notes[0];
    EXPECT_NE(notes[1].find("packaged board"), std::string::npos) << notes[1];
    EXPECT_NE(notes[2].find("keeps every character"), std::string::npos) << notes[2];
}

TEST_F(BoardFallback, TheSimulatedBoardIsNeverAStandIn) {
    std::vector<std::string> notes;
    const BoardConfig c = loadBoardOrFallback(write(R"({"board": "sim", "kiosk": {},})"),
                                              packaged(), "sim", vars(), notes);
    EXPECT_EQ(c.name, "built-in");  // not the scripted devices and the temporary gallery
    ASSERT_GE(notes.size(), 2u);
    EXPECT_NE(notes[0].find("board.json"), std::string::npos) << notes[0];
}

TEST_F(BoardFallback, AMisspeltStorageBoundIsAnErrorNotADefaultThatTrims) {
    // "max_entires": 200 ignored would leave the default 48, and the gallery would delete the
    // rest at open.
    auto c = parseBoard(R"({"board": "x", "storage": {"max_entires": 200}})", "/b", vars());
    ASSERT_FALSE(c);
    EXPECT_NE(c.error().message.find("storage.max_entires: unknown key"), std::string::npos)
        << c.error().message;
}

TEST_F(BoardFallback, WithNothingPackagedTheBuiltInDefaultsRunWithTheOverrides) {
    ScopedEnv s("STATE_DIRECTORY", "/var/lib/pp-test");
    ScopedEnv g("PUPPET_GALLERY_DIR", "/data/gallery");
    ScopedEnv k("PUPPET_DRM_CONNECTOR", "HDMI-A-1");
    ScopedEnv b("PUPPET_CAMERA_BACKEND", "v4l2");
    ScopedEnv l("PUPPET_LOG_FILE", "${LOGS_DIRECTORY}/kiosk.log");  // unexpandable: left out
    std::vector<std::string> notes;
    const BoardConfig c =
        loadBoardOrFallback(dir_ / "missing", dir_ / "no-boards", "rpi5", vars(), notes);
    EXPECT_EQ(c.name, "built-in");
    EXPECT_TRUE(c.buttons.buttons.empty());
    EXPECT_EQ(c.storage.gallery, "/data/gallery");
    EXPECT_EQ(c.camera.backends, std::vector<std::string>{"v4l2"});
    EXPECT_EQ(c.display.kmsConnector, "auto");  // a stand-in takes any connected panel
    EXPECT_TRUE(c.logFile.empty());
    EXPECT_EQ(c.assets, "/usr/share/paper-puppet");
    ASSERT_EQ(notes.size(), 3u);
    EXPECT_NE(notes[0].find("no board config at"), std::string::npos) << notes[0];
    EXPECT_NE(notes[1].find("built-in defaults"), std::string::npos) << notes[1];
    const ScopedEnv unset("PUPPET_GALLERY_DIR", nullptr);
    EXPECT_EQ(builtInBoard(vars()).storage.gallery, "/var/lib/pp-test/gallery");
}

TEST_F(BoardFallback, ABrokenPackagedBoardIsNotTriedTwice) {
    // The packaged folder itself is what failed: straight to the built-in defaults.
    std::filesystem::create_directories(dir_ / "boards" / "rpi5");
    std::ofstream(dir_ / "boards" / "rpi5" / "board.json") << R"({"board": "rpi5", "kiosk": 3})";
    std::vector<std::string> notes;
    const BoardConfig c =
        loadBoardOrFallback(dir_ / "boards" / "rpi5", dir_ / "boards", "rpi5", vars(), notes);
    EXPECT_EQ(c.name, "built-in");
    ASSERT_EQ(notes.size(), 3u) << notes[0];
    EXPECT_NE(notes[0].find("kiosk"), std::string::npos) << notes[0];
}

TEST(BoardConfig, MissingFileIsNotFound) {
    auto c = loadBoard("/no/such/board", vars());
    ASSERT_FALSE(c);
    EXPECT_EQ(c.error().code, Errc::NotFound);
}

TEST(BoardConfig, Colors) {
    std::array<std::uint8_t, 3> rgb{};
    ASSERT_TRUE(parseColor("#34b24A", rgb));
    EXPECT_EQ(rgb[0], 0x34);
    EXPECT_EQ(rgb[1], 0xb2);
    EXPECT_EQ(rgb[2], 0x4a);
    EXPECT_FALSE(parseColor("34b24a", rgb));
    EXPECT_FALSE(parseColor("#34b24", rgb));
    EXPECT_FALSE(parseColor("#34b24g", rgb));
}

}  // namespace
}  // namespace puppet::firmware
