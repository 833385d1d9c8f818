#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <linux/videodev2.h>
#include <poll.h>
#include <stdexcept>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <tuple>
#include <unistd.h>
#include <utility>

#include <puppet/base/Log.hpp>
#include <puppet/drivers/V4l2Camera.hpp>

namespace puppet::drivers {

namespace {

constexpr std::string_view kComponent = "camera";

class PosixV4l2 final : public V4l2Sys {
public:
    int open(const std::string& path, int flags) override { return ::open(path.c_str(), flags); }
    int close(int fd) override { return ::close(fd); }
    int ioctl(int fd, unsigned long request, void* arg) override {
        return ::ioctl(fd, request, arg);
    }
    void* mmap(std::size_t length, int prot, int flags, int fd, off_t offset) override {
        return ::mmap(nullptr, length, prot, flags, fd, offset);
    }
    int munmap(void* address, std::size_t length) override { return ::munmap(address, length); }
    std::vector<std::string> listDevices() override {
        std::vector<std::pair<int, std::string>> found;
        std::error_code ec;
        for (const auto& e : std::filesystem::directory_iterator("/dev", ec)) {
            const std::string name = e.path().filename().string();
            if (name.rfind("video", 0) == 0 && name.size() > 5 &&
                std::all_of(name.begin() + 5, name.end(),
                            [](char c) { return c >= '0' && c <= '9'; })) {
                found.emplace_back(std::stoi(name.substr(5)), e.path().string());
            }
        }
        std::sort(found.begin(), found.end());
        std::vector<std::string> out;
        for (auto& f : found) {
            out.push_back(std::move(f.second));
        }
        return out;
    }
};

bool usable(std::uint32_t fourcc) {
    return fourcc == V4L2_PIX_FMT_MJPEG || fourcc == V4L2_PIX_FMT_JPEG ||
           fourcc == V4L2_PIX_FMT_YUYV;
}

bool isJpeg(std::uint32_t fourcc) {
    return fourcc == V4L2_PIX_FMT_MJPEG || fourcc == V4L2_PIX_FMT_JPEG;
}

// The size a range offers closest to (at most) `cap`, or the smallest if even that is above.
std::pair<int, int> largestWithin(const V4l2SizeRange& r, Size cap) {
    auto pick = [](int lo, int hi, int step, int limit) {
        if (step <= 0 || hi <= lo) {
            return lo;
        }
        const int top = std::clamp(limit, lo, hi);
        return lo + (top - lo) / step * step;
    };
    return {pick(r.minWidth, r.maxWidth, r.stepWidth, cap.width),
            pick(r.minHeight, r.maxHeight, r.stepHeight, cap.height)};
}

// Every concrete size an offer lists, plus for ranges the sizes nearest to `wanted` and the cap.
std::vector<std::pair<int, int>> sizesOf(const V4l2FormatOffer& offer, Size wanted, Size cap) {
    std::vector<std::pair<int, int>> out;
    for (const auto& r : offer.sizes) {
        if (r.stepWidth == 0 || (r.minWidth == r.maxWidth && r.minHeight == r.maxHeight)) {
            out.emplace_back(r.minWidth, r.minHeight);
            continue;
        }
        out.push_back(largestWithin(r, cap));
        // The smallest step at least `wanted`.
        auto up = [](int lo, int hi, int step, int want) {
            if (want <= lo) {
                return lo;
            }
            const int k = (want - lo + step - 1) / step;
            return std::min(hi, lo + k * step);
        };
        out.emplace_back(up(r.minWidth, r.maxWidth, r.stepWidth, wanted.width),
                         up(r.minHeight, r.maxHeight, r.stepHeight, wanted.height));
    }
    return out;
}

}  // namespace

V4l2Sys& systemV4l2() {
    static PosixV4l2* sys = new PosixV4l2();  // never destroyed: drivers may outlive statics
    return *sys;
}

std::string fourccName(std::uint32_t fourcc) {
    std::string s(4, ' ');
    for (int i = 0; i < 4; ++i) {
        const char c = static_cast<char>((fourcc >> (8 * i)) & 0xff);
        s[static_cast<std::size_t>(i)] = (c >= 32 && c < 127) ? c : '?';
    }
    return s;
}

std::optional<PixelFormat> pixelFormatOf(std::uint32_t fourcc) {
    if (isJpeg(fourcc)) {
        return PixelFormat::Mjpeg;
    }
    if (fourcc == V4L2_PIX_FMT_YUYV) {
        return PixelFormat::Yuyv;
    }
    return std::nullopt;
}

std::optional<V4l2Mode> chooseStillMode(std::span<const V4l2FormatOffer> offers, Size maxStill) {
    std::optional<V4l2Mode> best;
    auto area = [](const V4l2Mode& m) {
        return static_cast<long long>(m.width) * static_cast<long long>(m.height);
    };
    for (const auto& offer : offers) {
        if (!usable(offer.fourcc)) {
            continue;
        }
        for (const auto& [w, h] : sizesOf(offer, maxStill, maxStill)) {
            if (w <= 0 || h <= 0 || w > maxStill.width || h > maxStill.height) {
                continue;
            }
            const V4l2Mode m{offer.fourcc, w, h};
            if (!best || area(m) > area(*best) ||
                (area(m) == area(*best) && isJpeg(m.fourcc) && !isJpeg(best->fourcc))) {
                best = m;
            }
        }
    }
    return best;
}

std::optional<V4l2Mode> choosePreviewMode(std::span<const V4l2FormatOffer> offers, Size wanted,
                                          const V4l2Mode& still) {
    const double aspect =
        still.height > 0 ? static_cast<double>(still.width) / still.height : 4.0 / 3.0;
    struct Candidate {
        V4l2Mode mode;
        bool sameAspect;
        bool bigEnough;
        long long area;
    };
    std::vector<Candidate> all;
    const Size cap{std::max(wanted.width, still.width), std::max(wanted.height, still.height)};
    for (const auto& offer : offers) {
        if (!usable(offer.fourcc)) {
            continue;
        }
        for (const auto& [w, h] : sizesOf(offer, wanted, cap)) {
            if (w <= 0 || h <= 0) {
                continue;
            }
            const double a = static_cast<double>(w) / h;
            all.push_back(Candidate{{offer.fourcc, w, h},
                                    std::abs(a - aspect) <= 0.03 * aspect,
                                    w >= wanted.width && h >= wanted.height,
                                    static_cast<long long>(w) * h});
        }
    }
    if (all.empty()) {
        return std::nullopt;
    }
    // Rank: same aspect, then big enough, then (big enough: smallest; else: largest).
    auto better = [](const Candidate& a, const Candidate& b) {
        if (a.sameAspect != b.sameAspect) {
            return a.sameAspect;
        }
        if (a.bigEnough != b.bigEnough) {
            return a.bigEnough;
        }
        if (a.area != b.area) {
            return a.bigEnough ? a.area < b.area : a.area > b.area;
        }
        return false;
    };
    const Candidate* best = &all.front();
    for (const auto& c : all) {
        if (better(c, *best)) {
            best = &c;
        }
    }
    // At that size, YUYV if small enough, else MJPEG.
    const bool preferYuyv = best->mode.width * best->mode.height <= 1024 * 768;
    V4l2Mode chosen = best->mode;
    for (const auto& c : all) {
        if (c.mode.width == chosen.width && c.mode.height == chosen.height &&
            (c.mode.fourcc == V4L2_PIX_FMT_YUYV) == preferYuyv) {
            chosen = c.mode;
            break;
        }
    }
    return chosen;
}

struct V4l2Camera::Buffer {
    Buffer(V4l2Sys& s, void* d, std::size_t n) : sys(s), data(d), length(n) {}
    Buffer(const Buffer&) = delete;
    Buffer& operator=(const Buffer&) = delete;
    ~Buffer() { sys.munmap(data, length); }
    V4l2Sys& sys;
    void* data;
    std::size_t length;
};

V4l2Camera::V4l2Camera(EventLoop& loop, const V4l2CameraConfig& config, V4l2Sys& sys)
    : loop_(loop),
      config_(config),
      sys_(sys),
      frameTimer_(loop, [this] { onFrameTimeout(); }),
      stillTimer_(loop, [this] { onStillTimeout(); }),
      reconnectTimer_(loop, [this] { tryReconnect(); }) {
    if (config_.bufferCount < 2 || config_.bufferCount > 32) {
        throw std::runtime_error("V4L2 buffer count " + std::to_string(config_.bufferCount) +
                                 " is not within 2..32");
    }
    // At least three frames' time: a slow preview rate is not a stalled camera.
    if (config_.previewFps > 0) {
        const auto threeFrames = std::chrono::duration_cast<Duration>(
            std::chrono::duration<double>(3.0 / std::clamp(config_.previewFps, 1.0, 60.0)));
        config_.frameTimeout = std::max(config_.frameTimeout, threeFrames);
    }
    if (auto s = openDevice(); !s) {
        throw std::runtime_error(s.error().message);
    }
}

V4l2Camera::~V4l2Camera() {
    closeDevice();
}

std::string V4l2Camera::description() const {
    return card_ + " (" + driver_ + ", " + bus_ + ") at " + path_ +
           (connected() ? "" : " [disconnected]");
}

int V4l2Camera::xioctl(unsigned long request, void* arg) {
    int r = 0;
    do {
        r = sys_.ioctl(fd_.get(), request, arg);
    } while (r < 0 && errno == EINTR);
    return r;
}

Status V4l2Camera::openDevice() {
    std::vector<std::string> listed = sys_.listDevices();
    std::vector<std::string> candidates;
    if (!config_.device.empty()) {
        candidates.push_back(config_.device);
    }
    const bool reconnecting = !bus_.empty() || !card_.empty();
    if (config_.device.empty() || reconnecting || !config_.match.empty()) {
        for (const auto& p : listed) {
            if (std::find(candidates.begin(), candidates.end(), p) == candidates.end()) {
                candidates.push_back(p);
            }
        }
    }
    if (candidates.empty()) {
        return fail(Errc::NotFound, "no V4L2 camera: no /dev/video* device");
    }
    // Pass 0: the same USB port as before; 1: the same card name; 2: anything that matches.
    std::string why;
    for (int pass = reconnecting ? 0 : 2; pass <= 2; ++pass) {
        for (const auto& path : candidates) {
            const int fd = sys_.open(path, O_RDWR | O_NONBLOCK | O_CLOEXEC);
            if (fd < 0) {
                if (pass == 2) {
                    why += "; " + path + ": " + errnoText(errno);
                }
                continue;
            }
            fd_ = V4l2Fd(sys_, fd);
            v4l2_capability cap{};
            if (xioctl(VIDIOC_QUERYCAP, &cap) < 0) {
                if (pass == 2) {
                    why += "; " + path + ": VIDIOC_QUERYCAP: " + errnoText(errno);
                }
                closeDevice();
                continue;
            }
            const std::uint32_t caps =
                (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
            const std::string card(
                reinterpret_cast<const char*>(cap.card),
                strnlen(reinterpret_cast<const char*>(cap.card), sizeof cap.card));
            const std::string bus(
                reinterpret_cast<const char*>(cap.bus_info),
                strnlen(reinterpret_cast<const char*>(cap.bus_info), sizeof cap.bus_info));
            const std::string driver(
                reinterpret_cast<const char*>(cap.driver),
                strnlen(reinterpret_cast<const char*>(cap.driver), sizeof cap.driver));
            std::string reject;
            if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) {
                reject = "not a video capture device";
            } else if (!(caps & V4L2_CAP_STREAMING)) {
                reject = "no streaming I/O";
            } else if ((caps & V4L2_CAP_IO_MC) != 0 && path != config_.device) {
                // A media-controller node (the Pi 5's rp1-cfe with a camera module, an ISP)
                // streams only once its pipeline is set up: libcamera's, not ours. A USB
                // camera (uvcvideo) never sets it. Named explicitly, it is still tried.
                reject = "a media-controller node (for libcamera)";
            } else if (pass == 0 && bus != bus_) {
                reject = "another port";
            } else if (pass == 1 && card != card_) {
                reject = "another camera";
            } else if (!config_.match.empty() && card.find(config_.match) == std::string::npos &&
                       bus.find(config_.match) == std::string::npos) {
                reject = "'" + card + "' does not match '" + config_.match + "'";
            }
            if (!reject.empty()) {
                if (pass == 2) {
                    why += "; " + path + ": " + reject;
                }
                closeDevice();
                continue;
            }
            // Adopted only if it negotiates: a reconnect looks for the camera we had.
            auto previous = std::tuple(path_, card_, bus_, driver_);
            path_ = path;
            card_ = card;
            bus_ = bus;
            driver_ = driver;
            if (auto s = negotiate(); !s) {
                if (pass == 2) {
                    why += "; " + path + ": " + s.error().message;
                }
                std::tie(path_, card_, bus_, driver_) = std::move(previous);
                closeDevice();
                continue;
            }
            return {};
        }
    }
    return fail(Errc::NotFound, "no usable V4L2 camera" + why);
}

Status V4l2Camera::negotiate() {
    offers_.clear();
    std::string seen;
    for (std::uint32_t i = 0; i < 64; ++i) {
        v4l2_fmtdesc fd{};
        fd.index = i;
        fd.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        if (xioctl(VIDIOC_ENUM_FMT, &fd) < 0) {
            if (errno == EINVAL) {
                break;
            }
            return fail(Errc::DeviceError, "VIDIOC_ENUM_FMT: " + errnoText(errno));
        }
        seen += (seen.empty() ? "" : ", ") + fourccName(fd.pixelformat);
        if (!usable(fd.pixelformat)) {
            continue;
        }
        V4l2FormatOffer offer;
        offer.fourcc = fd.pixelformat;
        offer.description = reinterpret_cast<const char*>(fd.description);
        for (std::uint32_t k = 0; k < 256; ++k) {
            v4l2_frmsizeenum fs{};
            fs.index = k;
            fs.pixel_format = fd.pixelformat;
            if (xioctl(VIDIOC_ENUM_FRAMESIZES, &fs) < 0) {
                break;
            }
            if (fs.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
                const int w = static_cast<int>(fs.discrete.width);
                const int h = static_cast<int>(fs.discrete.height);
                offer.sizes.push_back(V4l2SizeRange{w, w, 0, h, h, 0});
            } else {
                const auto& s = fs.stepwise;
                const bool cont = fs.type == V4L2_FRMSIZE_TYPE_CONTINUOUS;
                offer.sizes.push_back(
                    V4l2SizeRange{static_cast<int>(s.min_width), static_cast<int>(s.max_width),
                                  cont ? 1 : std::max(1, static_cast<int>(s.step_width)),
                                  static_cast<int>(s.min_height), static_cast<int>(s.max_height),
                                  cont ? 1 : std::max(1, static_cast<int>(s.step_height))});
                break;
            }
        }
        if (!offer.sizes.empty()) {
            offers_.push_back(std::move(offer));
        }
    }
    const auto still = chooseStillMode(offers_, config_.maxStill);
    const auto preview = still ? choosePreviewMode(offers_, config_.preview, *still) : std::nullopt;
    if (!still || !preview) {
        return fail(Errc::Unsupported, "'" + card_ + "' offers no MJPEG or YUYV frame size" +
                                           (seen.empty() ? "" : " (it offers " + seen + ")"));
    }
    stillMode_ = *still;
    previewMode_ = *preview;
    log::info(kComponent,
              card_ + " at " + path_ + ": preview " + fourccName(previewMode_.fourcc) + " " +
                  std::to_string(previewMode_.width) + "x" + std::to_string(previewMode_.height) +
                  ", still " + fourccName(stillMode_.fourcc) + " " +
                  std::to_string(stillMode_.width) + "x" + std::to_string(stillMode_.height));
    return {};
}

Status V4l2Camera::startStream(Stream which) {
    const V4l2Mode mode = which == Stream::Still ? stillMode_ : previewMode_;
    auto failed = [&](const std::string& what) -> Status {
        const int err = errno;
        stopStream();
        const bool gone = err == ENODEV || err == EIO || err == ENXIO;
        return fail(gone ? Errc::DeviceError : Errc::IoError, what + ": " + errnoText(err));
    };
    v4l2_format f{};
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    f.fmt.pix.width = static_cast<std::uint32_t>(mode.width);
    f.fmt.pix.height = static_cast<std::uint32_t>(mode.height);
    f.fmt.pix.pixelformat = mode.fourcc;
    f.fmt.pix.field = V4L2_FIELD_ANY;
    if (xioctl(VIDIOC_S_FMT, &f) < 0) {
        return failed("VIDIOC_S_FMT " + fourccName(mode.fourcc) + " " + std::to_string(mode.width) +
                      "x" + std::to_string(mode.height));
    }
    if (f.fmt.pix.pixelformat != mode.fourcc) {
        stopStream();
        return fail(Errc::Unsupported, "the driver replaced " + fourccName(mode.fourcc) + " by " +
                                           fourccName(f.fmt.pix.pixelformat));
    }
    // The driver may adjust the size; what it says is what it will send.
    active_ = V4l2Mode{mode.fourcc, static_cast<int>(f.fmt.pix.width),
                       static_cast<int>(f.fmt.pix.height)};
    stride_ = static_cast<int>(f.fmt.pix.bytesperline);
    if (which == Stream::Still) {
        stillMode_ = active_;
    } else {
        previewMode_ = active_;
    }
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    // The preview at the board's rate (each frame is decoded on the loop's thread; the driver
    // takes the nearest it offers), a still's stream as fast as it goes.
    const double fps = which == Stream::Preview ? std::clamp(config_.previewFps, 1.0, 60.0) : 30.0;
    parm.parm.capture.timeperframe.numerator = 1000;
    parm.parm.capture.timeperframe.denominator =
        static_cast<std::uint32_t>(std::lround(fps * 1000));
    (void)xioctl(VIDIOC_S_PARM, &parm);  // optional: many cameras fix the rate per mode

    v4l2_requestbuffers req{};
    req.count = static_cast<std::uint32_t>(config_.bufferCount);
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    if (xioctl(VIDIOC_REQBUFS, &req) < 0) {
        return failed("VIDIOC_REQBUFS");
    }
    stream_ = which;  // from here stopStream() must undo REQBUFS
    if (req.count < 2) {
        errno = ENOMEM;
        return failed("VIDIOC_REQBUFS gave " + std::to_string(req.count) + " buffers");
    }
    for (std::uint32_t i = 0; i < req.count; ++i) {
        v4l2_buffer b{};
        b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b.memory = V4L2_MEMORY_MMAP;
        b.index = i;
        if (xioctl(VIDIOC_QUERYBUF, &b) < 0) {
            return failed("VIDIOC_QUERYBUF " + std::to_string(i));
        }
        void* p = sys_.mmap(b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_.get(),
                            static_cast<off_t>(b.m.offset));
        if (p == MAP_FAILED) {
            return failed("mmap of buffer " + std::to_string(i));
        }
        buffers_.push_back(std::make_unique<Buffer>(sys_, p, b.length));
    }
    for (std::uint32_t i = 0; i < req.count; ++i) {
        v4l2_buffer b{};
        b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b.memory = V4L2_MEMORY_MMAP;
        b.index = i;
        if (xioctl(VIDIOC_QBUF, &b) < 0) {
            return failed("VIDIOC_QBUF " + std::to_string(i));
        }
    }
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(VIDIOC_STREAMON, &type) < 0) {
        return failed("VIDIOC_STREAMON");
    }
    watch_ = std::make_unique<FdWatch>(loop_, fd_.get(), POLLIN,
                                       [this](short revents) { onReadable(revents); });
    frameTimer_.start(config_.frameTimeout);
    if (which == Stream::Preview) {
        previewRetrying_ = false;
    }
    return {};
}

