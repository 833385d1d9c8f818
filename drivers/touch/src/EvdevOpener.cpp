// The real evdev device: libevdev reads its description; EVIOCGMTSLOTS answers the resync after
// SYN_DROPPED (we read raw records ourselves, so libevdev's own sync is not used).

#include <algorithm>
#include <cerrno>
#include <fcntl.h>
#include <filesystem>
#include <memory>
#include <string>
#include <sys/ioctl.h>
#include <time.h>
#include <unistd.h>
#include <vector>

#include <libevdev/libevdev.h>

#include <puppet/drivers/EvdevTouch.hpp>

namespace puppet::drivers {

TouchCaps capsFromLibevdev(const libevdev* dev) {
    TouchCaps caps;
    const char* name = libevdev_get_name(dev);
    caps.name = name ? name : "";
    auto range = [&](unsigned code) {
        AbsRange r;
        if (const input_absinfo* a = libevdev_get_abs_info(dev, code)) {
            r.minimum = a->minimum;
            r.maximum = a->maximum;
            r.resolution = a->resolution;
        }
        return r;
    };
    caps.multitouch = libevdev_has_event_code(dev, EV_ABS, ABS_MT_SLOT) &&
                      libevdev_has_event_code(dev, EV_ABS, ABS_MT_POSITION_X) &&
                      libevdev_has_event_code(dev, EV_ABS, ABS_MT_POSITION_Y);
    if (caps.multitouch) {
        caps.slots = range(ABS_MT_SLOT).maximum + 1;
        caps.x = range(ABS_MT_POSITION_X);
        caps.y = range(ABS_MT_POSITION_Y);
    } else if (libevdev_has_event_code(dev, EV_ABS, ABS_X) &&
               libevdev_has_event_code(dev, EV_ABS, ABS_Y)) {
        caps.slots = 1;
        caps.x = range(ABS_X);
        caps.y = range(ABS_Y);
    }
    caps.direct = libevdev_has_property(dev, INPUT_PROP_DIRECT);
    return caps;
}

namespace {

using EvdevPtr = std::unique_ptr<libevdev, void (*)(libevdev*)>;

bool hasPositions(const TouchCaps& caps) {
    return caps.x.maximum > caps.x.minimum;
}

// Protocol B slots through EVIOCGMTSLOTS (linux/input.h: a u32 code then one s32 per slot).
class EvdevSlotQuery final : public MtStateQuery {
public:
    EvdevSlotQuery(int fd, int slots) : fd_(fd), slots_(slots) {
        buffer_.resize(1 + static_cast<std::size_t>(slots));
    }
    bool query(MtSnapshot& out) override {
        const std::size_t n = std::min(out.slots.size(), static_cast<std::size_t>(slots_));
        for (const int code : {ABS_MT_TRACKING_ID, ABS_MT_POSITION_X, ABS_MT_POSITION_Y}) {
            buffer_[0] = code;
            const auto bytes = buffer_.size() * sizeof(std::int32_t);
            if (::ioctl(fd_, EVIOCGMTSLOTS(bytes), buffer_.data()) < 0) {
                return false;
            }
            for (std::size_t i = 0; i < n; ++i) {
                const int v = buffer_[i + 1];
                auto& s = out.slots[i];
                (code == ABS_MT_TRACKING_ID  ? s.trackingId
                 : code == ABS_MT_POSITION_X ? s.x
                                             : s.y) = v;
            }
        }
        input_absinfo slot{};
        if (::ioctl(fd_, EVIOCGABS(ABS_MT_SLOT), &slot) < 0) {
            return false;
        }
        out.currentSlot = slot.value;
        return true;
    }

private:
    int fd_;  // borrowed from OpenedTouchDevice
    int slots_;
    std::vector<std::int32_t> buffer_;
};

struct Probe {
    UniqueFd fd;
    TouchCaps caps;
};

Result<Probe> probe(const std::string& path) {
    Probe p;
    p.fd.reset(::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC));
    if (!p.fd) {
        const int err = errno;
        return fail(err == ENOENT ? Errc::NotFound : Errc::DeviceError,
                    path + ": " + errnoText(err));
    }
    libevdev* raw = nullptr;
    const int rc = libevdev_new_from_fd(p.fd.get(), &raw);
    if (rc < 0) {
        return fail(Errc::DeviceError, path + " is not an input device: " + errnoText(-rc));
    }
    EvdevPtr dev(raw, &libevdev_free);
    p.caps = capsFromLibevdev(dev.get());
    if (!hasPositions(p.caps)) {
        return fail(Errc::Unsupported,
                    path + " (" + p.caps.name + ") reports no absolute touch positions");
    }
    // Timestamps on CLOCK_MONOTONIC, like the loop's clock (older kernels may refuse; the
    // screen then falls back to the loop's clock per event).
    (void)libevdev_set_clock_id(dev.get(), CLOCK_MONOTONIC);
    return p;
}

class EvdevOpener final : public TouchDeviceOpener {
public:
    explicit EvdevOpener(EvdevTouchConfig config) : config_(std::move(config)) {}

    Result<OpenedTouchDevice> open() override {
        auto found = config_.device.empty() ? scan() : probe(config_.device);
        if (!found) {
            return tl::unexpected(found.error());
        }
        OpenedTouchDevice out;
        out.path = config_.device.empty() ? lastScanned_ : config_.device;
        out.caps = found->caps;
        out.fd = std::move(found->fd);
        if (out.caps.multitouch) {
            out.query = std::make_unique<EvdevSlotQuery>(out.fd.get(), out.caps.slots);
        }
        return out;
    }

    std::string describe() const override {
        return config_.device.empty() ? "the first touchscreen under /dev/input" : config_.device;
    }

private:
    Result<Probe> scan() {
        std::vector<std::string> paths;
        std::error_code ec;
        for (const auto& e : std::filesystem::directory_iterator("/dev/input", ec)) {
            const std::string name = e.path().filename().string();
            if (name.rfind("event", 0) == 0) {
                paths.push_back(e.path().string());
            }
        }
        if (ec) {
            return fail(Errc::NotFound, "no touchscreen: /dev/input: " + ec.message());
        }
        std::sort(paths.begin(), paths.end());
        std::string tried;
        for (const auto& path : paths) {
            auto p = probe(path);
            if (p && p->caps.direct &&
                (config_.nameMatch.empty() ||
                 p->caps.name.find(config_.nameMatch) != std::string::npos)) {
                lastScanned_ = path;
                return p;
            }
            tried += " " + path;
        }
        return fail(Errc::NotFound,
                    "no touchscreen under /dev/input" +
                        (config_.nameMatch.empty() ? std::string()
                                                   : " named like '" + config_.nameMatch + "'") +
                        (tried.empty() ? " (no event devices)" : " (tried" + tried + ")"));
    }

    EvdevTouchConfig config_;
    std::string lastScanned_;
};

}  // namespace

std::unique_ptr<TouchDeviceOpener> makeEvdevOpener(const EvdevTouchConfig& config) {
    return std::make_unique<EvdevOpener>(config);
}

}  // namespace puppet::drivers
