#pragma once

// The touchscreen: contacts and gestures in display pixels. Backends: evdev (EvdevTouch.hpp:
// raw input_event records from the device node through our protocol B state machine, with
// libevdev for the device description; built when PUPPET_HAVE_EVDEV), the fake (a pipe of real
// input_event records, FakeTouchDevice.hpp) through that same code, and null.

#include <chrono>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include <puppet/drivers/Device.hpp>
#include <puppet/drivers/EventLoop.hpp>
#include <puppet/drivers/Gestures.hpp>
#include <puppet/drivers/TouchCalibration.hpp>

namespace puppet::drivers {

struct EvdevTouchConfig {
    // "/dev/input/event3" or "/dev/input/by-path/..."; empty: the first direct-touch device
    // under /dev/input whose name contains nameMatch.
    std::string device;
    std::string nameMatch;
    Duration reconnectInterval = std::chrono::seconds(1);
};

struct TouchConfig {
    std::string backend = "auto";  // "evdev", "null" or "auto"
    EvdevTouchConfig evdev;
    TouchCalibration calibration;
    GestureConfig gestures;
};

using ContactHandler = std::function<void(std::span<const TouchContact>)>;

class Touchscreen {
public:
    virtual ~Touchscreen() = default;
    virtual std::string_view backendName() const = 0;
    virtual bool connected() const = 0;

    // Gestures of the primary finger.
    void setGestureHandler(GestureHandler handler) { gestures_ = std::move(handler); }
    // Every contact change of one frame (for multi-finger UIs and the diagnostics screen).
    void setContactHandler(ContactHandler handler) { contacts_ = std::move(handler); }
    // Disconnected / Reconnected / Dropped (lost events) / Error.
    void setStatusHandler(DeviceEventHandler handler) { status_ = std::move(handler); }

protected:
    void emitGesture(const Gesture& g) const {
        if (gestures_) {
            gestures_(g);
        }
    }
    void emitContacts(std::span<const TouchContact> c) const {
        if (contacts_ && !c.empty()) {
            contacts_(c);
        }
    }
    void report(DeviceEventKind kind, std::string message, Instant time) const;

private:
    GestureHandler gestures_;
    ContactHandler contacts_;
    DeviceEventHandler status_;
};

class NullTouchscreen final : public Touchscreen {
public:
    std::string_view backendName() const override { return "null"; }
    bool connected() const override { return false; }
};

// No touchscreen at start (a panel that enumerates late, a USB one plugged in later): looks for
// one through `open` every `interval`, quietly, and hands over to it when one opens (Reconnected
// is reported; gestures, contacts and status pass through).
class WaitingTouchscreen final : public Touchscreen {
public:
    // Returns a touchscreen, or nullptr with `why` set.
    using Opener = std::function<std::unique_ptr<Touchscreen>(std::string& why)>;
    WaitingTouchscreen(EventLoop& loop, Opener open, Duration interval = std::chrono::seconds(1));

    std::string_view backendName() const override;
    bool connected() const override { return inner_ && inner_->connected(); }

private:
    void look();

    EventLoop& loop_;
    Opener open_;
    Duration interval_;
    Timer timer_;
    std::unique_ptr<Touchscreen> inner_;
    std::string why_;  // the last reason none was found
};

// The configured backend, then evdev (if built), then null; every failure is logged and kept.
// When none worked but evdev was asked for (or "auto"), the null is a WaitingTouchscreen.
Opened<Touchscreen> openTouchscreen(EventLoop& loop, const TouchConfig& config);

}  // namespace puppet::drivers
