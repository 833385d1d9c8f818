// Per-frame device code allocates nothing once warmed up (puppet::testalloc counts the loop
// thread's operator new calls).

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <linux/videodev2.h>
#include <new>
#include <unistd.h>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <puppet/drivers/EvdevTouch.hpp>
#include <puppet/drivers/EventLoop.hpp>
#include <puppet/drivers/FakeTouchDevice.hpp>
#include <puppet/drivers/FakeV4l2Device.hpp>
#include <puppet/drivers/FrameDecode.hpp>
#include <puppet/drivers/V4l2Camera.hpp>
#include <puppet/testing/Allocations.hpp>

namespace puppet::drivers {
namespace {

using namespace std::chrono_literals;

struct Count : puppet::testing::CountAllocations {
    long n() const { return static_cast<long>(count()); }
};

TEST(DeviceAllocations, LoopRoundsWithFdsAndTimers) {
    EventLoop loop;
    Pipe p = makePipe();
    const int fd = p.read.get();
    FdWatch w(loop, fd, POLLIN, [fd](short) {
        char c;
        (void)::read(fd, &c, 1);
    });
    Timer t(loop, [] {});
    const char c = 'x';
    for (int i = 0; i < 10; ++i) {  // warm up
        (void)::write(p.write.get(), &c, 1);
        t.start(0ns);
        ASSERT_TRUE(loop.runOnce(0ns));
    }
    Count count;
    for (int i = 0; i < 1000; ++i) {
        (void)::write(p.write.get(), &c, 1);
        t.start(0ns);
        (void)loop.runOnce(0ns);
    }
    EXPECT_EQ(count.n(), 0);
}

TEST(DeviceAllocations, TouchFramesThroughTheEvdevReader) {
    FakeClock clock;
    EventLoop loop(clock);
    FakeTouchDevice device(clock);
    TouchConfig config;
    EvdevTouchscreen screen(loop, device.opener(), config);
    long gestures = 0;
    long contacts = 0;
    screen.setGestureHandler([&](const Gesture&) { ++gestures; });
    screen.setContactHandler(
        [&](std::span<const TouchContact> c) { contacts += static_cast<long>(c.size()); });
    device.down(0, 100, 100);
    device.down(1, 600, 300);
    device.frame();
    for (int i = 0; i < 10; ++i) {
        device.move(0, 100 + 5 * i, 100);
        device.frame();
        clock.advance(8ms);
        ASSERT_TRUE(loop.runOnce(0ns));
    }
    Count count;
    for (int i = 0; i < 500; ++i) {
        device.move(0, 150 + i % 400, 100 + i % 200);
        device.move(1, 600 - i % 400, 300);
        device.frame();
        clock.advance(8ms);
        (void)loop.runOnce(0ns);
    }
    EXPECT_EQ(count.n(), 0);
    EXPECT_GT(contacts, 1000);
    EXPECT_GT(gestures, 400);  // drag moves
}

TEST(DeviceAllocations, YuyvPreviewDecodeReusesItsBuffer) {
    cv::Mat frame(480, 640, CV_8UC3, cv::Scalar(80, 120, 200));
    std::vector<std::uint8_t> yuyv;
    encodeYuyv(frame, yuyv);
    cv::Mat bgr;
    ASSERT_TRUE(decodeFrame(PixelFormat::Yuyv, yuyv, 640, 480, 0, bgr));
    cv::setNumThreads(0);  // OpenCV's thread pool hands out jobs on the heap
    ASSERT_TRUE(decodeFrame(PixelFormat::Yuyv, yuyv, 640, 480, 0, bgr));
    Count count;
    for (int i = 0; i < 20; ++i) {
        (void)decodeFrame(PixelFormat::Yuyv, yuyv, 640, 480, 0, bgr);
    }
    EXPECT_EQ(count.n(), 0);
}

TEST(DeviceAllocations, V4l2YuyvPreviewFramesThroughTheLoop) {
    cv::setNumThreads(0);
    FakeV4l2Config fc;
    fc.formats = {{V4L2_PIX_FMT_YUYV, {{640, 480}}}};
    fc.scene = cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 140, 210));
    FakeV4l2Device device(fc);
    device.setRecordCalls(false);
    EventLoop loop;
    V4l2CameraConfig config;
    V4l2Camera camera(loop, config, device);
    long frames = 0;
    camera.setFrameHandler([&](const Frame& f) { frames += f.bgr.cols == 640; });
    ASSERT_TRUE(camera.startPreview());
    for (int i = 0; i < 5; ++i) {
        ASSERT_TRUE(device.deliverFrame());
        ASSERT_TRUE(loop.runOnce(0ns));
    }
    Count count;
    for (int i = 0; i < 200; ++i) {
        device.deliverFrame();
        (void)loop.runOnce(0ns);
    }
    EXPECT_EQ(count.n(), 0);
    EXPECT_EQ(frames, 205);
}

}  // namespace
}  // namespace puppet::drivers