void V4l2Camera::stopStream() {
    watch_.reset();
    frameTimer_.stop();
    if (stream_ != Stream::None && fd_) {
        int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        (void)xioctl(VIDIOC_STREAMOFF, &type);
    }
    const bool hadBuffers = stream_ != Stream::None;
    buffers_.clear();
    if (hadBuffers && fd_) {
        v4l2_requestbuffers req{};
        req.count = 0;
        req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        req.memory = V4L2_MEMORY_MMAP;
        (void)xioctl(VIDIOC_REQBUFS, &req);
    }
    stream_ = Stream::None;
    active_ = V4l2Mode{};
}

void V4l2Camera::closeDevice() {
    stopStream();
    fd_.reset();
}

void V4l2Camera::lost(const std::string& why) {
    closeDevice();
    stillTimer_.stop();
    previewRetrying_ = false;  // after a reconnect, a failing preview is news again
    // Reported first, as the other cameras do: whoever waits for the still then knows why.
    report(DeviceEventKind::Disconnected,
           "camera '" + card_ + "' at " + path_ + " lost (" + why +
               "); the kiosk keeps running and looks for it every " +
               std::to_string(static_cast<long long>(toMilliseconds(config_.reconnectInterval))) +
               " ms",
           loop_.now());
    reconnectTimer_.start(config_.reconnectInterval);
    if (pendingStill_) {
        auto done = std::move(pendingStill_);
        pendingStill_ = nullptr;
        done(fail(Errc::DeviceError, "the camera went away (" + why + ")"));
    }
}

