#include <cerrno>
#include <charconv>
#include <fstream>
#include <sstream>
#include <unistd.h>
#include <utility>

#include <puppet/drivers/FakeTouchDevice.hpp>

#if PUPPET_HAVE_EVDEV
#include <libevdev/libevdev.h>
#endif

namespace puppet::drivers {

TouchCaps describeTouchDevice(const std::string& name, bool direct,
                              const std::vector<AbsAxis>& axes) {
#if PUPPET_HAVE_EVDEV
    std::unique_ptr<libevdev, void (*)(libevdev*)> dev(libevdev_new(), &libevdev_free);
    libevdev_set_name(dev.get(), name.c_str());
    if (direct) {
        libevdev_enable_property(dev.get(), INPUT_PROP_DIRECT);
    }
    libevdev_enable_event_type(dev.get(), EV_ABS);
    for (const AbsAxis& a : axes) {
        libevdev_enable_event_code(dev.get(), EV_ABS, a.code, &a.info);
    }
    return capsFromLibevdev(dev.get());
#else
    TouchCaps caps;
    caps.name = name;
    caps.direct = direct;
    auto find = [&](unsigned code) -> const input_absinfo* {
        for (const auto& a : axes) {
            if (a.code == code) {
                return &a.info;
            }
        }
        return nullptr;
    };
    const auto* slot = find(ABS_MT_SLOT);
    const auto* mx = find(ABS_MT_POSITION_X);
    const auto* my = find(ABS_MT_POSITION_Y);
    caps.multitouch = slot && mx && my;
    const auto* ax = caps.multitouch ? mx : find(ABS_X);
    const auto* ay = caps.multitouch ? my : find(ABS_Y);
    caps.slots = caps.multitouch ? slot->maximum + 1 : 1;
    if (ax && ay) {
        caps.x = {ax->minimum, ax->maximum, ax->resolution};
        caps.y = {ay->minimum, ay->maximum, ay->resolution};
    }
    return caps;
#endif
}

TouchCaps fakeTouchCaps() {
    auto axis = [](unsigned code, int max) {
        AbsAxis a;
        a.code = code;
        a.info.minimum = 0;
        a.info.maximum = max;
        return a;
    };
    return describeTouchDevice(
        "Fake FT5406 touchscreen", true,
        {axis(ABS_X, 799), axis(ABS_Y, 479), axis(ABS_MT_SLOT, 9), axis(ABS_MT_POSITION_X, 799),
         axis(ABS_MT_POSITION_Y, 479), axis(ABS_MT_TRACKING_ID, 65535)});
}

Result<TouchRecording> parseEvemuRecording(std::string_view text) {
    TouchRecording rec;
    std::string name = "recorded touchscreen";
    bool direct = false;
    std::vector<AbsAxis> axes;
    std::size_t pos = 0;
    std::size_t lineNo = 0;
    while (pos < text.size()) {
        const std::size_t end = std::min(text.find('\n', pos), text.size());
        std::string line(text.substr(pos, end - pos));
        pos = end + 1;
        ++lineNo;
        if (!line.empty() && line.back() == '\r') {
            line.pop_back();
        }
        const std::string where = "evemu line " + std::to_string(lineNo) + ": ";
        if (line.rfind("N: ", 0) == 0) {
            name = line.substr(3);
        } else if (line.rfind("P: ", 0) == 0) {
            unsigned first = 0;
            std::istringstream in(line.substr(3));
            if (in >> std::hex >> first) {
                direct = (first & (1u << INPUT_PROP_DIRECT)) != 0;
            }
        } else if (line.rfind("A: ", 0) == 0) {
            std::istringstream in(line.substr(3));
            AbsAxis a;
            if (!(in >> std::hex >> a.code >> std::dec >> a.info.minimum >> a.info.maximum >>
                  a.info.fuzz >> a.info.flat)) {
                return fail(Errc::ParseError, where +
                                                  "expected 'A: <code hex> <min> <max> "
                                                  "<fuzz> <flat> [<resolution>]'");
            }
            if (!(in >> a.info.resolution)) {
                a.info.resolution = 0;
            }
            if (a.code > ABS_MAX) {
                return fail(Errc::ParseError, where + "axis code above ABS_MAX");
            }
            axes.push_back(a);
        } else if (line.rfind("E: ", 0) == 0) {
            const std::string body = line.substr(
                3, line.find('#') == std::string::npos ? std::string::npos : line.find('#') - 3);
            std::istringstream in(body);
            std::string stamp;
            unsigned type = 0;
            unsigned code = 0;
            long value = 0;
            if (!(in >> stamp >> std::hex >> type >> code >> std::dec >> value)) {
                return fail(Errc::ParseError,
                            where + "expected 'E: <sec>.<usec> <type hex> <code hex> <value>'");
            }
            const auto dot = stamp.find('.');
            long long sec = 0;
            long long usec = 0;
            const bool okSec =
                dot != std::string::npos &&
                std::from_chars(stamp.data(), stamp.data() + dot, sec).ec == std::errc() &&
                std::from_chars(stamp.data() + dot + 1, stamp.data() + stamp.size(), usec).ec ==
                    std::errc();
            if (!okSec || sec < 0 || usec < 0 || usec > 999999) {
                return fail(Errc::ParseError, where + "bad timestamp '" + stamp + "'");
            }
            if (type > EV_MAX || code > KEY_MAX || value < INT32_MIN || value > INT32_MAX) {
                return fail(Errc::ParseError, where + "type, code or value out of range");
            }
            const Instant t =
                Instant{} + std::chrono::seconds(sec) + std::chrono::microseconds(usec);
            rec.events.push_back(makeEvent(t, static_cast<std::uint16_t>(type),
                                           static_cast<std::uint16_t>(code),
                                           static_cast<std::int32_t>(value)));
        }
    }
    if (rec.events.empty()) {
        return fail(Errc::ParseError, "the recording has no events (no 'E:' lines)");
    }
    rec.caps = describeTouchDevice(name, direct, axes);
    if (rec.caps.x.maximum <= rec.caps.x.minimum) {
        return fail(Errc::ParseError, "the recording describes no touch position axes");
    }
    return rec;
}

Result<TouchRecording> loadEvemuRecording(const std::filesystem::path& path) {
    std::ifstream in(path);
    if (!in) {
        return fail(Errc::NotFound, "cannot read " + path.string());
    }
    std::ostringstream text;
    text << in.rdbuf();
    auto r = parseEvemuRecording(text.str());
    if (!r) {
        r.error().message = path.filename().string() + ": " + r.error().message;
    }
    return r;
}

class FakeTouchDevice::Query final : public MtStateQuery {
public:
    explicit Query(FakeTouchDevice& d) : d_(d) {}
    bool query(MtSnapshot& out) override {
        if (!d_.queryable_) {
            return false;
        }
        out.currentSlot = d_.kernel_.currentSlot;
        for (std::size_t i = 0; i < out.slots.size() && i < d_.kernel_.slots.size(); ++i) {
            out.slots[i] = d_.kernel_.slots[i];
        }
        return true;
    }

private:
    FakeTouchDevice& d_;
};

class FakeTouchDevice::Opener final : public TouchDeviceOpener {
public:
    explicit Opener(FakeTouchDevice& d) : d_(d) {}
    Result<OpenedTouchDevice> open() override {
        if (!d_.plugged_) {
            return fail(Errc::NotFound, "fake touchscreen: not plugged in");
        }
        Pipe p = makePipe();
        d_.writeEnd_ = std::move(p.write);
        d_.writtenSlot_ = -1;
        ++d_.opens_;
        OpenedTouchDevice out;
        out.fd = std::move(p.read);
        out.caps = d_.caps_;
        out.query = std::make_unique<Query>(d_);
        out.path = "fake:" + d_.caps_.name;
        return out;
    }
    std::string describe() const override { return "fake:" + d_.caps_.name; }

private:
    FakeTouchDevice& d_;
};

FakeTouchDevice::FakeTouchDevice(const Clock& clock, TouchCaps caps)
    : clock_(clock), caps_(std::move(caps)) {
    kernel_.slots.resize(static_cast<std::size_t>(std::max(caps_.slots, 1)));
}

std::unique_ptr<TouchDeviceOpener> FakeTouchDevice::opener() {
    return std::make_unique<Opener>(*this);
}

void FakeTouchDevice::track(const input_event& ev) {
    if (ev.type == EV_ABS) {
        if (ev.code == ABS_MT_SLOT) {
            kernel_.currentSlot = ev.value;
            return;
        }
        const int s = kernel_.currentSlot;
        if (s < 0 || static_cast<std::size_t>(s) >= kernel_.slots.size()) {
            return;
        }
        auto& slot = kernel_.slots[static_cast<std::size_t>(s)];
        if (ev.code == ABS_MT_TRACKING_ID) {
            slot.trackingId = ev.value;
        } else if (ev.code == ABS_MT_POSITION_X) {
            slot.x = ev.value;
        } else if (ev.code == ABS_MT_POSITION_Y) {
            slot.y = ev.value;
        }
    }
}

void FakeTouchDevice::write(const input_event& ev) {
    track(ev);
    if (losing_ || !writeEnd_) {
        return;
    }
    const auto n = ::write(writeEnd_.get(), &ev, sizeof ev);
    if (n != static_cast<ssize_t>(sizeof ev)) {
        ++writeFailures_;
    }
}

void FakeTouchDevice::put(std::uint16_t type, std::uint16_t code, std::int32_t value) {
    write(makeEvent(clock_.now(), type, code, value));
}

void FakeTouchDevice::selectSlot(int slot) {
    if (writtenSlot_ != slot || losing_) {
        put(EV_ABS, ABS_MT_SLOT, slot);
        writtenSlot_ = losing_ ? -1 : slot;
    }
}

void FakeTouchDevice::down(int slot, int x, int y) {
    selectSlot(slot);
    put(EV_ABS, ABS_MT_TRACKING_ID, nextId_++);
    put(EV_ABS, ABS_MT_POSITION_X, x);
    put(EV_ABS, ABS_MT_POSITION_Y, y);
}

void FakeTouchDevice::move(int slot, int x, int y) {
    selectSlot(slot);
    put(EV_ABS, ABS_MT_POSITION_X, x);
    put(EV_ABS, ABS_MT_POSITION_Y, y);
}

void FakeTouchDevice::up(int slot) {
    selectSlot(slot);
    put(EV_ABS, ABS_MT_TRACKING_ID, -1);
}

void FakeTouchDevice::frame() {
    put(EV_SYN, SYN_REPORT, 0);
}

void FakeTouchDevice::overrun() {
    losing_ = false;
    writtenSlot_ = -1;
    put(EV_SYN, SYN_DROPPED, 0);
}

void FakeTouchDevice::unplug() {
    plugged_ = false;
    writeEnd_.reset();
}

TouchReplay::TouchReplay(EventLoop& loop, FakeTouchDevice& device, TouchRecording recording)
    : loop_(loop),
      device_(device),
      recording_(std::move(recording)),
      timer_(loop, [this] { fire(); }) {
    if (!recording_.events.empty()) {
        offset_ = loop_.now() - eventTime(recording_.events.front());
        timer_.startAt(loop_.now());
    }
}

void TouchReplay::fire() {
    const Instant now = loop_.now();
    while (next_ < recording_.events.size()) {
        input_event ev = recording_.events[next_];
        const Instant t = eventTime(ev) + offset_;
        if (t > now) {
            timer_.startAt(t);
            return;
        }
        const input_event rebased = makeEvent(t, ev.type, ev.code, ev.value);
        device_.write(rebased);
        ++next_;
    }
}

}  // namespace puppet::drivers
