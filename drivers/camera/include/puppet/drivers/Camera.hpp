#pragma once

// The camera that photographs the child's drawing: a modest preview stream to frame the page,
// and a still at full resolution. Frames arrive on the loop's thread as BGR cv::Mat. Problems
// (a corrupt frame, a timeout, an unplugged camera) are reported as DeviceEvents, never thrown:
// the kiosk keeps running, says what happened, and the driver recovers when it can.
//
// Backends: V4L2 (USB document cameras and webcams, V4l2Camera.hpp), libcamera (the board's
// camera module, LibcameraCamera.hpp, when PUPPET_HAVE_LIBCAMERA), a fake (FakeCamera.hpp:
// images from files with faults on demand), and null.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include <opencv2/core.hpp>

#include <puppet/base/Result.hpp>
#include <puppet/drivers/Device.hpp>
#include <puppet/drivers/EventLoop.hpp>

namespace puppet::drivers {

struct Size {
    int width = 0;
    int height = 0;
};

struct Frame {
    // CV_8UC3, BGR. Preview frames borrow the driver's buffer: valid during the callback only
    // (clone() to keep one). Stills are owned by the receiver.
    cv::Mat bgr;
    Instant time{};  // when the sensor captured it (the driver's timestamp) or when it arrived
    std::uint64_t sequence = 0;
};
using FrameHandler = std::function<void(const Frame&)>;
// Exactly one call per captureStill(): the still, or why there is none.
using StillHandler = std::function<void(Result<Frame>)>;

struct V4l2CameraConfig {
    // The device node; empty: the first video-capture device (whose card name or bus contains
    // `match`, when set). After an unplug the camera is found again by its bus (the same USB
    // port), then by its card name, since it may come back as another /dev/videoN.
    std::string device = "/dev/video0";
    std::string match;
    Size preview{640, 480};     // the smallest offered size at least this big, like the still's
    double previewFps = 30;     // asked for with VIDIOC_S_PARM (the driver picks the nearest)
    Size maxStill{4096, 3072};  // the still is the largest offered size within this
    int bufferCount = 4;
    Duration frameTimeout = std::chrono::seconds(2);  // then Timeout, and the stream restarts
    int timeoutsBeforeReopen = 2;                     // then the device is closed and reopened
    Duration stillTimeout = std::chrono::seconds(5);
    int stillSkipFrames = 2;  // frames dropped after switching mode (auto-exposure settles)
    Duration reconnectInterval = std::chrono::seconds(1);
};

// Stream sizes for a camera whose image signal processor scales the sensor's whole picture to
// any size (libcamera), so that the preview and the still see the same field of view, never
// cropped to another aspect ratio and never scaled up. Even sides; 0x0 in, 0x0 out.
// The still: the sensor's size when it fits within `bound` (0x0: no bound), else the largest size
// of the sensor's aspect ratio within it.
Size stillSizeWithin(Size sensor, Size bound);
// The preview: the smallest size of the sensor's aspect ratio at least `wanted` (and no larger
// than the sensor).
Size previewSizeAtLeast(Size sensor, Size wanted);

struct LibcameraConfig {
    std::string cameraId;  // empty: the first camera
    // With the sensor's size known (its PixelArraySize), the streams are previewSizeAtLeast() and
    // stillSizeWithin() of these; else these are asked for as they are.
    Size preview{640, 480};
    Size still{0, 0};  // 0x0: the sensor's full resolution
    Duration stillTimeout = std::chrono::seconds(5);
    // No usable frame for this long while streaming: Timeout, and the stream restarts; after
    // timeoutsBeforeReopen of them in a row the camera is released and set up again (every
    // reconnectInterval until that works), as a stalled pipeline or a USB camera behind
    // libcamera needs.
    Duration frameTimeout = std::chrono::seconds(2);
    int timeoutsBeforeReopen = 2;
    Duration reconnectInterval = std::chrono::seconds(1);
};

struct FakeCameraConfig {
    std::string source;  // an image file, or a folder whose images are shown in name order
    Size preview{640, 480};
    double fps = 15;
    Duration frameTimeout = std::chrono::seconds(2);
    Duration stillTimeout = std::chrono::seconds(5);
    Duration frameInterval() const;
};

struct CameraConfig {
    std::string backend = "auto";  // "v4l2", "libcamera", "fake", "null" or "auto"
    V4l2CameraConfig v4l2;
    LibcameraConfig libcamera;
    FakeCameraConfig fake;
};

class Camera {
public:
    virtual ~Camera() = default;
    virtual std::string_view backendName() const = 0;
    // "HD USB Camera (uvcvideo, usb-0000:01:00.0-1.2) at /dev/video0", for the maintenance screen.
    virtual std::string description() const = 0;
    virtual bool connected() const = 0;

