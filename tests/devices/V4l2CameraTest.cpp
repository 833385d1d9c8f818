#include <algorithm>
#include <cerrno>
#include <chrono>
#include <linux/videodev2.h>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/drivers/FakeV4l2Device.hpp>
#include <puppet/drivers/V4l2Camera.hpp>
#include <puppet/testing/TestData.hpp>

namespace puppet::drivers {
namespace {

using namespace std::chrono_literals;

V4l2FormatOffer discrete(std::uint32_t fourcc, std::vector<std::pair<int, int>> sizes) {
    V4l2FormatOffer o;
    o.fourcc = fourcc;
    for (auto [w, h] : sizes) {
        o.sizes.push_back(V4l2SizeRange{w, w, 0, h, h, 0});
    }
    return o;
}

TEST(V4l2Negotiation, DocumentCameraGetsItsLargestMjpegStillAndASmallYuyvPreview) {
    const std::vector<V4l2FormatOffer> offers = {
        discrete(V4L2_PIX_FMT_YUYV, {{640, 480}, {1600, 1200}, {320, 240}, {1280, 720}}),
        discrete(V4L2_PIX_FMT_MJPEG, {{3264, 2448}, {1920, 1080}, {640, 480}, {1280, 720}}),
        discrete(v4l2_fourcc('H', '2', '6', '4'), {{3840, 2160}}),  // not readable: ignored
    };
    const auto still = chooseStillMode(offers, {4096, 3072});
    ASSERT_TRUE(still);
    EXPECT_EQ(*still, (V4l2Mode{V4L2_PIX_FMT_MJPEG, 3264, 2448}));
    const auto preview = choosePreviewMode(offers, {640, 480}, *still);
    ASSERT_TRUE(preview);
    EXPECT_EQ(*preview, (V4l2Mode{V4L2_PIX_FMT_YUYV, 640, 480}));
    // A cap below the largest size: the largest area within it, whatever the format.
    EXPECT_EQ(*chooseStillMode(offers, {2000, 1500}), (V4l2Mode{V4L2_PIX_FMT_MJPEG, 1920, 1080}));
    EXPECT_EQ(*chooseStillMode(offers, {1700, 1300}), (V4l2Mode{V4L2_PIX_FMT_YUYV, 1600, 1200}));
}

TEST(V4l2Negotiation, PreviewFollowsTheStillsAspectRatio) {
    const std::vector<V4l2FormatOffer> offers = {
        discrete(V4L2_PIX_FMT_MJPEG, {{1920, 1080}, {640, 480}, {640, 360}, {1280, 720}}),
    };
    const auto still = chooseStillMode(offers, {4096, 3072});
    ASSERT_TRUE(still);
    EXPECT_EQ(still->width, 1920);
    const auto preview = choosePreviewMode(offers, {640, 360}, *still);
    ASSERT_TRUE(preview);
    EXPECT_EQ(*preview, (V4l2Mode{V4L2_PIX_FMT_MJPEG, 640, 360}));
    // Nothing big enough: the largest of the same aspect.
    const auto big = choosePreviewMode(offers, {4000, 3000}, *still);
    EXPECT_EQ(big->width, 1920);
}

TEST(V4l2Negotiation, EqualSizesPreferMjpegForStillsAndYuyvForSmallPreviews) {
    const std::vector<V4l2FormatOffer> offers = {
        discrete(V4L2_PIX_FMT_YUYV, {{1280, 960}, {640, 480}}),
        discrete(V4L2_PIX_FMT_MJPEG, {{1280, 960}, {640, 480}}),
    };
    const auto still = chooseStillMode(offers, {4096, 3072});
    EXPECT_EQ(still->fourcc, static_cast<std::uint32_t>(V4L2_PIX_FMT_MJPEG));
    EXPECT_EQ(choosePreviewMode(offers, {640, 480}, *still)->fourcc,
              static_cast<std::uint32_t>(V4L2_PIX_FMT_YUYV));
    // At 1280x960 (above 1024x768) the preview is MJPEG.
    EXPECT_EQ(choosePreviewMode(offers, {1280, 960}, *still)->fourcc,
              static_cast<std::uint32_t>(V4L2_PIX_FMT_MJPEG));
}

TEST(V4l2Negotiation, StepwiseSizesAreAlignedToTheirStep) {
    V4l2FormatOffer o;
    o.fourcc = V4L2_PIX_FMT_YUYV;
    o.sizes.push_back(V4l2SizeRange{48, 2592, 16, 32, 1944, 8});
    const std::vector<V4l2FormatOffer> offers = {o};
    const auto still = chooseStillMode(offers, {2000, 1500});
    ASSERT_TRUE(still);
    EXPECT_EQ(still->width, 48 + (2000 - 48) / 16 * 16);
    EXPECT_EQ(still->height, 32 + (1500 - 32) / 8 * 8);
    const auto preview = choosePreviewMode(offers, {650, 490}, *still);
    ASSERT_TRUE(preview);
    EXPECT_GE(preview->width, 650);
    EXPECT_EQ((preview->width - 48) % 16, 0);
    EXPECT_GE(preview->height, 490);
}

TEST(V4l2Negotiation, NothingReadableGivesNothing) {
    const std::vector<V4l2FormatOffer> offers = {
        discrete(v4l2_fourcc('H', '2', '6', '4'), {{1920, 1080}})};
    EXPECT_FALSE(chooseStillMode(offers, {4096, 3072}));
    EXPECT_EQ(fourccName(V4L2_PIX_FMT_MJPEG), "MJPG");
}

// A V4L2 camera on the fake device layer, on the real loop with a fake clock.
class V4l2Camera_ : public ::testing::Test {
protected:
    void SetUp() override {
        if (auto photo = testing::dataPath("animated-drawings/drawings/garlic.png")) {
            scene_ = cv::imread(photo->string(), cv::IMREAD_COLOR);
        }
        if (scene_.empty()) {  // still a real test without the data: a drawn page
            scene_ = cv::Mat(768, 1024, CV_8UC3, cv::Scalar(235, 240, 245));
            cv::circle(scene_, {512, 300}, 150, cv::Scalar(40, 40, 200), 12);
            cv::line(scene_, {512, 450}, {512, 700}, cv::Scalar(30, 30, 30), 10);
        }
        cv::resize(scene_, scene_, cv::Size(1024, 768), 0, 0, cv::INTER_AREA);
        FakeV4l2Config fc;
        fc.scene = scene_;
        // A small document camera (keeps the encoding in the fake fast).
        fc.formats = {{V4L2_PIX_FMT_MJPEG, {{1600, 1200}, {1280, 720}, {640, 480}}},
                      {V4L2_PIX_FMT_YUYV, {{1280, 720}, {640, 480}, {320, 240}}}};
        device_.emplace(fc, clock_);
        config_.device = "/dev/video0";
        config_.stillSkipFrames = 2;
        config_.frameTimeout = 2s;
        config_.reconnectInterval = 1s;
    }
    V4l2Camera& open() {
        camera_ = std::make_unique<V4l2Camera>(loop_, config_, *device_);
        camera_->setFrameHandler([this](const Frame& f) {
            frames_.push_back(f.bgr.clone());
            times_.push_back(f.time);
        });
        camera_->setStatusHandler([this](const DeviceEvent& e) { events_.push_back(e); });
        return *camera_;
    }
    // Delivers one frame and lets the loop handle it.
    bool frame() {
        const bool ok = device_->deliverFrame();
        EXPECT_TRUE(runFakeTime(loop_, clock_, 33ms));
        return ok;
    }
    std::vector<DeviceEventKind> kinds() const {
        std::vector<DeviceEventKind> k;
        for (const auto& e : events_) {
            k.push_back(e.kind);
        }
        return k;
    }
    cv::Mat sceneAt(int w, int h) const {
        cv::Mat s;
        cv::resize(scene_, s, cv::Size(w, h), 0, 0, cv::INTER_AREA);
        return s;
    }

