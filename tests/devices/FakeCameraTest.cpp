#include <chrono>
#include <optional>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/drivers/Camera.hpp>
#include <puppet/drivers/FakeCamera.hpp>
#include <puppet/testing/TestData.hpp>

#if PUPPET_HAVE_LIBCAMERA
#include <puppet/drivers/LibcameraCamera.hpp>
#endif

namespace puppet::drivers {
namespace {

using namespace std::chrono_literals;

class FakeCameraTest : public ::testing::Test {
protected:
    void start(FakeCamera& cam) {
        cam.setFrameHandler([this](const Frame& f) { frames_.push_back(f.bgr.clone()); });
        cam.setStatusHandler([this](const DeviceEvent& e) { events_.push_back(e); });
    }
    std::vector<DeviceEventKind> kinds() const {
        std::vector<DeviceEventKind> k;
        for (const auto& e : events_) {
            k.push_back(e.kind);
        }
        return k;
    }
    FakeClock clock_;
    EventLoop loop_{clock_};
    std::vector<cv::Mat> frames_;
    std::vector<DeviceEvent> events_;
};

TEST_F(FakeCameraTest, FramesFromAFolderOfRealImagesAtThePreviewSize) {
    PUPPET_REQUIRE_DATA(folder, "animated-drawings/characters/char4");
    FakeCameraConfig config;
    config.source = folder.string();
    config.fps = 10;
    FakeCamera cam(loop_, config);
    start(cam);
    EXPECT_EQ(cam.imageCount(), 4u);  // joint_overlay, mask, original_img, texture
    EXPECT_NE(cam.description().find("4 images"), std::string::npos);
    ASSERT_TRUE(cam.startPreview());
    ASSERT_TRUE(runFakeTime(loop_, clock_, 1050ms));
    EXPECT_EQ(frames_.size(), 10u);  // 10 fps
    ASSERT_FALSE(frames_.empty());
    // texture.png is 216x475: fitted into 640x480, aspect kept, even sizes.
    EXPECT_LE(frames_[0].cols, 640);
    EXPECT_LE(frames_[0].rows, 480);
    EXPECT_EQ(frames_[0].cols % 2, 0);
    cam.stopPreview();
    ASSERT_TRUE(runFakeTime(loop_, clock_, 1s));
    EXPECT_EQ(frames_.size(), 10u);
}

TEST_F(FakeCameraTest, StillIsTheFullImageAndTheNextDrawingFollows) {
    PUPPET_REQUIRE_DATA(photo, "animated-drawings/drawings/garlic.png");
    cv::Mat a = cv::imread(photo.string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(a.empty());
    cv::Mat b(600, 800, CV_8UC3, cv::Scalar(255, 255, 255));
    FakeCamera cam(loop_, {a, b}, FakeCameraConfig{});
    start(cam);
    ASSERT_TRUE(cam.startPreview());
    std::optional<Result<Frame>> still;
    ASSERT_TRUE(cam.captureStill([&](Result<Frame> r) { still = std::move(r); }));
    ASSERT_TRUE(runFakeTime(loop_, clock_, 200ms));
    ASSERT_TRUE(still && *still);
    EXPECT_EQ((*still)->bgr.size(), a.size());
    EXPECT_GT(cv::PSNR((*still)->bgr, a), 33.0);
    EXPECT_EQ(cam.currentImage(), 1u);
    frames_.clear();
    ASSERT_TRUE(runFakeTime(loop_, clock_, 200ms));
    ASSERT_FALSE(frames_.empty());
    EXPECT_EQ(frames_.back().size(), cv::Size(640, 480));  // 800x600 fitted
}

TEST_F(FakeCameraTest, FaultsOnDemand) {
    cv::Mat page(480, 640, CV_8UC3, cv::Scalar(230, 230, 230));
    cv::rectangle(page, {100, 100}, {500, 400}, cv::Scalar(20, 20, 200), 8);
    FakeCameraConfig config;
    config.fps = 10;
    config.frameTimeout = 1s;
    FakeCamera cam(loop_, {page}, config);
    start(cam);
    ASSERT_TRUE(cam.startPreview());
    cam.corruptNextFrame();
    ASSERT_TRUE(runFakeTime(loop_, clock_, 100ms));
    cam.blankNextFrame();
    ASSERT_TRUE(runFakeTime(loop_, clock_, 100ms));
    ASSERT_EQ(frames_.size(), 1u);
    EXPECT_LT(cv::norm(frames_[0], cv::NORM_INF), 8.0);  // the blank frame (JPEG noise aside)
    ASSERT_TRUE(runFakeTime(loop_, clock_, 10s));        // reports are 10 s apart at most
    cam.truncateNextFrame();
    ASSERT_TRUE(runFakeTime(loop_, clock_, 100ms));
    ASSERT_EQ(kinds(),
              (std::vector<DeviceEventKind>{DeviceEventKind::Dropped, DeviceEventKind::Dropped}));
    EXPECT_NE(events_[0].message.find("damaged headers"), std::string::npos) << events_[0].message;
    EXPECT_NE(events_[1].message.find("truncated"), std::string::npos);
    EXPECT_EQ(cam.stats().dropped, 2u);
    ASSERT_TRUE(runFakeTime(loop_, clock_, 10s));  // good frames

    // A camera sending only damaged frames: reported at once, then once per 10 s with the
    // count, not 10 lines a second.
    const auto dropped = [&] {
        return std::count_if(events_.begin(), events_.end(), [](const DeviceEvent& e) {
            return e.kind == DeviceEventKind::Dropped;
        });
    };
    const auto droppedBefore = dropped();
    for (int i = 0; i < 105; ++i) {  // 10.5 s at 10 fps
        cam.corruptNextFrame();
        ASSERT_TRUE(runFakeTime(loop_, clock_, 100ms));
    }
    EXPECT_EQ(cam.stats().dropped, 2u + 105u);
    EXPECT_EQ(dropped(), droppedBefore + 2);
    EXPECT_NE(events_.back().message.find("100 camera frames skipped since the last report"),
              std::string::npos)
        << events_.back().message;
    frames_.clear();
    ASSERT_TRUE(runFakeTime(loop_, clock_, 10s));
    EXPECT_GT(frames_.size(), 90u);
    // Every other frame damaged: still once per 10 s, though each good frame ends a run.
    const auto alternating = dropped();
    for (int i = 0; i < 50; ++i) {  // 10 s
        cam.corruptNextFrame();
        ASSERT_TRUE(runFakeTime(loop_, clock_, 200ms));
    }
    EXPECT_EQ(dropped(), alternating + 1);
    events_.clear();

    cam.stall();
    ASSERT_TRUE(runFakeTime(loop_, clock_, 1050ms));
    EXPECT_EQ(kinds().back(), DeviceEventKind::Timeout);
    cam.resume();
    const std::size_t before = frames_.size();
    ASSERT_TRUE(runFakeTime(loop_, clock_, 100ms));
    EXPECT_EQ(frames_.size(), before + 1);
    EXPECT_GT(cv::PSNR(frames_.back(), page), 30.0);

    std::optional<Result<Frame>> still;
    ASSERT_TRUE(cam.captureStill([&](Result<Frame> r) { still = std::move(r); }));
    cam.disconnect();
    EXPECT_EQ(kinds().back(), DeviceEventKind::Disconnected);
    ASSERT_TRUE(still);
    EXPECT_FALSE(*still);
    EXPECT_FALSE(cam.connected());
    EXPECT_FALSE(cam.startPreview());
    const std::size_t whileGone = frames_.size();
    ASSERT_TRUE(runFakeTime(loop_, clock_, 3s));
    EXPECT_EQ(frames_.size(), whileGone);
    EXPECT_NE(kinds().back(), DeviceEventKind::Timeout);  // gone is not "slow"
    cam.reconnect();
    EXPECT_EQ(kinds().back(), DeviceEventKind::Reconnected);
    ASSERT_TRUE(runFakeTime(loop_, clock_, 300ms));
    EXPECT_EQ(frames_.size(), whileGone + 3);
}

TEST_F(FakeCameraTest, BadSourcesAreRefusedWithTheReason) {
    FakeCameraConfig config;
    config.source = "/nonexistent/folder";
    EXPECT_THROW(FakeCamera(loop_, config), std::runtime_error);
    config.fps = 0;
    EXPECT_THROW(FakeCamera(loop_, {cv::Mat(4, 4, CV_8UC3)}, config), std::runtime_error);
    config.fps = 10;
    EXPECT_THROW(FakeCamera(loop_, {cv::Mat(4, 4, CV_8UC1)}, config), std::runtime_error);
}

TEST_F(FakeCameraTest, ACameraPluggedInAfterTheStartIsFoundAndTakesOver) {
    // No camera at boot: the kiosk's camera says so, keeps the wish for a preview and looks
    // again every second; the third look finds one.
    cv::Mat page(480, 640, CV_8UC3, cv::Scalar(230, 230, 230));
    FakeCameraConfig config;
    config.fps = 10;
    int looks = 0;
    WaitingCamera cam(
        loop_,
        [&](std::string& why) -> std::unique_ptr<Camera> {
            if (++looks < 3) {
                why = "v4l2: no /dev/video* device";
                return nullptr;
            }
            return std::make_unique<FakeCamera>(loop_, std::vector<cv::Mat>{page}, config);
        },
        "no camera found", 1s);
    cam.setFrameHandler([this](const Frame& f) { frames_.push_back(f.bgr.clone()); });
    cam.setStatusHandler([this](const DeviceEvent& e) { events_.push_back(e); });
    EXPECT_FALSE(cam.connected());
    EXPECT_EQ(cam.backendName(), "null");
    const auto preview = cam.startPreview();
    ASSERT_FALSE(preview);
    EXPECT_EQ(preview.error().code, Errc::NotFound);
    EXPECT_TRUE(cam.previewWanted()) << "the wish is kept";
    EXPECT_FALSE(cam.captureStill([](Result<Frame>) {}));
    EXPECT_NE(cam.description().find("looking for one every 1000 ms"), std::string::npos);

    ASSERT_TRUE(runFakeTime(loop_, clock_, 2500ms));
    EXPECT_EQ(looks, 2);
    EXPECT_TRUE(events_.empty()) << "a look that finds nothing is not news";
    EXPECT_TRUE(frames_.empty());

    ASSERT_TRUE(runFakeTime(loop_, clock_, 1000ms));
    EXPECT_EQ(looks, 3);
    EXPECT_TRUE(cam.connected());
    EXPECT_EQ(cam.backendName(), "fake");
    ASSERT_EQ(kinds(), std::vector<DeviceEventKind>{DeviceEventKind::Reconnected});
    EXPECT_NE(events_[0].message.find("a camera was found"), std::string::npos);
    const std::size_t sinceFound = frames_.size();  // found half a second ago
    EXPECT_GE(sinceFound, 4u);
    ASSERT_TRUE(runFakeTime(loop_, clock_, 1000ms));
    EXPECT_EQ(frames_.size(), sinceFound + 10) << "the preview asked for at boot, at 10 fps";
    std::optional<Result<Frame>> still;
    ASSERT_TRUE(cam.captureStill([&](Result<Frame> r) { still = std::move(r); }));
    ASSERT_TRUE(runFakeTime(loop_, clock_, 200ms));
    ASSERT_TRUE(still && *still);
    EXPECT_EQ((*still)->bgr.size(), page.size());
    ASSERT_TRUE(runFakeTime(loop_, clock_, 5s));
    EXPECT_EQ(looks, 3) << "no more looking once found";
}

TEST(CameraFactory, ForcedFakeCamera) {
    PUPPET_REQUIRE_DATA(photo, "animated-drawings/drawings/garlic.png");
    EventLoop loop;
    CameraConfig config;
    config.backend = "fake";
    config.fake.source = photo.string();
    auto opened = openCamera(loop, config);
    EXPECT_EQ(opened.backend, "fake");
    EXPECT_TRUE(opened.failures.empty());
    EXPECT_TRUE(opened.device->connected());
}

// The streams a scaling camera (libcamera) is asked for: the sensor's whole picture in both.
TEST(CameraSizes, TheStillIsTheSensorsPictureWithinTheBoardsBound) {
    const auto same = [](Size a, Size b) {
        return a.width == b.width && a.height == b.height;
    };
    const Size module3{4608, 2592}, hq{4056, 3040}, module2{3280, 2464};
    // The rpi5 board's bound is Camera Module 3's own size: the whole sensor.
    EXPECT_TRUE(same(stillSizeWithin(module3, {4608, 2592}), module3));
    // A smaller sensor inside the bound is not scaled up.
    EXPECT_TRUE(same(stillSizeWithin(module2, {4608, 2592}), module2));
    // A 4:3 sensor under a 16:9 bound keeps its aspect ratio: as tall as the bound allows.
    const Size s = stillSizeWithin(hq, {4608, 2592});
    EXPECT_EQ(s.height, 2592);
    EXPECT_EQ(s.width, 3458);  // 4056 * 2592 / 3040 = 3458.2, even
    // The default 4:3 bound on a 16:9 sensor: as wide as the bound, not 3024 tall (scaled up).
    EXPECT_TRUE(same(stillSizeWithin(module3, {4032, 3024}), Size{4032, 2268}));
    EXPECT_TRUE(same(stillSizeWithin(module3, {0, 0}), module3)) << "0x0: no bound";
    EXPECT_TRUE(same(stillSizeWithin({4057, 3041}, {0, 0}), Size{4056, 3040})) << "even sides";
    EXPECT_TRUE(same(stillSizeWithin({0, 0}, {4608, 2592}), Size{})) << "no sensor size";
}

TEST(CameraSizes, ThePreviewIsTheSmallestOfTheSensorsAspectAtLeastTheWantedSize) {
    const auto same = [](Size a, Size b) {
        return a.width == b.width && a.height == b.height;
    };
    // 640x480 wanted from a 16:9 sensor: 480 tall, and wide enough for the whole picture.
    EXPECT_TRUE(same(previewSizeAtLeast({4608, 2592}, {640, 480}), Size{854, 480}));
    // From a 4:3 sensor (Camera Module 1) exactly what was wanted; from the HQ camera's (a
    // little wider than 4:3) a little wider.
    EXPECT_TRUE(same(previewSizeAtLeast({2592, 1944}, {640, 480}), Size{640, 480}));
    EXPECT_TRUE(same(previewSizeAtLeast({4056, 3040}, {640, 480}), Size{642, 480}));
    // Never larger than the sensor.
    EXPECT_TRUE(same(previewSizeAtLeast({320, 240}, {640, 480}), Size{320, 240}));
    EXPECT_TRUE(same(previewSizeAtLeast({}, {640, 480}), Size{}));
}

#if PUPPET_HAVE_LIBCAMERA
TEST(LibcameraCamera, NoCameraIsAnErrorNotACrash) {
    if (!LibcameraCamera::listCameras().empty()) {
        GTEST_SKIP() << "this machine has a libcamera camera (the hw test covers it)";
    }
    EventLoop loop;
    try {
        LibcameraCamera cam(loop, LibcameraConfig{});
        FAIL() << "expected an exception";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("lists no cameras"), std::string::npos) << e.what();
    }
}
#endif

}  // namespace
}  // namespace puppet::drivers
