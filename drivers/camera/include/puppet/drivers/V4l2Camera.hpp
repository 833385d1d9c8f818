#pragma once

// V4L2 capture for USB document cameras and webcams (uvcvideo), written against V4l2Sys so the
// whole ioctl sequence runs against a fake device layer in tests:
//   open -> VIDIOC_QUERYCAP (video capture + streaming) -> VIDIOC_ENUM_FMT / ENUM_FRAMESIZES
//   (MJPEG, JPEG, YUYV) -> choose the still mode (largest within maxStill) and the preview mode
//   (smallest at least `preview`, same aspect) -> per stream: S_FMT (read back), S_PARM,
//   REQBUFS(MMAP), QUERYBUF + mmap, QBUF, STREAMON; frames: the fd in the loop, DQBUF, decode,
//   QBUF; stop: STREAMOFF, munmap, REQBUFS(0).
// A still switches to the still mode, drops stillSkipFrames frames, keeps one, and goes back to
// the preview mode. No frame for frameTimeout restarts the stream (Timeout); repeated timeouts,
// ENODEV or POLLERR close the device (Disconnected) and it is looked for again every
// reconnectInterval, by bus then card name (Reconnected); the preview resumes by itself. A wanted
// preview that does not start for another reason (EBUSY, no USB bandwidth) is reported (Error)
// and tried again every reconnectInterval.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <sys/types.h>
#include <vector>

#include <puppet/drivers/Camera.hpp>
#include <puppet/drivers/FrameDecode.hpp>

namespace puppet::drivers {

// The system calls the V4L2 backend makes; errors as the C calls report them (-1 / MAP_FAILED
// and errno). The loop polls the fd itself, so a fake must hand out a real pollable fd.
class V4l2Sys {
public:
    virtual ~V4l2Sys() = default;
    virtual int open(const std::string& path, int flags) = 0;
    virtual int close(int fd) = 0;
    virtual int ioctl(int fd, unsigned long request, void* arg) = 0;
    virtual void* mmap(std::size_t length, int prot, int flags, int fd, off_t offset) = 0;
    virtual int munmap(void* address, std::size_t length) = 0;
    // The video device nodes present now (/dev/video*), sorted.
    virtual std::vector<std::string> listDevices() = 0;
};
// The kernel's. Never destroyed.
V4l2Sys& systemV4l2();

// The owner of one fd opened through a V4l2Sys: closed through it, once.
class V4l2Fd {
public:
    V4l2Fd() = default;
    V4l2Fd(V4l2Sys& sys, int fd) : sys_(&sys), fd_(fd) {}
    V4l2Fd(const V4l2Fd&) = delete;
    V4l2Fd& operator=(const V4l2Fd&) = delete;
    V4l2Fd(V4l2Fd&& o) noexcept : sys_(o.sys_), fd_(std::exchange(o.fd_, -1)) {}
    V4l2Fd& operator=(V4l2Fd&& o) noexcept {
        if (this != &o) {
            reset();
            sys_ = o.sys_;
            fd_ = std::exchange(o.fd_, -1);
        }
        return *this;
    }
    ~V4l2Fd() { reset(); }
    int get() const { return fd_; }
    explicit operator bool() const { return fd_ >= 0; }
    void reset() {
        if (fd_ >= 0) {
            sys_->close(std::exchange(fd_, -1));
        }
    }

private:
    V4l2Sys* sys_ = nullptr;
    int fd_ = -1;
};

struct V4l2SizeRange {
    // A discrete size has min == max and step 0.
    int minWidth = 0, maxWidth = 0, stepWidth = 0;
    int minHeight = 0, maxHeight = 0, stepHeight = 0;
};
struct V4l2FormatOffer {
    std::uint32_t fourcc = 0;
    std::string description;
    std::vector<V4l2SizeRange> sizes;
};
struct V4l2Mode {
    std::uint32_t fourcc = 0;
    int width = 0;
    int height = 0;
    bool operator==(const V4l2Mode&) const = default;
};

// The largest area within maxStill over MJPEG, JPEG and YUYV; on equal sizes MJPEG (a USB 2 link
// carries YUYV at full resolution at a few frames per second at best).
std::optional<V4l2Mode> chooseStillMode(std::span<const V4l2FormatOffer> offers, Size maxStill);
// The smallest size at least `wanted` with the still's aspect ratio (within 3 %), else the
// smallest at least `wanted`, else the largest; YUYV when offered at that size up to 1024x768
// (no JPEG decode per frame), else MJPEG.
std::optional<V4l2Mode> choosePreviewMode(std::span<const V4l2FormatOffer> offers, Size wanted,
                                          const V4l2Mode& still);
std::string fourccName(std::uint32_t fourcc);
std::optional<PixelFormat> pixelFormatOf(std::uint32_t fourcc);

class V4l2Camera final : public Camera {
public:
    // Borrows `sys` and `loop`. Throws std::runtime_error if no usable camera is there now.
    V4l2Camera(EventLoop& loop, const V4l2CameraConfig& config, V4l2Sys& sys = systemV4l2());
    ~V4l2Camera() override;

    std::string_view backendName() const override { return "v4l2"; }
    std::string description() const override;
    bool connected() const override { return static_cast<bool>(fd_); }
    Status startPreview() override;
    void stopPreview() override;
    bool previewWanted() const override { return wantPreview_; }
    Status captureStill(StillHandler done) override;

    const std::vector<V4l2FormatOffer>& offers() const { return offers_; }
    const V4l2Mode& previewMode() const { return previewMode_; }
    const V4l2Mode& stillMode() const { return stillMode_; }
    // What is streaming now (fourcc 0: nothing).
    const V4l2Mode& activeMode() const { return active_; }
    struct Stats {
        std::uint64_t frames = 0;
        std::uint64_t dropped = 0;  // corrupt, truncated or error-flagged buffers
        std::uint64_t timeouts = 0;
        std::uint64_t reconnects = 0;
    };
    const Stats& stats() const { return stats_; }

private:
    enum class Stream { None, Preview, Still };
    struct Buffer;

    Status openDevice();
    Status negotiate();
    Status startStream(Stream which);
    void stopStream();
    void closeDevice();
    void lost(const std::string& why);
    void previewFailed(const Error& e);
    void onReadable(short revents);
    void onFrameTimeout();
    void onStillTimeout();
    void tryReconnect();
    void finishStill(Result<Frame> result);
    int xioctl(unsigned long request, void* arg);

    EventLoop& loop_;
    V4l2CameraConfig config_;
    V4l2Sys& sys_;
    V4l2Fd fd_;
    std::string path_;
    std::string card_, driver_, bus_;
    std::vector<V4l2FormatOffer> offers_;
    V4l2Mode previewMode_, stillMode_, active_;
    Stream stream_ = Stream::None;
    int stride_ = 0;
    std::vector<std::unique_ptr<Buffer>> buffers_;
    std::unique_ptr<FdWatch> watch_;
    Timer frameTimer_;
    Timer stillTimer_;
    Timer reconnectTimer_;
    bool wantPreview_ = false;
    bool previewRetrying_ = false;  // a wanted preview did not start; reconnectTimer_ retries it
    StillHandler pendingStill_;
    int skipLeft_ = 0;
    int timeoutsInRow_ = 0;
    cv::Mat bgr_;  // the preview frame, reused
    Stats stats_;
};

}  // namespace puppet::drivers