    FakeClock clock_;
    EventLoop loop_{clock_};
    cv::Mat scene_;
    std::optional<FakeV4l2Device> device_;
    V4l2CameraConfig config_;
    std::unique_ptr<V4l2Camera> camera_;
    std::vector<cv::Mat> frames_;
    std::vector<Instant> times_;
    std::vector<DeviceEvent> events_;
};
using V4l2Camera_Fake = V4l2Camera_;

TEST_F(V4l2Camera_Fake, OpenNegotiateAndStreamInTheV4l2Order) {
    auto& cam = open();
    EXPECT_EQ(cam.stillMode(), (V4l2Mode{V4L2_PIX_FMT_MJPEG, 1600, 1200}));
    EXPECT_EQ(cam.previewMode(), (V4l2Mode{V4L2_PIX_FMT_YUYV, 640, 480}));
    EXPECT_NE(cam.description().find("Fake Document Camera (uvcvideo, usb-0000:01:00.0-1.2)"),
              std::string::npos);
    EXPECT_EQ(device_->calls(), (std::vector<std::string>{"open /dev/video0", "QUERYCAP"}));
    device_->clearCalls();
    ASSERT_TRUE(cam.startPreview());
    const std::vector<std::string> start = {"S_FMT YUYV 640x480",
                                            "S_PARM",
                                            "REQBUFS 4",
                                            "QUERYBUF 0",
                                            "mmap 0",
                                            "QUERYBUF 1",
                                            "mmap 1",
                                            "QUERYBUF 2",
                                            "mmap 2",
                                            "QUERYBUF 3",
                                            "mmap 3",
                                            "QBUF 0",
                                            "QBUF 1",
                                            "QBUF 2",
                                            "QBUF 3",
                                            "STREAMON"};
    EXPECT_EQ(device_->calls(), start);
    EXPECT_EQ(loop_.watchCount(), 1u);  // the camera's fd is in the loop
    device_->clearCalls();
    ASSERT_TRUE(frame());
    EXPECT_EQ(device_->calls(), (std::vector<std::string>{"DQBUF 0", "QBUF 0"}));
    device_->clearCalls();
    cam.stopPreview();
    EXPECT_EQ(device_->calls(), (std::vector<std::string>{"STREAMOFF", "munmap 0", "munmap 1",
                                                          "munmap 2", "munmap 3", "REQBUFS 0"}));
    EXPECT_EQ(loop_.watchCount(), 0u);
    camera_.reset();
    EXPECT_EQ(device_->openFds(), 0);
    EXPECT_EQ(device_->mappedBuffers(), 0);
}

TEST_F(V4l2Camera_Fake, ThePreviewAsksForTheBoardsRateAndAStillForTheFastest) {
    // Each preview frame is decoded on the loop's thread: the board's 15 fps, not always 30.
    config_.previewFps = 15;
    auto& cam = open();
    ASSERT_TRUE(cam.startPreview());
    EXPECT_DOUBLE_EQ(device_->requestedFps(), 15.0);
    ASSERT_TRUE(cam.captureStill([](Result<Frame>) {}));
    EXPECT_DOUBLE_EQ(device_->requestedFps(), 30.0);
}

TEST_F(V4l2Camera_Fake, PreviewFramesAreDecodedYuyvOfTheScene) {
    auto& cam = open();
    ASSERT_TRUE(cam.startPreview());
    for (int i = 0; i < 6; ++i) {
        ASSERT_TRUE(frame());
    }
    ASSERT_EQ(frames_.size(), 6u);
    EXPECT_EQ(frames_[0].size(), cv::Size(640, 480));
    EXPECT_GT(cv::PSNR(frames_[5], sceneAt(640, 480)), 30.0);
    EXPECT_EQ(cam.stats().frames, 6u);
    // Buffer timestamps are the sensor's (here: the fake clock's at delivery).
    EXPECT_LT(times_.back() - times_.front(), 200ms);
    EXPECT_GT(times_.back(), times_.front());
}

TEST_F(V4l2Camera_Fake, StillSwitchesToFullResolutionAndBack) {
    auto& cam = open();
    ASSERT_TRUE(cam.startPreview());
    ASSERT_TRUE(frame());
    std::optional<Result<Frame>> still;
    device_->clearCalls();
    ASSERT_TRUE(cam.captureStill([&](Result<Frame> r) { still = std::move(r); }));
    EXPECT_EQ(cam.activeMode(), (V4l2Mode{V4L2_PIX_FMT_MJPEG, 1600, 1200}));
    const auto& calls = device_->calls();
    ASSERT_GE(calls.size(), 8u);
    EXPECT_EQ(calls[0], "STREAMOFF");
    EXPECT_EQ(std::count(calls.begin(), calls.end(), "S_FMT MJPG 1600x1200"), 1);
    EXPECT_FALSE(cam.captureStill([](Result<Frame>) {}));  // one at a time
    ASSERT_TRUE(frame());
    ASSERT_TRUE(frame());
    EXPECT_FALSE(still);  // two frames skipped while exposure settles
    ASSERT_TRUE(frame());
    ASSERT_TRUE(still);
    ASSERT_TRUE(*still) << still->error().message;
    EXPECT_EQ((*still)->bgr.size(), cv::Size(1600, 1200));
    EXPECT_GT(cv::PSNR((*still)->bgr, sceneAt(1600, 1200)), 30.0);
    // Back to the preview, which keeps going.
    EXPECT_EQ(cam.activeMode(), (V4l2Mode{V4L2_PIX_FMT_YUYV, 640, 480}));
    const std::size_t before = frames_.size();
    ASSERT_TRUE(frame());
    EXPECT_EQ(frames_.size(), before + 1);
    EXPECT_EQ(frames_.back().size(), cv::Size(640, 480));
}

TEST_F(V4l2Camera_Fake, StillWithoutPreviewStopsStreamingAfterwards) {
    config_.stillSkipFrames = 0;
    auto& cam = open();
    std::optional<Result<Frame>> still;
    ASSERT_TRUE(cam.captureStill([&](Result<Frame> r) { still = std::move(r); }));
    for (int i = 0; i < 3 && !still; ++i) {
        ASSERT_TRUE(frame());
    }
    ASSERT_TRUE(still && *still);
    EXPECT_FALSE(device_->streaming());
    EXPECT_EQ(device_->mappedBuffers(), 0);
    EXPECT_TRUE(frames_.empty());
}

TEST_F(V4l2Camera_Fake, BadFramesAreDroppedAndReportedNotFatal) {
    config_.stillSkipFrames = 0;
    config_.frameTimeout = 60s;  // time passes below without frames
    auto& cam = open();
    ASSERT_TRUE(cam.startPreview());
    device_->flagErrorOnNextFrame();
    ASSERT_TRUE(frame());
    ASSERT_TRUE(frame());                          // a good one
    ASSERT_TRUE(runFakeTime(loop_, clock_, 10s));  // reports are 10 s apart at most
    device_->truncateNextFrame();                  // a short YUYV buffer
    ASSERT_TRUE(frame());
    ASSERT_TRUE(frame());  // a good one
    EXPECT_EQ(cam.stats().dropped, 2u);
    EXPECT_EQ(frames_.size(), 2u);
    ASSERT_EQ(kinds(),
              (std::vector<DeviceEventKind>{DeviceEventKind::Dropped, DeviceEventKind::Dropped}));
    EXPECT_NE(events_[0].message.find("flagged"), std::string::npos);
    EXPECT_NE(events_[1].message.find("bytes"), std::string::npos) << events_[1].message;
    // MJPEG faults during a still: the still waits for a good frame.
    std::optional<Result<Frame>> still;
    ASSERT_TRUE(cam.captureStill([&](Result<Frame> r) { still = std::move(r); }));
    device_->corruptNextFrame();
    ASSERT_TRUE(frame());
    device_->truncateNextFrame();
    ASSERT_TRUE(frame());
    EXPECT_FALSE(still);
    EXPECT_EQ(events_.back().kind, DeviceEventKind::Dropped);  // the run of two, reported once
    ASSERT_TRUE(frame());
    ASSERT_TRUE(still && *still);
    EXPECT_EQ(cam.stats().dropped, 4u);
}

TEST(V4l2Scan, AMediaControllerNodeIsLeftToLibcameraUnlessNamed) {
    // A Pi 5 with a camera module: rp1-cfe nodes list YUYV but stream only inside libcamera's
    // pipeline. Adopted by the scan, every STREAMON failed and the USB camera was never tried.
    FakeV4l2Config fc;
    fc.scene = cv::Mat(480, 640, CV_8UC3, cv::Scalar(200, 200, 200));
    fc.driver = "rp1-cfe";
    fc.mediaController = true;
    FakeClock clock;
    EventLoop loop{clock};
    FakeV4l2Device device(fc, clock);
    V4l2CameraConfig config;
    config.device.clear();
    try {
        V4l2Camera camera(loop, config, device);
        ADD_FAILURE() << "adopted a media-controller node: " << camera.description();
    } catch (const std::exception& e) {
        EXPECT_NE(std::string(e.what()).find("a media-controller node"), std::string::npos)
            << e.what();
    }
    config.device = "/dev/video0";  // named: the technician's choice is tried
    V4l2Camera named(loop, config, device);
    EXPECT_TRUE(named.connected());
}

TEST_F(V4l2Camera_Fake, OnlyDamagedFramesTimeOutLikeNoFramesAndAreReportedSparingly) {
    // A marginal cable: every buffer arrives, none decodes. Each dequeued buffer used to re-arm
    // the frame timer, so the stream was never restarted, and each one logged a line.
    auto& cam = open();
    ASSERT_TRUE(cam.startPreview());
    ASSERT_TRUE(frame());
    events_.clear();
    for (int i = 0; i < 64; ++i) {  // 2.1 s at 30 fps
        device_->flagErrorOnNextFrame();
        ASSERT_TRUE(frame());
    }
    EXPECT_EQ(cam.stats().dropped, 64u);
    const auto count = [&](DeviceEventKind k) {
        return std::count_if(events_.begin(), events_.end(),
                             [k](const DeviceEvent& e) { return e.kind == k; });
    };
    EXPECT_EQ(count(DeviceEventKind::Dropped), 1) << "one line for the run, not 64";
    ASSERT_EQ(count(DeviceEventKind::Timeout), 1);
    EXPECT_NE(events_.back().message.find("no usable frame"), std::string::npos)
        << events_.back().message;
    // Good frames again: the preview goes on.
    const std::size_t before = frames_.size();
    ASSERT_TRUE(frame());
    ASSERT_TRUE(frame());
    EXPECT_EQ(frames_.size(), before + 2);
}

TEST_F(V4l2Camera_Fake, FramesWhileTheStillsExposureSettlesAreCheckedNotDecoded) {
    // The two frames dropped after the switch to 1600x1200 MJPEG are not decoded: the first
    // has its headers lost in transfer (it would not decode) and still counts as settling time,
    // and the third frame is the still, as with clean frames.
    auto& cam = open();
    ASSERT_TRUE(cam.startPreview());
    ASSERT_TRUE(frame());
    std::optional<Result<Frame>> still;
    ASSERT_TRUE(cam.captureStill([&](Result<Frame> r) { still = std::move(r); }));
    device_->corruptNextFrame();
    ASSERT_TRUE(frame());
    ASSERT_TRUE(frame());
    EXPECT_FALSE(still);
    EXPECT_EQ(cam.stats().dropped, 0u) << "never decoded, so never found undecodable";
    EXPECT_TRUE(events_.empty());
    ASSERT_TRUE(frame());
    ASSERT_TRUE(still && *still);
    EXPECT_GT(cv::PSNR((*still)->bgr, sceneAt(1600, 1200)), 30.0);
    // A settling frame cut short is still refused (cheaply: no EOI marker).
    still.reset();
    ASSERT_TRUE(cam.captureStill([&](Result<Frame> r) { still = std::move(r); }));
    device_->truncateNextFrame();
    ASSERT_TRUE(frame());
    EXPECT_EQ(cam.stats().dropped, 1u);
    for (int i = 0; i < 3; ++i) {
        EXPECT_FALSE(still) << "frame " << i;
        ASSERT_TRUE(frame());
    }
    ASSERT_TRUE(still && *still);
}

TEST_F(V4l2Camera_Fake, NoFramesTimesOutRestartsThenReopens) {
    auto& cam = open();
    ASSERT_TRUE(cam.startPreview());
    ASSERT_TRUE(frame());
    device_->clearCalls();
    ASSERT_TRUE(runFakeTime(loop_, clock_, 2100ms));  // the camera hangs
    ASSERT_EQ(kinds(), std::vector<DeviceEventKind>{DeviceEventKind::Timeout});
    EXPECT_NE(events_[0].message.find("restarting the stream"), std::string::npos);
    EXPECT_EQ(std::count(device_->calls().begin(), device_->calls().end(), "STREAMON"), 1);
    ASSERT_TRUE(frame());  // it recovers
    EXPECT_EQ(frames_.size(), 2u);
    ASSERT_TRUE(runFakeTime(loop_, clock_, 5100ms));  // hangs twice in a row: reopened
    EXPECT_EQ(kinds().back(), DeviceEventKind::Reconnected);
    const auto seen = kinds();
    EXPECT_EQ(std::count(seen.begin(), seen.end(), DeviceEventKind::Disconnected), 1);
    EXPECT_TRUE(cam.connected());
    EXPECT_TRUE(device_->streaming());  // the preview resumed by itself
    ASSERT_TRUE(frame());
    EXPECT_EQ(frames_.size(), 3u);
    EXPECT_EQ(cam.stats().timeouts, 3u);
}

TEST_F(V4l2Camera_Fake, UnpluggedAndPluggedBackUnderAnotherNode) {
    config_.device = "";  // find it by scanning (the metadata node is skipped)
    auto& cam = open();
    EXPECT_NE(cam.description().find("/dev/video0"), std::string::npos);
    ASSERT_TRUE(cam.startPreview());
    ASSERT_TRUE(frame());
    std::optional<Result<Frame>> still;
    std::size_t eventsWhenAnswered = 0;
    ASSERT_TRUE(cam.captureStill([&](Result<Frame> r) {
        still = std::move(r);
        eventsWhenAnswered = events_.size();
    }));
    device_->unplug();
    ASSERT_TRUE(runFakeTime(loop_, clock_, 10ms));  // POLLHUP, DQBUF gives ENODEV
    EXPECT_FALSE(cam.connected());
    ASSERT_EQ(kinds(), std::vector<DeviceEventKind>{DeviceEventKind::Disconnected});
    EXPECT_NE(events_[0].message.find("the kiosk keeps running"), std::string::npos);
    ASSERT_TRUE(still);  // the pending still is answered, with the reason
    ASSERT_FALSE(*still);
    EXPECT_EQ(still->error().code, Errc::DeviceError);
    EXPECT_EQ(eventsWhenAnswered, 1u)
        << "the disconnection is reported before the still is answered (the kiosk then shows "
           "the unplugged-camera picture, not an internal error)";
    EXPECT_EQ(device_->openFds(), 0);
    EXPECT_EQ(device_->mappedBuffers(), 0);
    EXPECT_FALSE(cam.startPreview());  // refused, but remembered
    EXPECT_FALSE(cam.captureStill([](Result<Frame>) {}));
    ASSERT_TRUE(runFakeTime(loop_, clock_, 3s));
    EXPECT_FALSE(cam.connected());
    device_->plug("/dev/video2");
    ASSERT_TRUE(runFakeTime(loop_, clock_, 1100ms));
    ASSERT_TRUE(cam.connected());
    EXPECT_EQ(kinds().back(), DeviceEventKind::Reconnected);
    EXPECT_NE(events_.back().message.find("/dev/video2"), std::string::npos);
    EXPECT_EQ(cam.stats().reconnects, 1u);
    EXPECT_TRUE(device_->streaming());
    const std::size_t before = frames_.size();
    ASSERT_TRUE(frame());
    EXPECT_EQ(frames_.size(), before + 1);
}

TEST_F(V4l2Camera_Fake, StillTimesOutAndThePreviewComesBack) {
    config_.stillTimeout = 5s;
    config_.timeoutsBeforeReopen = 5;
    auto& cam = open();
    ASSERT_TRUE(cam.startPreview());
    std::optional<Result<Frame>> still;
    ASSERT_TRUE(cam.captureStill([&](Result<Frame> r) { still = std::move(r); }));
    // Frames stop, but the frame timeout (2 s) restarts the stream before the still's 5 s.
    ASSERT_TRUE(runFakeTime(loop_, clock_, 5100ms));
    ASSERT_TRUE(still);
    ASSERT_FALSE(*still);
    EXPECT_NE(still->error().message.find("no still frame within 5000 ms"), std::string::npos);
    EXPECT_EQ(cam.activeMode(), cam.previewMode());
}

TEST_F(V4l2Camera_Fake, DriverAdjustedSizeIsWhatIsDecoded) {
    FakeV4l2Config fc;
    fc.scene = scene_;
    fc.formats = {{V4L2_PIX_FMT_YUYV, {{650, 490}, {330, 250}}}};
    device_.emplace(fc, clock_);
    device_->setRoundsSizes(true);  // 650x490 becomes 640x480
    auto& cam = open();
    ASSERT_TRUE(cam.startPreview());
    EXPECT_EQ(cam.activeMode().width, 640);
    EXPECT_EQ(cam.activeMode().height, 480);
    ASSERT_TRUE(frame());
    ASSERT_EQ(frames_.size(), 1u);
    EXPECT_EQ(frames_[0].size(), cv::Size(640, 480));
}

TEST_F(V4l2Camera_Fake, StartFailureIsReportedAndLeavesNothingBehind) {
    auto& cam = open();
    device_->failNextIoctl(VIDIOC_STREAMON, ENOSPC);  // uvcvideo: not enough USB bandwidth
    auto s = cam.startPreview();
    ASSERT_FALSE(s);
    EXPECT_NE(s.error().message.find("VIDIOC_STREAMON"), std::string::npos);
    EXPECT_EQ(device_->mappedBuffers(), 0);
    EXPECT_EQ(loop_.watchCount(), 0u);
    EXPECT_TRUE(cam.connected());
    ASSERT_TRUE(cam.startPreview());  // the next try works
    ASSERT_TRUE(frame());
    EXPECT_EQ(frames_.size(), 1u);
}

TEST_F(V4l2Camera_Fake, PreviewThatDoesNotStartIsTriedAgain) {
    auto& cam = open();
    device_->failNextIoctl(VIDIOC_STREAMON, ENOSPC);
    ASSERT_FALSE(cam.startPreview());
    ASSERT_EQ(kinds(), std::vector<DeviceEventKind>{DeviceEventKind::Error});
    EXPECT_NE(events_[0].message.find("trying again every 1000 ms"), std::string::npos)
        << events_[0].message;
    EXPECT_TRUE(cam.previewWanted());
    ASSERT_TRUE(runFakeTime(loop_, clock_, 1100ms));  // nobody asks again: the driver does
    EXPECT_TRUE(device_->streaming());
    ASSERT_TRUE(frame());
    EXPECT_EQ(frames_.size(), 1u);
    EXPECT_EQ(events_.size(), 1u);
}

TEST_F(V4l2Camera_Fake, StreamRestartFailingAfterATimeoutIsRetriedAndReportedOnce) {
    auto& cam = open();
    ASSERT_TRUE(cam.startPreview());
    ASSERT_TRUE(frame());
    device_->failNextIoctl(VIDIOC_STREAMON, ENOSPC);  // not "gone": the device stays open
    ASSERT_TRUE(runFakeTime(loop_, clock_, 2100ms));  // the camera hangs; the restart fails
    ASSERT_EQ(kinds(),
              (std::vector<DeviceEventKind>{DeviceEventKind::Timeout, DeviceEventKind::Error}));
    EXPECT_NE(events_[1].message.find("VIDIOC_STREAMON"), std::string::npos);
    EXPECT_TRUE(cam.connected());
    EXPECT_FALSE(device_->streaming());
    device_->failNextIoctl(VIDIOC_STREAMON, ENOSPC);
    ASSERT_TRUE(runFakeTime(loop_, clock_, 1000ms));  // the first retry fails too: logged only
    EXPECT_FALSE(device_->streaming());
    EXPECT_EQ(events_.size(), 2u);
    ASSERT_TRUE(runFakeTime(loop_, clock_, 1000ms));  // the second works
    EXPECT_TRUE(device_->streaming());
    EXPECT_EQ(cam.activeMode(), cam.previewMode());
    ASSERT_TRUE(frame());
    EXPECT_EQ(frames_.size(), 2u);
    EXPECT_EQ(events_.size(), 2u);
    EXPECT_EQ(cam.stats().reconnects, 0u);  // retried in place, never closed
}

TEST_F(V4l2Camera_Fake, PreviewThatDoesNotComeBackAfterAStillIsRetried) {
    config_.stillSkipFrames = 0;
    auto& cam = open();
    ASSERT_TRUE(cam.startPreview());
    std::optional<Result<Frame>> still;
    ASSERT_TRUE(cam.captureStill([&](Result<Frame> r) { still = std::move(r); }));
    device_->failNextIoctl(VIDIOC_STREAMON, ENOSPC);  // the preview's, after the still
    ASSERT_TRUE(frame());
    ASSERT_TRUE(still && *still);
    EXPECT_FALSE(device_->streaming());
    ASSERT_EQ(kinds(), std::vector<DeviceEventKind>{DeviceEventKind::Error});
    ASSERT_TRUE(runFakeTime(loop_, clock_, 1100ms));
    EXPECT_TRUE(device_->streaming());
    EXPECT_EQ(cam.activeMode(), cam.previewMode());
}

TEST_F(V4l2Camera_Fake, StillThatDoesNotStartLeavesThePreviewRetried) {
    auto& cam = open();
    ASSERT_TRUE(cam.startPreview());
    device_->failNextIoctl(VIDIOC_S_FMT, EBUSY);      // the still mode
    device_->failNextIoctl(VIDIOC_STREAMON, ENOSPC);  // then the preview's restart
    auto s = cam.captureStill([](Result<Frame>) { ADD_FAILURE() << "no still was started"; });
    ASSERT_FALSE(s);
    EXPECT_NE(s.error().message.find("VIDIOC_S_FMT"), std::string::npos);
    ASSERT_EQ(kinds(), std::vector<DeviceEventKind>{DeviceEventKind::Error});
    EXPECT_NE(events_[0].message.find("VIDIOC_STREAMON"), std::string::npos);
    ASSERT_TRUE(runFakeTime(loop_, clock_, 1100ms));
    EXPECT_TRUE(device_->streaming());
    EXPECT_EQ(cam.activeMode(), cam.previewMode());
    ASSERT_TRUE(frame());
    EXPECT_EQ(frames_.size(), 1u);
}

TEST_F(V4l2Camera_Fake, MissingCameraThrowsWithTheReason) {
    config_.device = "/dev/video7";
    try {
        V4l2Camera cam(loop_, config_, *device_);
        FAIL() << "expected an exception";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("/dev/video7: No such file or directory"),
                  std::string::npos)
            << e.what();
    }
    config_.device = "";
    config_.match = "Microscope";
    try {
        V4l2Camera cam(loop_, config_, *device_);
        FAIL() << "expected an exception";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("does not match 'Microscope'"), std::string::npos)
            << e.what();
        EXPECT_NE(std::string(e.what()).find("/dev/video1: not a video capture device"),
                  std::string::npos)
            << e.what();
    }
}

TEST(CameraFactory, NoCameraHereFallsBackToNullAndSaysWhy) {
    EventLoop loop;
    CameraConfig config;
    config.v4l2.device = "/dev/video-that-does-not-exist";
    auto opened = openCamera(loop, config);
    ASSERT_TRUE(opened.device);
    EXPECT_EQ(opened.backend, "null");
    EXPECT_FALSE(opened.device->connected());
    auto s = opened.device->startPreview();
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().code, Errc::NotFound);
#if PUPPET_HAVE_V4L2
    EXPECT_NE(s.error().message.find("v4l2: "), std::string::npos) << s.error().message;
#endif
#if PUPPET_HAVE_LIBCAMERA
    EXPECT_NE(s.error().message.find("libcamera: "), std::string::npos) << s.error().message;
#endif
    EXPECT_NE(opened.device->description().find("no camera"), std::string::npos);
}

}  // namespace
}  // namespace puppet::drivers
