#pragma once

// A simulated V4L2 capture device behind V4l2Sys, for tests (the ioctl sequence, faults) and
// for running the V4L2 path on a machine without cameras. It answers QUERYCAP, ENUM_FMT,
// ENUM_FRAMESIZES, S_FMT, S_PARM, REQBUFS, QUERYBUF, QBUF, DQBUF, STREAMON and STREAMOFF like
// uvcvideo, hands out mmap memory for its buffers, and its fd is the read end of a real pipe
// that becomes readable when a frame is done, so the real event loop polls it. Frames are a real
// image encoded for the negotiated mode (MJPEG with cv::imencode, YUYV with encodeYuyv).
// Like UVC, it shows a second node (a metadata device) that a driver must skip.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include <puppet/drivers/UniqueFd.hpp>
#include <puppet/drivers/V4l2Camera.hpp>

namespace puppet::drivers {

struct FakeV4l2Format {
    std::uint32_t fourcc = 0;
    std::vector<std::pair<int, int>> sizes;  // discrete sizes
};

struct FakeV4l2Config {
    std::string path = "/dev/video0";  // the capture node; /dev/video1 is then the metadata node
    std::string card = "Fake Document Camera";
    std::string busInfo = "usb-0000:01:00.0-1.2";
    std::string driver = "uvcvideo";
    std::vector<FakeV4l2Format> formats;  // empty: a typical document camera (see .cpp)
    cv::Mat scene;                        // BGR; every frame shows it, resized to the mode
    int jpegQuality = 90;
    // The capture node says V4L2_CAP_IO_MC, like the Pi 5's rp1-cfe nodes (streams only once
    // libcamera has set its media pipeline up).
    bool mediaController = false;
};

class FakeV4l2Device final : public V4l2Sys {
public:
    // Buffer timestamps come from `clock` (borrowed).
    explicit FakeV4l2Device(FakeV4l2Config config, const Clock& clock = monotonicClock());
    ~FakeV4l2Device() override;

    int open(const std::string& path, int flags) override;
    int close(int fd) override;
    int ioctl(int fd, unsigned long request, void* arg) override;
    void* mmap(std::size_t length, int prot, int flags, int fd, off_t offset) override;
    int munmap(void* address, std::size_t length) override;
    std::vector<std::string> listDevices() override;

    // Completes one frame into the oldest queued buffer and wakes the reader. False when not
    // streaming or no buffer is queued (the frame is lost, as on a real device).
    bool deliverFrame();
    // Faults, each for the next delivered frame.
    void corruptNextFrame() { fault_ = Fault::Corrupt; }
    void truncateNextFrame() { fault_ = Fault::Truncate; }
    void flagErrorOnNextFrame() { fault_ = Fault::ErrorFlag; }
    // The next call of `request` fails with `err`.
    void failNextIoctl(unsigned long request, int err) { failures_[request] = err; }
    // The driver rounds every requested size down to a multiple of 16 (like some bridges).
    void setRoundsSizes(bool yes) { roundSizes_ = yes; }
    // Unplugged: the pipe's writer closes (POLLHUP), every call on the old fd fails with ENODEV,
    // the nodes disappear. Plugged back, maybe under another node name.
    void unplug();
    void plug(std::optional<std::string> newPath = std::nullopt);

    // Every call, in order: "open /dev/video0", "QUERYCAP", "S_FMT MJPG 3264x2448", "REQBUFS 4",
    // "QUERYBUF 0", "mmap 0", "QBUF 0", "STREAMON", "DQBUF 0", "STREAMOFF", "munmap 0",
    // "REQBUFS 0", "close" (ENUM_* calls are left out: there are dozens).
    const std::vector<std::string>& calls() const { return calls_; }
    void clearCalls() { calls_.clear(); }
    // Off: nothing is logged (for allocation tests and benchmarks of the driver alone).
    void setRecordCalls(bool yes) { record_ = yes; }
    bool streaming() const { return streaming_; }
    double requestedFps() const { return fps_; }  // the last VIDIOC_S_PARM's rate
    int openFds() const { return static_cast<int>(open_.size()); }
    int mappedBuffers() const;
    std::uint32_t framesDelivered() const { return sequence_; }
    // The negotiated mode of the last S_FMT.
    std::uint32_t fourcc() const { return fourcc_; }
    int width() const { return width_; }
    int height() const { return height_; }

private:
    enum class Fault { None, Corrupt, Truncate, ErrorFlag };
    struct Buf {
        std::vector<std::uint8_t> memory;
        bool queued = false;
        bool done = false;
        bool mapped = false;
        std::uint32_t bytesused = 0;
        std::uint32_t flags = 0;
        std::uint32_t sequence = 0;
        Instant time{};
    };
    struct OpenFd {
        UniqueFd read;
        UniqueFd write;
        bool meta = false;
        bool dead = false;  // opened before an unplug
    };
    int fail(int err);
    void log(std::string call) {
        if (record_) {
            calls_.push_back(std::move(call));
        }
    }
    std::string metaPath() const;
    void encodePayload();
    void releaseBuffers();

    FakeV4l2Config config_;
    const Clock& clock_;
    bool plugged_ = true;
    std::map<int, OpenFd> open_;
    int owner_ = -1;  // the fd that owns the buffers
    std::vector<Buf> buffers_;
    std::vector<std::uint32_t> doneQueue_;  // oldest first; at most the buffer count
    bool streaming_ = false;
    double fps_ = 0;
    std::uint32_t fourcc_ = 0;
    int width_ = 0;
    int height_ = 0;
    std::vector<std::uint8_t> payload_;  // the encoded scene for the current mode
    std::uint32_t sequence_ = 0;
    Fault fault_ = Fault::None;
    bool roundSizes_ = false;
    std::map<unsigned long, int> failures_;
    std::vector<std::string> calls_;
    bool record_ = true;
};

}  // namespace puppet::drivers
