// Tests on the real devices (label hw). Each exits 77 ("skipped" for CTest) before any test logic
// when its device is absent, saying what is missing; every path has an environment override:
//   PUPPET_CAMERA_DEVICE (/dev/videoN), PUPPET_GPIO_CHIP (gpiochipN), PUPPET_GPIO_LINES
//   ("capture=17,next=27"), PUPPET_TOUCH_DEVICE (/dev/input/eventN).

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <puppet/drivers/Buttons.hpp>
#include <puppet/drivers/Camera.hpp>
#include <puppet/drivers/Touch.hpp>

#if PUPPET_HAVE_V4L2
#include <puppet/drivers/V4l2Camera.hpp>
#endif
#if PUPPET_HAVE_LIBCAMERA
#include <puppet/drivers/LibcameraCamera.hpp>
#endif
#if PUPPET_HAVE_GPIOD
#include <puppet/drivers/GpiodButtons.hpp>
#endif
#if PUPPET_HAVE_EVDEV
#include <puppet/drivers/EvdevTouch.hpp>
#endif

namespace puppet::drivers {
namespace {

using namespace std::chrono_literals;

[[noreturn]] void skip(const std::string& what) {
    std::fprintf(stderr, "SKIPPED: %s\n", what.c_str());
    std::fflush(stderr);
    std::exit(77);
}

std::string env(const char* name, const std::string& fallback = "") {
    const char* v = std::getenv(name);
    return v && *v ? v : fallback;
}

std::vector<std::string> nodes(const std::string& folder, const std::string& prefix) {
    std::vector<std::string> out;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(folder, ec)) {
        if (e.path().filename().string().rfind(prefix, 0) == 0) {
            out.push_back(e.path().string());
        }
    }
    std::sort(out.begin(), out.end());
    return out;
}

// Runs the loop until `done` or the timeout; false on timeout.
bool runUntil(EventLoop& loop, const std::function<bool()>& done, Duration timeout) {
    const Instant end = loop.now() + timeout;
    while (!done()) {
        if (loop.now() >= end) {
            return false;
        }
        if (!loop.runOnce(end - loop.now())) {
            return false;
        }
    }
    return true;
}

TEST(V4l2Hw, RealCameraStreamsAPreviewAndTakesAFullResolutionStill) {
#if !PUPPET_HAVE_V4L2
    skip("built without V4L2");
#else
    const std::string device = env("PUPPET_CAMERA_DEVICE");
    if (device.empty() ? nodes("/dev", "video").empty() : !std::filesystem::exists(device)) {
        skip("no V4L2 camera: " + (device.empty() ? "no /dev/video*" : device + " is absent") +
             " (set PUPPET_CAMERA_DEVICE)");
    }
    EventLoop loop;
    V4l2CameraConfig config;
    config.device = device;
    // A Pi 5 always has /dev/video* nodes (its ISP, its decoder): none of them a camera.
    std::unique_ptr<V4l2Camera> opened;
    try {
        opened = std::make_unique<V4l2Camera>(loop, config);
    } catch (const std::exception& e) {
        if (!device.empty()) {
            throw;
        }
        skip(std::string("no V4L2 camera among /dev/video*: ") + e.what() +
             " (set PUPPET_CAMERA_DEVICE)");
    }
    V4l2Camera& camera = *opened;
    int frames = 0;
    cv::Size previewSize;
    camera.setFrameHandler([&](const Frame& f) {
        ++frames;
        previewSize = f.bgr.size();
    });
    ASSERT_TRUE(camera.startPreview());
    ASSERT_TRUE(runUntil(
        loop, [&] { return frames >= 5; }, 10s))
        << camera.description();
    EXPECT_EQ(previewSize.width, camera.previewMode().width);
    std::optional<Result<Frame>> still;
    ASSERT_TRUE(camera.captureStill([&](Result<Frame> r) { still = std::move(r); }));
    ASSERT_TRUE(runUntil(
        loop, [&] { return still.has_value(); }, 15s));
    ASSERT_TRUE(*still) << still->error().message;
    EXPECT_EQ((*still)->bgr.cols, camera.stillMode().width);
    EXPECT_GE((*still)->bgr.cols, previewSize.width);
    std::printf("%s: preview %dx%d, still %dx%d\n", camera.description().c_str(), previewSize.width,
                previewSize.height, (*still)->bgr.cols, (*still)->bgr.rows);
#endif
}

TEST(LibcameraHw, CameraModuleTakesAStill) {
#if !PUPPET_HAVE_LIBCAMERA
    skip("built without libcamera");
#else
    const auto cameras = LibcameraCamera::listCameras();
    if (cameras.empty()) {
        skip("libcamera lists no cameras");
    }
    EventLoop loop;
    LibcameraCamera camera(loop, LibcameraConfig{});
    int frames = 0;
    camera.setFrameHandler([&](const Frame&) { ++frames; });
    ASSERT_TRUE(camera.startPreview());
    ASSERT_TRUE(runUntil(
        loop, [&] { return frames >= 5; }, 10s))
        << camera.description();
    std::optional<Result<Frame>> still;
    ASSERT_TRUE(camera.captureStill([&](Result<Frame> r) { still = std::move(r); }));
    ASSERT_TRUE(runUntil(
        loop, [&] { return still.has_value(); }, 15s));
    ASSERT_TRUE(*still) << still->error().message;
    EXPECT_GT((*still)->bgr.cols, 0);
#endif
}

TEST(GpioHw, ButtonLinesOfTheBoardCanBeRequested) {
#if !PUPPET_HAVE_GPIOD
    skip("built without libgpiod");
#else
    const std::string chip = env("PUPPET_GPIO_CHIP");
    if (chip.empty() ? nodes("/dev", "gpiochip").empty()
                     : !std::filesystem::exists(chip.front() == '/' ? chip : "/dev/" + chip)) {
        skip("no GPIO chip: " + (chip.empty() ? "no /dev/gpiochip*" : chip + " is absent") +
             " (set PUPPET_GPIO_CHIP and PUPPET_GPIO_LINES)");
    }
    GpioButtonsConfig config;
    config.chip = chip.empty() ? nodes("/dev", "gpiochip").front() : chip;
    // "name=line,name=line"
    const std::string lines = env("PUPPET_GPIO_LINES", "capture=17");
    std::size_t pos = 0;
    while (pos < lines.size()) {
        const auto end = std::min(lines.find(',', pos), lines.size());
        const std::string item = lines.substr(pos, end - pos);
        const auto eq = item.find('=');
        config.buttons.push_back(ButtonLine{
            item.substr(0, eq), eq == std::string::npos ? item : item.substr(eq + 1), true});
        pos = end + 1;
    }
    EventLoop loop;
    GpiodButtons buttons(loop, config);
    EXPECT_FALSE(buttons.names().empty());
    for (const auto& p : buttons.problems()) {
        std::printf("problem: %s\n", p.c_str());
    }
    // Released at rest.
    for (std::size_t i = 0; i < buttons.names().size(); ++i) {
        EXPECT_FALSE(buttons.pressed(i)) << buttons.names()[i] << " reads pressed at rest";
    }
#endif
}

TEST(EvdevTouchHw, TouchscreenIsFoundAndDescribed) {
#if !PUPPET_HAVE_EVDEV
    skip("built without libevdev");
#else
    const std::string device = env("PUPPET_TOUCH_DEVICE");
    if (device.empty() ? nodes("/dev/input", "event").empty() : !std::filesystem::exists(device)) {
        skip("no evdev touchscreen: " +
             (device.empty() ? "no /dev/input/event*" : device + " is absent") +
             " (set PUPPET_TOUCH_DEVICE)");
    }
    EvdevTouchConfig config;
    config.device = device;
    auto opener = makeEvdevOpener(config);
    auto opened = opener->open();
    if (!opened && device.empty()) {
        skip("input devices exist but none is a touchscreen: " + opened.error().message);
    }
    ASSERT_TRUE(opened) << opened.error().message;
    EXPECT_GT(opened->caps.x.maximum, opened->caps.x.minimum);
    EXPECT_GE(opened->caps.slots, 1);
    std::printf("%s: '%s', %d slots, x %d..%d, y %d..%d\n", opened->path.c_str(),
                opened->caps.name.c_str(), opened->caps.slots, opened->caps.x.minimum,
                opened->caps.x.maximum, opened->caps.y.minimum, opened->caps.y.maximum);
    if (opened->query) {
        MtSnapshot s;
        s.slots.resize(static_cast<std::size_t>(opened->caps.slots));
        EXPECT_TRUE(opened->query->query(s)) << "EVIOCGMTSLOTS failed";
    }
#endif
}

}  // namespace
}  // namespace puppet::drivers
