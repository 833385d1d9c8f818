#pragma once

// The fake touchscreen: a kernel-side model that writes real struct input_event records into a
// pipe, which EvdevTouchscreen reads exactly as it reads /dev/input/eventN. It keeps the slot
// state the kernel would hold (for the resync after SYN_DROPPED), can lose records and overrun
// like a full evdev buffer, can be unplugged and plugged back, and replays recordings in the
// evemu-record text format (so a stream recorded on the board replays on a laptop).

#include <cstdint>
#include <filesystem>
#include <linux/input.h>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <puppet/base/Result.hpp>
#include <puppet/drivers/EvdevTouch.hpp>
#include <puppet/drivers/EventLoop.hpp>

namespace puppet::drivers {

// An evdev description in the terms evemu-record prints: name, INPUT_PROP_DIRECT and the
// absolute axes. With libevdev it goes through libevdev_new() + libevdev_enable_event_code()
// and capsFromLibevdev(), the code that reads real devices.
struct AbsAxis {
    unsigned code = 0;
    input_absinfo info{};
};
TouchCaps describeTouchDevice(const std::string& name, bool direct,
                              const std::vector<AbsAxis>& axes);
// A 10-finger 800x480 panel like the Raspberry Pi display's FT5406.
TouchCaps fakeTouchCaps();

struct TouchRecording {
    TouchCaps caps;
    std::vector<input_event> events;  // with their recorded timestamps
};
// evemu-record text: "N:" name, "P:" property bytes, "A:" axes (hex code, then min max fuzz flat
// resolution), "E:" events ("<sec>.<usec> <type hex> <code hex> <value>"). Errors name the line.
Result<TouchRecording> parseEvemuRecording(std::string_view text);
Result<TouchRecording> loadEvemuRecording(const std::filesystem::path& path);

class FakeTouchDevice {
public:
    explicit FakeTouchDevice(const Clock& clock, TouchCaps caps = fakeTouchCaps());
    FakeTouchDevice(const FakeTouchDevice&) = delete;
    FakeTouchDevice& operator=(const FakeTouchDevice&) = delete;

    const TouchCaps& caps() const { return caps_; }

    // Protocol B records as a driver emits them, stamped with the clock's now. Nothing reaches
    // the reader before frame() (SYN_REPORT) except when it is written raw.
    void down(int slot, int x, int y);  // a new tracking id in `slot`
    void move(int slot, int x, int y);
    void up(int slot);
    void frame();
    // Any record (also tracked in the kernel-side state).
    void write(const input_event& ev);

    // The client's buffer is full: records from now on are lost, until overrun() puts the
    // SYN_DROPPED the kernel inserts in their place.
    void loseRecords() { losing_ = true; }
    void overrun();

    // Unplugging closes the pipe (the reader sees end of file) and open() fails until plug().
    void unplug();
    void plug() { plugged_ = true; }
    bool plugged() const { return plugged_; }
    int opens() const { return opens_; }

    // Opens the device: a fresh pipe each time. Borrows *this.
    std::unique_ptr<TouchDeviceOpener> opener();
    // Whether the resync query answers (false: the driver has to cancel contacts instead).
    void setQueryable(bool yes) { queryable_ = yes; }

    // The kernel's view.
    const MtSnapshot& state() const { return kernel_; }
    std::uint64_t writeFailures() const { return writeFailures_; }

private:
    class Opener;
    class Query;
    void put(std::uint16_t type, std::uint16_t code, std::int32_t value);
    void selectSlot(int slot);
    void track(const input_event& ev);

    const Clock& clock_;
    TouchCaps caps_;
    UniqueFd writeEnd_;
    MtSnapshot kernel_;
    int writtenSlot_ = -1;  // last ABS_MT_SLOT sent (the kernel filters repeats)
    int nextId_ = 100;
    bool plugged_ = true;
    bool losing_ = false;
    bool queryable_ = true;
    int opens_ = 0;
    std::uint64_t writeFailures_ = 0;
};

// Replays a recording into a fake device on the loop's clock, each record when its time comes
// (times rebased so the first record is "now" at construction).
class TouchReplay {
public:
    TouchReplay(EventLoop& loop, FakeTouchDevice& device, TouchRecording recording);
    bool finished() const { return next_ >= recording_.events.size(); }

private:
    void fire();
    EventLoop& loop_;
    FakeTouchDevice& device_;
    TouchRecording recording_;
    Duration offset_{};  // loop time minus recorded time
    std::size_t next_ = 0;
    Timer timer_;
};

}  // namespace puppet::drivers