    // Starts the preview stream; frames go to the frame handler. If the camera is gone, returns
    // the reason but remembers the wish: the preview resumes when the camera is back.
    virtual Status startPreview() = 0;
    virtual void stopPreview() = 0;
    virtual bool previewWanted() const = 0;
    // One still at full resolution, delivered to `done` on the loop's thread (the preview pauses
    // meanwhile and resumes after). Fails at once if a still is already pending or there is no
    // camera.
    virtual Status captureStill(StillHandler done) = 0;

    void setFrameHandler(FrameHandler handler) { frames_ = std::move(handler); }
    void setStatusHandler(DeviceEventHandler handler) { status_ = std::move(handler); }

protected:
    void emitFrame(const Frame& f) const {
        if (frames_) {
            frames_(f);
        }
    }
    void report(DeviceEventKind kind, std::string message, Instant time) const;
    // A damaged frame, reported (Dropped, logged) at most once per kDroppedReportInterval with
    // the count since the last report: a camera sending bad frames would otherwise log 30 lines
    // a second and push the line that explains it off the staff screen.
    void reportDropped(std::string message, Instant time);
    // A frame that decoded: ends a run of damaged ones.
    void decodedFrame();
    // Passes an event on without logging it (a wrapper of a camera that logged it already).
    void forward(const DeviceEvent& e) const {
        if (status_) {
            status_(e);
        }
    }

private:
    FrameHandler frames_;
    DeviceEventHandler status_;
    std::uint64_t droppedRun_ = 0;         // damaged frames since the last good one
    std::uint64_t droppedUnreported_ = 0;  // damaged frames not reported yet
    bool reportedDrop_ = false;
    Instant lastDropReport_{};
};

inline constexpr Duration kDroppedReportInterval = std::chrono::seconds(10);

// No camera at start (a USB camera plugged in later, or one that enumerates after the service
// started): says so like NullCamera, and asks `open` for one every `interval`. When one opens it
// takes over: Reconnected is reported and a preview that was asked for starts.
class WaitingCamera final : public Camera {
public:
    // Returns a camera, or nullptr with `why` set; called on the loop's thread, must not log
    // every attempt.
    using Opener = std::function<std::unique_ptr<Camera>(std::string& why)>;
    WaitingCamera(EventLoop& loop, Opener open, std::string why,
                  Duration interval = std::chrono::seconds(1));

    std::string_view backendName() const override;
    std::string description() const override;
    bool connected() const override { return inner_ && inner_->connected(); }
    Status startPreview() override;
    void stopPreview() override;
    bool previewWanted() const override { return wantPreview_; }
    Status captureStill(StillHandler done) override;

private:
    void look();

    EventLoop& loop_;
    Opener open_;
    std::string why_;
    Duration interval_;
    Timer timer_;
    std::unique_ptr<Camera> inner_;
    bool wantPreview_ = false;
};

// No camera: says so on every request.
class NullCamera final : public Camera {
public:
    explicit NullCamera(std::string why = "no camera is connected") : why_(std::move(why)) {}
    std::string_view backendName() const override { return "null"; }
    std::string description() const override { return "no camera (" + why_ + ")"; }
    bool connected() const override { return false; }
    Status startPreview() override { return fail(Errc::NotFound, why_); }
    void stopPreview() override {}
    bool previewWanted() const override { return false; }
    Status captureStill(StillHandler) override { return fail(Errc::NotFound, why_); }

private:
    std::string why_;
};

// The configured backend, then libcamera (if built), then V4L2, then null ("fake" only when
// asked for); every failure is logged and kept. With no camera, a WaitingCamera looks again
// every second: the configured backend and V4L2, libcamera only every kLibcameraRetryEvery-th
// time (each try starts a camera manager).
inline constexpr std::uint64_t kLibcameraRetryEvery = 30;
Opened<Camera> openCamera(EventLoop& loop, const CameraConfig& config);

}  // namespace puppet::drivers
