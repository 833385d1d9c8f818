#pragma once

// The evdev touchscreen: reads struct input_event records from an fd (a device node, or a pipe
// from FakeTouchDevice), runs them through MtStateMachine, the calibration and the gesture
// recognizer. When the device disappears (read gives ENODEV, or EOF, or POLLERR/POLLHUP) every
// contact is cancelled, Disconnected is reported and the opener is retried every
// reconnectInterval until the device is back (Reconnected).

#include <array>
#include <linux/input.h>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <puppet/base/Result.hpp>
#include <puppet/drivers/Touch.hpp>

struct libevdev;

namespace puppet::drivers {

struct OpenedTouchDevice {
    UniqueFd fd;  // non-blocking
    TouchCaps caps;
    std::unique_ptr<MtStateQuery> query;  // may be null; borrows fd
    std::string path;                     // for messages
};

// How to (re)open the device.
class TouchDeviceOpener {
public:
    virtual ~TouchDeviceOpener() = default;
    virtual Result<OpenedTouchDevice> open() = 0;
    virtual std::string describe() const = 0;
};

class EvdevTouchscreen final : public Touchscreen {
public:
    // Throws std::runtime_error when the first open fails or the calibration does not fit.
    EvdevTouchscreen(EventLoop& loop, std::unique_ptr<TouchDeviceOpener> opener,
                     const TouchConfig& config);
    ~EvdevTouchscreen() override;

    std::string_view backendName() const override { return "evdev"; }
    bool connected() const override { return watch_ != nullptr; }
    const TouchCaps& caps() const { return device_.caps; }
    const MtStateMachine::Stats& protocolStats() const { return mt_->stats(); }
    std::uint64_t reconnects() const { return reconnects_; }

private:
    Status attach(OpenedTouchDevice device);
    void detach(const std::string& why);
    void onReadable(short revents);
    void deliver(std::span<const ContactChange> changes);
    void tryReconnect();

    EventLoop& loop_;
    std::unique_ptr<TouchDeviceOpener> opener_;
    TouchConfig config_;
    OpenedTouchDevice device_;
    std::optional<MtStateMachine> mt_;
    std::optional<TouchTransform> transform_;
    GestureRecognizer gestures_;
    std::unique_ptr<FdWatch> watch_;
    Timer reconnectTimer_;
    std::array<input_event, 64> buffer_{};
    std::size_t carried_ = 0;  // bytes of a partial record at the start of buffer_
    std::vector<TouchContact> frame_;
    std::uint64_t reconnects_ = 0;
    std::uint64_t lastDropped_ = 0;
};

#if PUPPET_HAVE_EVDEV
// The device description libevdev reads (libevdev_new_from_fd on a device node, or a fake one
// built with libevdev_new() and libevdev_enable_event_code()).
TouchCaps capsFromLibevdev(const libevdev* dev);
// Opens config.device, or scans /dev/input/event* for a direct-touch device.
std::unique_ptr<TouchDeviceOpener> makeEvdevOpener(const EvdevTouchConfig& config);
#endif

}  // namespace puppet::drivers
