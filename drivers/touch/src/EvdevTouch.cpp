#include <cerrno>
#include <cstring>
#include <poll.h>
#include <stdexcept>
#include <unistd.h>
#include <utility>

#include <puppet/base/Log.hpp>
#include <puppet/drivers/EvdevTouch.hpp>

namespace puppet::drivers {

namespace {
constexpr std::string_view kComponent = "touch";
constexpr int kMaxReadsPerWake = 16;  // then yield to the other devices
}  // namespace

void Touchscreen::report(DeviceEventKind kind, std::string message, Instant time) const {
    log::write(kind == DeviceEventKind::Reconnected || kind == DeviceEventKind::Connected
                   ? log::Level::Info
                   : log::Level::Warning,
               kComponent, message);
    if (status_) {
        status_(DeviceEvent{kind, std::move(message), time});
    }
}

EvdevTouchscreen::EvdevTouchscreen(EventLoop& loop, std::unique_ptr<TouchDeviceOpener> opener,
                                   const TouchConfig& config)
    : loop_(loop),
      opener_(std::move(opener)),
      config_(config),
      gestures_(loop, config.gestures),
      reconnectTimer_(loop, [this] { tryReconnect(); }) {
    gestures_.setHandler([this](const Gesture& g) { emitGesture(g); });
    auto device = opener_->open();
    if (!device) {
        throw std::runtime_error(device.error().message);
    }
    if (auto s = attach(std::move(*device)); !s) {
        throw std::runtime_error(s.error().message);
    }
}

EvdevTouchscreen::~EvdevTouchscreen() = default;

Status EvdevTouchscreen::attach(OpenedTouchDevice device) {
    auto transform = TouchTransform::make(device.caps, config_.calibration);
    if (!transform) {
        return tl::unexpected(transform.error());
    }
    transform_ = *transform;
    mt_.emplace(device.caps);
    if (device.query) {
        MtSnapshot snapshot;
        snapshot.slots.resize(static_cast<std::size_t>(std::max(device.caps.slots, 1)));
        if (device.query->query(snapshot)) {
            mt_->adopt(snapshot);
        }
    }
    lastDropped_ = 0;
    carried_ = 0;
    frame_.clear();
    frame_.reserve(2 * static_cast<std::size_t>(std::max(device.caps.slots, 1)));
    device_ = std::move(device);
    watch_ = std::make_unique<FdWatch>(loop_, device_.fd.get(), POLLIN,
                                       [this](short revents) { onReadable(revents); });
    return {};
}

void EvdevTouchscreen::detach(const std::string& why) {
    watch_.reset();
    if (mt_ && mt_->cancelAll(loop_.now())) {
        deliver(mt_->changes());
    }
    const std::string path = device_.path;
    device_ = OpenedTouchDevice{};
    report(DeviceEventKind::Disconnected,
           "the touchscreen " + path + " went away (" + why + "); retrying every " +
               std::to_string(
                   static_cast<long long>(toMilliseconds(config_.evdev.reconnectInterval))) +
               " ms",
           loop_.now());
    reconnectTimer_.start(config_.evdev.reconnectInterval);
}

void EvdevTouchscreen::tryReconnect() {
    auto device = opener_->open();
    if (device) {
        const std::string path = device->path;
        if (auto s = attach(std::move(*device)); s) {
            ++reconnects_;
            report(DeviceEventKind::Reconnected, "the touchscreen " + path + " is back",
                   loop_.now());
            return;
        } else {
            log::warning(kComponent, s.error().message);
        }
    }
    reconnectTimer_.start(config_.evdev.reconnectInterval);
}

void EvdevTouchscreen::deliver(std::span<const ContactChange> changes) {
    frame_.clear();
    const Instant now = loop_.now();
    for (const ContactChange& ch : changes) {
        TouchContact c;
        c.phase = ch.phase;
        c.slot = ch.slot;
        c.trackingId = ch.trackingId;
        transform_->apply(ch.x, ch.y, c.x, c.y);
        // Kernels without EVIOCSCLOCKID stamp CLOCK_REALTIME: fall back to the loop's clock.
        c.time = plausibleTimestamp(ch.time, now);
        gestures_.onContact(c);
        frame_.push_back(c);
    }
    emitContacts(frame_);
}

void EvdevTouchscreen::onReadable(short revents) {
    auto* bytes = reinterpret_cast<unsigned char*>(buffer_.data());
    constexpr std::size_t kRecord = sizeof(input_event);
    constexpr std::size_t kCapacity = sizeof(buffer_);
    for (int round = 0; round < kMaxReadsPerWake; ++round) {
        const ssize_t n = ::read(device_.fd.get(), bytes + carried_, kCapacity - carried_);
        if (n == 0) {
            detach("end of file");
            return;
        }
        if (n < 0) {
            const int err = errno;
            if (err == EINTR) {
                continue;
            }
            if (err == EAGAIN) {
                break;
            }
            detach(err == ENODEV ? "unplugged" : errnoText(err));
            return;
        }
        const std::size_t total = carried_ + static_cast<std::size_t>(n);
        const std::size_t records = total / kRecord;
        for (std::size_t i = 0; i < records; ++i) {
            if (mt_->feed(buffer_[i], device_.query.get())) {
                deliver(mt_->changes());
            }
        }
        if (mt_->stats().dropped != lastDropped_) {
            lastDropped_ = mt_->stats().dropped;
            report(DeviceEventKind::Dropped,
                   "the touchscreen's event buffer overran; " +
                       std::string(device_.query ? "resynchronised from the device"
                                                 : "cancelled the contacts"),
                   loop_.now());
        }
        carried_ = total % kRecord;
        if (carried_ != 0) {
            std::memmove(bytes, bytes + records * kRecord, carried_);
        }
    }
    if ((revents & (POLLERR | POLLHUP | POLLNVAL)) != 0) {
        detach("the device reported an error");
    }
}

Opened<Touchscreen> openTouchscreen(EventLoop& loop, const TouchConfig& config) {
    using B = Backend<Touchscreen, TouchConfig>;
    std::vector<B> backends;
#if PUPPET_HAVE_EVDEV
    backends.push_back(B{"evdev", true, [](EventLoop& l, const TouchConfig& c) {
                             return std::unique_ptr<Touchscreen>(
                                 new EvdevTouchscreen(l, makeEvdevOpener(c.evdev), c));
                         }});
#endif
    backends.push_back(B{"null", false, [](EventLoop&, const TouchConfig&) {
                             return std::unique_ptr<Touchscreen>(new NullTouchscreen());
                         }});
    auto opened =
        openFirst<Touchscreen, TouchConfig>(backends, config.backend, loop, config, "touch");
#if PUPPET_HAVE_EVDEV
    if (opened.backend == "null" && !opened.failures.empty() &&
        (config.backend == "auto" || config.backend == "evdev")) {
        auto open = [&loop, config](std::string& why) -> std::unique_ptr<Touchscreen> {
            try {
                return std::make_unique<EvdevTouchscreen>(loop, makeEvdevOpener(config.evdev),
                                                          config);
            } catch (const std::exception& e) {
                why = e.what();
                return nullptr;
            }
        };
        opened.device = std::make_unique<WaitingTouchscreen>(loop, std::move(open),
                                                             config.evdev.reconnectInterval);
    }
#endif
    return opened;
}

WaitingTouchscreen::WaitingTouchscreen(EventLoop& loop, Opener open, Duration interval)
    : loop_(loop), open_(std::move(open)), interval_(interval), timer_(loop, [this] { look(); }) {
    timer_.start(interval_);
}

std::string_view WaitingTouchscreen::backendName() const {
    return inner_ ? inner_->backendName() : "null";
}

void WaitingTouchscreen::look() {
    std::unique_ptr<Touchscreen> found = lookFor<Touchscreen>(open_, why_, kComponent);
    if (!found) {
        timer_.start(interval_);
        return;
    }
    inner_ = std::move(found);
    inner_->setGestureHandler([this](const Gesture& g) { emitGesture(g); });
    inner_->setContactHandler([this](std::span<const TouchContact> c) { emitContacts(c); });
    inner_->setStatusHandler([this](const DeviceEvent& e) { report(e.kind, e.message, e.time); });
    report(DeviceEventKind::Reconnected, "a touchscreen was found", loop_.now());
}

}  // namespace puppet::drivers
