#include <algorithm>
#include <cerrno>
#include <cstring>
#include <linux/videodev2.h>
#include <sys/mman.h>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/drivers/FakeV4l2Device.hpp>
#include <puppet/drivers/FrameDecode.hpp>

namespace puppet::drivers {

namespace {

constexpr std::uint32_t kPage = 4096;

// A document camera's usual offer: large MJPEG stills, YUYV only up to 1600x1200.
std::vector<FakeV4l2Format> typicalFormats() {
    return {
        {V4L2_PIX_FMT_MJPEG,
         {{3264, 2448}, {2592, 1944}, {1920, 1080}, {1600, 1200}, {1280, 720}, {640, 480}}},
        {V4L2_PIX_FMT_YUYV, {{1600, 1200}, {1280, 720}, {800, 600}, {640, 480}, {320, 240}}},
    };
}

void copyString(std::uint8_t* dst, std::size_t n, const std::string& s) {
    std::memset(dst, 0, n);
    std::memcpy(dst, s.data(), std::min(n - 1, s.size()));
}

}  // namespace

FakeV4l2Device::FakeV4l2Device(FakeV4l2Config config, const Clock& clock)
    : config_(std::move(config)), clock_(clock) {
    if (config_.formats.empty()) {
        config_.formats = typicalFormats();
    }
    if (config_.scene.empty()) {
        config_.scene = cv::Mat(480, 640, CV_8UC3, cv::Scalar(240, 240, 240));
    }
}

FakeV4l2Device::~FakeV4l2Device() = default;

std::string FakeV4l2Device::metaPath() const {
    // UVC: the metadata node follows the capture node (/dev/video0 -> /dev/video1).
    std::size_t digits = config_.path.size();
    while (digits > 0 && config_.path[digits - 1] >= '0' && config_.path[digits - 1] <= '9') {
        --digits;
    }
    if (digits == config_.path.size()) {
        return config_.path + "-meta";
    }
    return config_.path.substr(0, digits) +
           std::to_string(std::stoi(config_.path.substr(digits)) + 1);
}

int FakeV4l2Device::fail(int err) {
    errno = err;
    return -1;
}

std::vector<std::string> FakeV4l2Device::listDevices() {
    if (!plugged_) {
        return {};
    }
    return {config_.path, metaPath()};
}

int FakeV4l2Device::open(const std::string& path, int flags) {
    log("open " + path);
    (void)flags;
    if (!plugged_ || (path != config_.path && path != metaPath())) {
        return fail(ENOENT);
    }
    Pipe p = makePipe();
    const int fd = p.read.get();
    open_[fd] = OpenFd{std::move(p.read), std::move(p.write), path != config_.path, false};
    return fd;
}

int FakeV4l2Device::close(int fd) {
    log("close");
    const auto it = open_.find(fd);
    if (it == open_.end()) {
        return fail(EBADF);
    }
    if (fd == owner_) {
        streaming_ = false;
        releaseBuffers();
        owner_ = -1;
    }
    open_.erase(it);
    return 0;
}

void FakeV4l2Device::releaseBuffers() {
    buffers_.clear();
    doneQueue_.clear();
}

int FakeV4l2Device::mappedBuffers() const {
    return static_cast<int>(
        std::count_if(buffers_.begin(), buffers_.end(), [](const Buf& b) { return b.mapped; }));
}

void FakeV4l2Device::encodePayload() {
    cv::Mat resized;
    cv::resize(config_.scene, resized, cv::Size(width_, height_), 0, 0, cv::INTER_AREA);
    if (fourcc_ == V4L2_PIX_FMT_YUYV) {
        encodeYuyv(resized, payload_);
    } else {
        cv::imencode(".jpg", resized, payload_, {cv::IMWRITE_JPEG_QUALITY, config_.jpegQuality});
        payload_.resize(payload_.size() + 7, 0);  // UVC pads frames with zeros
    }
}

int FakeV4l2Device::ioctl(int fd, unsigned long request, void* arg) {
    const auto it = open_.find(fd);
    if (it == open_.end()) {
        return fail(EBADF);
    }
    if (it->second.dead) {
        return fail(ENODEV);
    }
    if (const auto f = failures_.find(request); f != failures_.end()) {
        const int err = f->second;
        failures_.erase(f);
        log("ioctl failed: " + std::to_string(err));
        return fail(err);
    }
    const bool meta = it->second.meta;
    switch (request) {
        case VIDIOC_QUERYCAP: {
            log("QUERYCAP");
            auto* cap = static_cast<v4l2_capability*>(arg);
            std::memset(cap, 0, sizeof *cap);
            copyString(cap->driver, sizeof cap->driver, config_.driver);
            copyString(cap->card, sizeof cap->card, config_.card);
            copyString(cap->bus_info, sizeof cap->bus_info, config_.busInfo);
            cap->version = 0x060100;
            cap->device_caps = meta ? (V4L2_CAP_META_CAPTURE | V4L2_CAP_STREAMING)
                                    : (V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING |
                                       (config_.mediaController ? V4L2_CAP_IO_MC : 0u));
            cap->capabilities = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_META_CAPTURE |
                                V4L2_CAP_STREAMING | V4L2_CAP_DEVICE_CAPS;
            return 0;
        }
        case VIDIOC_ENUM_FMT: {
            auto* d = static_cast<v4l2_fmtdesc*>(arg);
            if (meta || d->type != V4L2_BUF_TYPE_VIDEO_CAPTURE ||
                d->index >= config_.formats.size()) {
                return fail(EINVAL);
            }
            const auto& f = config_.formats[d->index];
            d->pixelformat = f.fourcc;
            d->flags = f.fourcc == V4L2_PIX_FMT_MJPEG ? V4L2_FMT_FLAG_COMPRESSED : 0;
            copyString(d->description, sizeof d->description,
                       f.fourcc == V4L2_PIX_FMT_MJPEG ? "Motion-JPEG" : "YUYV 4:2:2");
            return 0;
        }
        case VIDIOC_ENUM_FRAMESIZES: {
            auto* s = static_cast<v4l2_frmsizeenum*>(arg);
            for (const auto& f : config_.formats) {
                if (f.fourcc == s->pixel_format && s->index < f.sizes.size()) {
                    s->type = V4L2_FRMSIZE_TYPE_DISCRETE;
                    s->discrete.width = static_cast<std::uint32_t>(f.sizes[s->index].first);
                    s->discrete.height = static_cast<std::uint32_t>(f.sizes[s->index].second);
                    return 0;
                }
            }
            return fail(EINVAL);
        }
        case VIDIOC_S_FMT: {
            auto* f = static_cast<v4l2_format*>(arg);
            if (streaming_ || (!buffers_.empty() && owner_ == fd)) {
                return fail(EBUSY);
            }
            // Like uvcvideo: the offered size nearest to the request, in the requested format
            // if offered (else the first format).
            const FakeV4l2Format* format = &config_.formats.front();
            for (const auto& c : config_.formats) {
                if (c.fourcc == f->fmt.pix.pixelformat) {
                    format = &c;
                }
            }
            auto best = format->sizes.front();
            long long bestDiff = -1;
            for (const auto& s : format->sizes) {
                const long long d =
                    std::llabs(s.first - static_cast<long long>(f->fmt.pix.width)) +
                    std::llabs(s.second - static_cast<long long>(f->fmt.pix.height));
                if (bestDiff < 0 || d < bestDiff) {
                    best = s;
                    bestDiff = d;
                }
            }
            if (roundSizes_) {
                best.first = best.first / 16 * 16;
                best.second = best.second / 16 * 16;
            }
            fourcc_ = format->fourcc;
            width_ = best.first;
            height_ = best.second;
            f->fmt.pix.pixelformat = fourcc_;
            f->fmt.pix.width = static_cast<std::uint32_t>(width_);
            f->fmt.pix.height = static_cast<std::uint32_t>(height_);
            f->fmt.pix.field = V4L2_FIELD_NONE;
            f->fmt.pix.bytesperline =
                fourcc_ == V4L2_PIX_FMT_YUYV ? static_cast<std::uint32_t>(width_ * 2) : 0;
            f->fmt.pix.sizeimage = static_cast<std::uint32_t>(width_ * height_ * 2);
            log("S_FMT " + fourccName(fourcc_) + " " + std::to_string(width_) + "x" +
                std::to_string(height_));
            encodePayload();
            return 0;
        }
        case VIDIOC_S_PARM: {
            log("S_PARM");
            const auto* parm = static_cast<const v4l2_streamparm*>(arg);
            const auto& tpf = parm->parm.capture.timeperframe;
            if (tpf.numerator > 0) {
                fps_ = static_cast<double>(tpf.denominator) / tpf.numerator;
            }
            return 0;
        }
        case VIDIOC_REQBUFS: {
            auto* r = static_cast<v4l2_requestbuffers*>(arg);
            log("REQBUFS " + std::to_string(r->count));
            if (r->memory != V4L2_MEMORY_MMAP || r->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) {
                return fail(EINVAL);
            }
            if (streaming_) {
                return fail(EBUSY);
            }
            if (mappedBuffers() > 0) {
                return fail(EBUSY);  // the kernel refuses to free mapped buffers
            }
            releaseBuffers();
            if (r->count == 0) {
                owner_ = -1;
                return 0;
            }
            r->count = std::min<std::uint32_t>(r->count, 8);
            const std::size_t size =
                (static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_) * 2 + kPage -
                 1) /
                kPage * kPage;
            buffers_.resize(r->count);
            doneQueue_.reserve(r->count);
            for (auto& b : buffers_) {
                b.memory.assign(size, 0);
            }
            owner_ = fd;
            return 0;
        }
        case VIDIOC_QUERYBUF: {
            auto* b = static_cast<v4l2_buffer*>(arg);
            log("QUERYBUF " + std::to_string(b->index));
            if (owner_ != fd || b->index >= buffers_.size()) {
                return fail(EINVAL);
            }
            b->length = static_cast<std::uint32_t>(buffers_[b->index].memory.size());
            b->m.offset = b->index * kPage * 1024;
            return 0;
        }
        case VIDIOC_QBUF: {
            auto* b = static_cast<v4l2_buffer*>(arg);
            log("QBUF " + std::to_string(b->index));
            if (owner_ != fd || b->index >= buffers_.size() || buffers_[b->index].queued) {
                return fail(EINVAL);
            }
            buffers_[b->index].queued = true;
            buffers_[b->index].done = false;
            return 0;
        }
        case VIDIOC_DQBUF: {
            auto* b = static_cast<v4l2_buffer*>(arg);
            if (owner_ != fd || !streaming_) {
                return fail(EINVAL);
            }
            if (doneQueue_.empty()) {
                return fail(EAGAIN);
            }
            const std::uint32_t i = doneQueue_.front();
            doneQueue_.erase(doneQueue_.begin());
            char byte = 0;
            (void)::read(it->second.read.get(), &byte, 1);
            Buf& buf = buffers_[i];
            buf.queued = false;
            buf.done = false;
            b->index = i;
            b->bytesused = buf.bytesused;
            b->flags = buf.flags | V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
            b->sequence = buf.sequence;
            b->field = V4L2_FIELD_NONE;
            toTimeval(buf.time, b->timestamp);
            b->length = static_cast<std::uint32_t>(buf.memory.size());
            log("DQBUF " + std::to_string(i));
            return 0;
        }
        case VIDIOC_STREAMON:
            log("STREAMON");
            if (owner_ != fd || buffers_.empty()) {
                return fail(EINVAL);
            }
            streaming_ = true;
            return 0;
        case VIDIOC_STREAMOFF: {
            log("STREAMOFF");
            streaming_ = false;
            // All buffers return to the application, and the fd stops being readable.
            for (auto& b : buffers_) {
                b.queued = b.done = false;
            }
            char drain[64];
            while (::read(it->second.read.get(), drain, sizeof drain) > 0) {
            }
            doneQueue_.clear();
            return 0;
        }
        default:
            return fail(ENOTTY);
    }
}

