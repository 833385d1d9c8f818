#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include <puppet/firmware/BoardConfig.hpp>
#include <puppet/testing/TestData.hpp>

namespace puppet::firmware {
namespace {

Variables vars() {
    return {{"out", "/tmp/out-dir"}, {"build_assets", "/build/assets"}, {"install_prefix", "/usr"}};
}

// Sets an environment variable for one scope.
struct ScopedEnv {
    ScopedEnv(const char* name, const char* value) : name_(name) { setenv(name, value, 1); }
    ~ScopedEnv() { unsetenv(name_); }
    const char* name_;
};

TEST(BoardConfig, TheShippedBoardsLoad) {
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
        Bad{R"({"board": "x", "displya": {}})", "displya: unknown key"},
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
            "storage.gallery"}));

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