void V4l2Camera::previewFailed(const Error& e) {
    if (e.code == Errc::DeviceError) {
        lost(e.message);
        return;
    }
    // Not gone (EBUSY, ENOSPC for USB bandwidth, a format the driver swapped): the device stays
    // open and the reconnect timer tries the preview again. Reported once, retries only logged.
    if (previewRetrying_) {
        log::debug(kComponent, "preview still does not start: " + e.message);
    } else {
        report(
            DeviceEventKind::Error,
            "preview: " + e.message + "; trying again every " +
                std::to_string(static_cast<long long>(toMilliseconds(config_.reconnectInterval))) +
                " ms",
            loop_.now());
    }
    previewRetrying_ = true;
    reconnectTimer_.start(config_.reconnectInterval);
}

void V4l2Camera::tryReconnect() {
    if (connected()) {
        // Armed by previewFailed(): the device is here but its preview did not start.
        if (wantPreview_ && stream_ == Stream::None) {
            if (auto s = startStream(Stream::Preview); !s) {
                previewFailed(s.error());
            }
        }
        return;
    }
    if (auto s = openDevice(); !s) {
        log::debug(kComponent, s.error().message);
        reconnectTimer_.start(config_.reconnectInterval);
        return;
    }
    ++stats_.reconnects;
    timeoutsInRow_ = 0;
    report(DeviceEventKind::Reconnected, "camera '" + card_ + "' is back at " + path_, loop_.now());
    if (wantPreview_) {
        if (auto s = startStream(Stream::Preview); !s) {
            previewFailed(s.error());
        }
    }
}

