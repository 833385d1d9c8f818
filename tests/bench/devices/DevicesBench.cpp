// Per-frame device paths: decoding camera buffers, a V4L2 preview frame end to end on the fake
// device, the protocol B state machine, one event-loop round, a gallery save.

#include <chrono>
#include <linux/videodev2.h>
#include <optional>
#include <unistd.h>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/base/Log.hpp>
#include <puppet/drivers/EventLoop.hpp>
#include <puppet/drivers/FakeTouchDevice.hpp>
#include <puppet/drivers/FakeV4l2Device.hpp>
#include <puppet/drivers/FrameDecode.hpp>
#include <puppet/drivers/Gallery.hpp>
#include <puppet/drivers/MemoryFileSystem.hpp>
#include <puppet/drivers/MultiTouch.hpp>
#include <puppet/drivers/V4l2Camera.hpp>
#include <puppet/testing/TestData.hpp>

namespace {

using namespace puppet::drivers;
using namespace std::chrono_literals;

cv::Mat photo(int w, int h) {
    cv::Mat img;
    if (auto p = puppet::testing::dataPath("animated-drawings/drawings/garlic.png")) {
        img = cv::imread(p->string(), cv::IMREAD_COLOR);
    }
    if (img.empty()) {
        img = cv::Mat(h, w, CV_8UC3);
        cv::randu(img, 0, 255);
        cv::GaussianBlur(img, img, cv::Size(9, 9), 3);
    }
    cv::Mat out;
    cv::resize(img, out, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    return out;
}

void BM_DecodeMjpeg(benchmark::State& state) {
    const int w = static_cast<int>(state.range(0));
    const int h = static_cast<int>(state.range(1));
    std::vector<std::uint8_t> jpeg;
    cv::imencode(".jpg", photo(w, h), jpeg, {cv::IMWRITE_JPEG_QUALITY, 90});
    cv::Mat bgr;
    for (auto _ : state) {
        auto s = decodeFrame(PixelFormat::Mjpeg, jpeg, w, h, 0, bgr);
        benchmark::DoNotOptimize(s);
    }
    state.SetLabel(std::to_string(jpeg.size() / 1024) + " KiB");
}
BENCHMARK(BM_DecodeMjpeg)->Args({640, 480})->Args({1600, 1200})->Unit(benchmark::kMillisecond);

void BM_DecodeYuyv(benchmark::State& state) {
    const int w = static_cast<int>(state.range(0));
    const int h = static_cast<int>(state.range(1));
    std::vector<std::uint8_t> yuyv;
    encodeYuyv(photo(w, h), yuyv);
    cv::Mat bgr;
    for (auto _ : state) {
        auto s = decodeFrame(PixelFormat::Yuyv, yuyv, w, h, 0, bgr);
        benchmark::DoNotOptimize(s);
    }
}
BENCHMARK(BM_DecodeYuyv)->Args({640, 480})->Args({1280, 720})->Unit(benchmark::kMillisecond);

// DQBUF, decode, QBUF and the frame callback through the real loop, on the fake device.
void BM_V4l2PreviewFrame(benchmark::State& state) {
    FakeV4l2Config fc;
    fc.scene = photo(640, 480);
    fc.formats = {{static_cast<std::uint32_t>(state.range(0)), {{640, 480}}}};
    FakeV4l2Device device(fc);
    EventLoop loop;
    V4l2CameraConfig config;
    config.device = "/dev/video0";
    V4l2Camera camera(loop, config, device);
    std::uint64_t frames = 0;
    camera.setFrameHandler([&](const Frame&) { ++frames; });
    if (!camera.startPreview()) {
        state.SkipWithError("preview did not start");
        return;
    }
    for (auto _ : state) {
        device.deliverFrame();
        (void)loop.runOnce(0ns);
        state.PauseTiming();
        device.clearCalls();  // the fake's call log is not part of the driver
        state.ResumeTiming();
    }
    state.counters["frames"] = static_cast<double>(frames);
}
BENCHMARK(BM_V4l2PreviewFrame)
    ->Arg(V4L2_PIX_FMT_YUYV)
    ->Arg(V4L2_PIX_FMT_MJPEG)
    ->Unit(benchmark::kMicrosecond);

// One two-finger frame of protocol B records (9 records) through the state machine.
void BM_MtStateMachineFrame(benchmark::State& state) {
    MtStateMachine mt(fakeTouchCaps());
    const Instant t = Instant{} + 100s;
    std::vector<input_event> frame = {
        makeEvent(t, EV_ABS, ABS_MT_SLOT, 0),       makeEvent(t, EV_ABS, ABS_MT_POSITION_X, 0),
        makeEvent(t, EV_ABS, ABS_MT_POSITION_Y, 0), makeEvent(t, EV_ABS, ABS_MT_SLOT, 1),
        makeEvent(t, EV_ABS, ABS_MT_POSITION_X, 0), makeEvent(t, EV_ABS, ABS_MT_POSITION_Y, 0),
        makeEvent(t, EV_SYN, SYN_REPORT, 0)};
    std::vector<input_event> start = {
        makeEvent(t, EV_ABS, ABS_MT_SLOT, 0), makeEvent(t, EV_ABS, ABS_MT_TRACKING_ID, 1),
        makeEvent(t, EV_ABS, ABS_MT_SLOT, 1), makeEvent(t, EV_ABS, ABS_MT_TRACKING_ID, 2),
        makeEvent(t, EV_SYN, SYN_REPORT, 0)};
    for (const auto& ev : start) {
        mt.feed(ev, nullptr);
    }
    int x = 0;
    std::size_t changes = 0;
    for (auto _ : state) {
        x = (x + 1) % 700;
        frame[1].value = frame[4].value = x;
        frame[2].value = frame[5].value = x / 2;
        for (const auto& ev : frame) {
            if (mt.feed(ev, nullptr)) {
                changes += mt.changes().size();
            }
        }
    }
    benchmark::DoNotOptimize(changes);
}
BENCHMARK(BM_MtStateMachineFrame);

// One loop round over 8 watched pipes, one of them ready, and 4 armed timers.
void BM_EventLoopRound(benchmark::State& state) {
    EventLoop loop;
    std::vector<Pipe> pipes;
    std::vector<std::unique_ptr<FdWatch>> watches;
    for (int i = 0; i < 8; ++i) {
        pipes.push_back(makePipe());
    }
    for (auto& p : pipes) {
        const int fd = p.read.get();
        watches.push_back(std::make_unique<FdWatch>(loop, fd, POLLIN, [fd](short) {
            char c;
            (void)::read(fd, &c, 1);
        }));
    }
    std::vector<std::unique_ptr<Timer>> timers;
    for (int i = 0; i < 4; ++i) {
        timers.push_back(std::make_unique<Timer>(loop, [] {}));
        timers.back()->start(std::chrono::hours(1));
    }
    const char c = 'x';
    for (auto _ : state) {
        (void)::write(pipes[3].write.get(), &c, 1);
        auto r = loop.runOnce(0ns);
        benchmark::DoNotOptimize(r);
    }
}
BENCHMARK(BM_EventLoopRound);

// Saving a 200 KiB rig with a thumbnail (encode, checksum, the atomic write protocol) into a
// gallery at its bound, the kiosk's usual state: each save also removes the oldest entry.
void BM_GallerySave(benchmark::State& state) {
    MemoryFileSystem fs;
    puppet::drivers::GalleryConfig config;
    config.root = "/gallery";
    config.maxEntries = 8;
    auto g = Gallery::open(fs, config);
    if (!g) {
        state.SkipWithError(g.error().message.c_str());
        return;
    }
    GalleryEntry e;
    e.name = "bench";
    e.rig.assign(200 * 1024, 7);
    cv::imencode(".png", photo(160, 120), e.thumbnail);
    puppet::log::setMinLevel(puppet::log::Level::Warning);  // not an info line per eviction
    for (auto _ : state) {
        auto id = (*g)->save(e);
        if (!id) {
            state.SkipWithError(id.error().message.c_str());
            break;
        }
        benchmark::DoNotOptimize(id);
    }
    puppet::log::setMinLevel(puppet::log::Level::Info);
}
BENCHMARK(BM_GallerySave)->Unit(benchmark::kMicrosecond);

}  // namespace