void* FakeV4l2Device::mmap(std::size_t length, int prot, int flags, int fd, off_t offset) {
    (void)prot;
    (void)flags;
    if (open_.count(fd) == 0 || open_[fd].dead) {
        errno = ENODEV;
        return MAP_FAILED;
    }
    const auto index = static_cast<std::size_t>(offset) / (kPage * 1024);
    if (owner_ != fd || index >= buffers_.size() ||
        static_cast<std::size_t>(offset) % (kPage * 1024) != 0 ||
        length != buffers_[index].memory.size()) {
        errno = EINVAL;
        return MAP_FAILED;
    }
    log("mmap " + std::to_string(index));
    buffers_[index].mapped = true;
    return buffers_[index].memory.data();
}

int FakeV4l2Device::munmap(void* address, std::size_t length) {
    for (std::size_t i = 0; i < buffers_.size(); ++i) {
        if (buffers_[i].memory.data() == address && buffers_[i].memory.size() == length) {
            buffers_[i].mapped = false;
            log("munmap " + std::to_string(i));
            return 0;
        }
    }
    // Buffers of an fd closed by an unplug are gone already; unmapping them is still fine.
    log("munmap");
    return 0;
}

bool FakeV4l2Device::deliverFrame() {
    if (!streaming_ || !plugged_) {
        return false;
    }
    for (std::uint32_t i = 0; i < buffers_.size(); ++i) {
        Buf& b = buffers_[i];
        if (!b.queued || b.done) {
            continue;
        }
        std::size_t n = std::min(payload_.size(), b.memory.size());
        std::copy_n(payload_.begin(), n, b.memory.begin());
        b.flags = 0;
        switch (fault_) {
            case Fault::Corrupt:
                // The headers after SOI are lost in transfer.
                std::fill_n(b.memory.begin() + 2, std::min<std::size_t>(n - 4, 600), 0x5a);
                if (fourcc_ == V4L2_PIX_FMT_YUYV) {
                    n /= 2;  // a short YUYV frame
                }
                break;
            case Fault::Truncate:
                n = n * 2 / 3;
                break;
            case Fault::ErrorFlag:
                b.flags = V4L2_BUF_FLAG_ERROR;
                break;
            case Fault::None:
                break;
        }
        fault_ = Fault::None;
        b.bytesused = static_cast<std::uint32_t>(n);
        b.sequence = sequence_++;
        b.time = clock_.now();
        b.done = true;
        doneQueue_.push_back(i);
        const char byte = 'f';
        (void)::write(open_[owner_].write.get(), &byte, 1);
        return true;
    }
    return false;
}

void FakeV4l2Device::unplug() {
    plugged_ = false;
    streaming_ = false;
    for (auto& [fd, o] : open_) {
        o.dead = true;
        o.write.reset();  // the reader sees POLLHUP
    }
    doneQueue_.clear();
}

void FakeV4l2Device::plug(std::optional<std::string> newPath) {
    plugged_ = true;
    if (newPath) {
        config_.path = *newPath;
    }
}

}  // namespace puppet::drivers