void V4l2Camera::finishStill(Result<Frame> result) {
    stillTimer_.stop();
    auto done = std::move(pendingStill_);
    pendingStill_ = nullptr;
    if (stream_ == Stream::Still || (stream_ == Stream::Preview && !wantPreview_)) {
        stopStream();
    }
    if (wantPreview_ && stream_ == Stream::None && connected()) {
        if (auto s = startStream(Stream::Preview); !s) {
            if (s.error().code == Errc::DeviceError && done) {
                done(std::move(result));  // the still we have goes out before the camera is lost
                done = nullptr;
            }
            previewFailed(s.error());
        }
    }
    if (done) {
        done(std::move(result));
    }
}

void V4l2Camera::onReadable(short revents) {
    const auto format = pixelFormatOf(active_.fourcc);
    bool gotAny = false;
    for (std::size_t n = 0; n < buffers_.size() && watch_; ++n) {
        v4l2_buffer b{};
        b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b.memory = V4L2_MEMORY_MMAP;
        if (xioctl(VIDIOC_DQBUF, &b) < 0) {
            const int err = errno;
            if (err == EAGAIN) {
                break;
            }
            lost(err == ENODEV ? "unplugged" : "VIDIOC_DQBUF: " + errnoText(err));
            return;
        }
        gotAny = true;
        if (b.index >= buffers_.size()) {
            lost("the driver returned buffer " + std::to_string(b.index) + " of " +
                 std::to_string(buffers_.size()));
            return;
        }
        const Buffer& buf = *buffers_[b.index];
        const Instant now = loop_.now();
        const Instant t =
            (b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC
                ? plausibleTimestamp(fromTimeval(b.timestamp), now)
                : now;
        // A frame dropped while the exposure settles in the still's mode is only checked: each
        // decode would be a full-resolution one on the loop's thread, for nothing.
        const bool settling =
            pendingStill_ && stream_ == Stream::Still && active_ == stillMode_ && skipLeft_ > 0;
        const std::size_t used = std::min<std::size_t>(b.bytesused, buf.length);
        Status decoded;
        if ((b.flags & V4L2_BUF_FLAG_ERROR) != 0) {
            decoded = fail(Errc::Corrupt, "the driver flagged the buffer as damaged");
        } else if (settling) {
            if (*format == PixelFormat::Mjpeg) {
                decoded = checkJpeg(std::span(static_cast<const std::uint8_t*>(buf.data), used));
            }
        } else {
            decoded = decodeFrame(
                *format, std::span(static_cast<const std::uint8_t*>(buf.data), used), active_.width,
                active_.height, *format == PixelFormat::Yuyv ? stride_ : 0, bgr_);
        }
        if (!decoded) {
            ++stats_.dropped;
            reportDropped("camera frame " + std::to_string(b.sequence) +
                              " skipped: " + decoded.error().message,
                          now);
        } else {
            ++stats_.frames;
            decodedFrame();
            // Only a usable frame counts as one: a camera sending nothing but damaged frames
            // (a marginal cable) times out, and is restarted and then reopened.
            frameTimer_.start(config_.frameTimeout);
            timeoutsInRow_ = 0;
        }
        std::optional<Frame> still;
        if (decoded && pendingStill_ && active_ == stillMode_) {
            if (skipLeft_ > 0) {
                --skipLeft_;
            } else {
                still = Frame{bgr_.clone(), t, b.sequence};
            }
        }
        if (still && stream_ == Stream::Still) {
            finishStill(std::move(*still));  // switches streams: this watch is gone
            return;
        }
        if (xioctl(VIDIOC_QBUF, &b) < 0) {
            const int err = errno;
            lost(err == ENODEV ? "unplugged" : "VIDIOC_QBUF: " + errnoText(err));
            return;
        }
        if (still) {
            finishStill(std::move(*still));
            if (stream_ != Stream::Preview) {
                return;
            }
        }
        if (decoded && stream_ == Stream::Preview) {
            emitFrame(Frame{bgr_, t, b.sequence});
            if (stream_ != Stream::Preview) {
                return;  // the handler stopped the preview or took a still
            }
        }
    }
    if (!gotAny && (revents & (POLLERR | POLLHUP | POLLNVAL)) != 0) {
        lost("the device reported an error");
    }
}

void V4l2Camera::onFrameTimeout() {
    ++stats_.timeouts;
    ++timeoutsInRow_;
    const std::string waited =
        std::to_string(static_cast<long long>(toMilliseconds(config_.frameTimeout)));
    if (timeoutsInRow_ >= config_.timeoutsBeforeReopen) {
        lost("no usable frame for " + waited + " ms, " + std::to_string(timeoutsInRow_) +
             " times in a row");
        return;
    }
    report(DeviceEventKind::Timeout,
           "no usable frame from the camera for " + waited + " ms; restarting the stream",
           loop_.now());
    const Stream which = stream_;
    stopStream();
    if (auto s = startStream(which); !s) {
        if (which == Stream::Still && s.error().code != Errc::DeviceError) {
            finishStill(tl::unexpected(s.error()));  // no still now; the preview comes back
        } else {
            previewFailed(s.error());
        }
    }
}

void V4l2Camera::onStillTimeout() {
    finishStill(fail(
        Errc::DeviceError,
        "no still frame within " +
            std::to_string(static_cast<long long>(toMilliseconds(config_.stillTimeout))) + " ms"));
}

Status V4l2Camera::startPreview() {
    wantPreview_ = true;
    if (!connected()) {
        return fail(Errc::DeviceError,
                    "the camera is not connected; the preview starts when it is back");
    }
    if (stream_ != Stream::None) {
        return {};  // already streaming, or taking a still (the preview follows)
    }
    if (auto s = startStream(Stream::Preview); !s) {
        previewFailed(s.error());
        return s;
    }
    return {};
}

void V4l2Camera::stopPreview() {
    wantPreview_ = false;
    previewRetrying_ = false;
    if (stream_ == Stream::Preview && !pendingStill_) {
        stopStream();
    }
}

Status V4l2Camera::captureStill(StillHandler done) {
    if (pendingStill_) {
        return fail(Errc::InvalidArgument, "a still is already being taken");
    }
    if (!connected()) {
        return fail(Errc::DeviceError, "the camera is not connected");
    }
    pendingStill_ = std::move(done);
    stillTimer_.start(config_.stillTimeout);
    if (stream_ != Stream::None && active_ == stillMode_) {
        skipLeft_ = 0;  // the preview already runs at full resolution
        return {};
    }
    stopStream();
    skipLeft_ = config_.stillSkipFrames;
    if (auto s = startStream(Stream::Still); !s) {
        pendingStill_ = nullptr;
        stillTimer_.stop();
        if (s.error().code == Errc::DeviceError) {
            lost(s.error().message);
        } else if (wantPreview_) {
            if (auto p = startStream(Stream::Preview); !p) {
                previewFailed(p.error());
            }
        }
        return s;
    }
    return {};
}

}  // namespace puppet::drivers
