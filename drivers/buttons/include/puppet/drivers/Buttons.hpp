#pragma once

// The kiosk's arcade buttons: press, release and long-press of named buttons, debounced in user
// space (libgpiod 1.6 has no kernel debounce). Backends: libgpiod edge events (GpiodButtons.hpp,
// built when PUPPET_HAVE_GPIOD), a timestamped script (the fake), and null (no buttons: the kiosk
// runs on the touchscreen). Every backend feeds raw levels to one ButtonDebouncer, so the timing
// logic tested on a FakeClock is the one the board runs.

#include <cstddef>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <puppet/base/Result.hpp>
#include <puppet/drivers/Clock.hpp>
#include <puppet/drivers/Device.hpp>
#include <puppet/drivers/EventLoop.hpp>

namespace puppet::drivers {

// One button of the board config.
struct ButtonLine {
    std::string name;       // what the firmware calls it: "capture", "next", "play"
    std::string line;       // GPIO line name ("GPIO17", "BUTTON_A") or offset on the chip ("17")
    bool activeLow = true;  // pressed pulls the line low (a switch to ground with a pull-up)
};

struct ButtonTiming {
    Duration debounce = std::chrono::milliseconds(20);    // a level must hold this long to count
    Duration longPress = std::chrono::milliseconds(800);  // held this long: LongPress
};

enum class LineBias { AsIs, PullUp, PullDown, Disabled };

struct GpioButtonsConfig {
    std::string chip = "gpiochip0";  // path, name, label or number (libgpiod's lookup)
    std::vector<ButtonLine> buttons;
    LineBias bias = LineBias::AsIs;  // the board's resistors usually do this
    ButtonTiming timing;
    std::string consumer = "paper-puppet";
};

// The fake: a script of timestamped levels (see parseButtonScript), from text or a file.
struct ScriptedButtonsConfig {
    std::string script;      // inline text, used when path is empty
    std::string scriptPath;  // a file holding the script
    std::vector<ButtonLine> buttons;
    ButtonTiming timing;
};

struct ButtonsConfig {
    std::string backend = "auto";  // "gpiod", "script", "null" or "auto"
    GpioButtonsConfig gpio;
    ScriptedButtonsConfig script;
};

enum class ButtonAction { Press, Release, LongPress };
const char* name(ButtonAction action);

struct ButtonEvent {
    std::size_t button = 0;  // index into Buttons::names()
    std::string_view name;   // valid while the Buttons object lives
    ButtonAction action = ButtonAction::Press;
    Instant time{};   // the edge that started the stable level (LongPress: press + threshold)
    Duration held{};  // Release and LongPress: how long it was held
    bool wasLongPress = false;  // Release: a LongPress was reported for this press
};
using ButtonHandler = std::function<void(const ButtonEvent&)>;

// User-space debounce and long-press on the loop's clock. A raw level counts once it has held
// for `debounce` after its last edge (a glitch shorter than that is never reported); the event
// time is that last edge. Press arms the long-press timer at press + longPress.
class ButtonDebouncer {
public:
    ButtonDebouncer(EventLoop& loop, std::vector<std::string> names, ButtonTiming timing);
    ~ButtonDebouncer();
    ButtonDebouncer(const ButtonDebouncer&) = delete;
    ButtonDebouncer& operator=(const ButtonDebouncer&) = delete;

    void setHandler(ButtonHandler handler) { handler_ = std::move(handler); }
    // The level at start-up, adopted without an event.
    void setInitial(std::size_t button, bool pressed);
    // An edge: the raw logical level (true = pressed) at time t.
    void onLevel(std::size_t button, bool pressed, Instant t);
    // The level read from the line at t: an edge only when it differs from the last raw level
    // (an edge whose event was lost: the kernel drops events once a line's queue is full).
    void onLevelRead(std::size_t button, bool pressed, Instant t);
    bool pressed(std::size_t button) const;
    const std::vector<std::string>& names() const { return names_; }

private:
    struct State;
    void settle(std::size_t button);
    void longPress(std::size_t button);

    EventLoop& loop_;
    std::vector<std::string> names_;
    ButtonTiming timing_;
    std::vector<std::unique_ptr<State>> states_;
    ButtonHandler handler_;
};

class Buttons {
public:
    virtual ~Buttons() = default;
    virtual std::string_view backendName() const = 0;
    // The buttons that work (a configured line that is missing is left out and reported).
    virtual const std::vector<std::string>& names() const = 0;
    virtual bool pressed(std::size_t button) const = 0;
    // Problems found while opening (a missing line), for the maintenance screen.
    const std::vector<std::string>& problems() const { return problems_; }

    void setHandler(ButtonHandler handler) { handler_ = std::move(handler); }
    void setStatusHandler(DeviceEventHandler handler) { status_ = std::move(handler); }

protected:
    void emit(const ButtonEvent& e) const {
        if (handler_) {
            handler_(e);
        }
    }
    void report(DeviceEventKind kind, std::string message, Instant time) const;
    // Passes an event on without logging it (a wrapper of buttons that logged it already).
    void forward(const DeviceEvent& e) const {
        if (status_) {
            status_(e);
        }
    }
    std::vector<std::string> problems_;

private:
    ButtonHandler handler_;
    DeviceEventHandler status_;
};

// No buttons at all.
class NullButtons final : public Buttons {
public:
    std::string_view backendName() const override { return "null"; }
    const std::vector<std::string>& names() const override { return names_; }
    bool pressed(std::size_t) const override { return false; }

private:
    std::vector<std::string> names_;
};

// One step of a button script.
struct ButtonScriptStep {
    Duration at{};           // since the script started
    std::size_t button = 0;  // index into the config's buttons
    bool pressed = false;    // logical level after this edge
};

// The script format, one edge a line ('#' starts a comment):
//   <milliseconds since start> <button name> <level>
// where level is "down"/"up" (pressed/released) or the line's physical "low"/"high" ("0"/"1"),
// read through the button's activeLow. Times must not go backwards. Errors name the line.
Result<std::vector<ButtonScriptStep>> parseButtonScript(std::string_view text,
                                                        std::span<const ButtonLine> buttons);

// The fake: replays a script on the loop's clock through the real debouncer, starting when
// constructed. Throws std::invalid_argument on a bad script.
class ScriptedButtons final : public Buttons {
public:
    ScriptedButtons(EventLoop& loop, const ScriptedButtonsConfig& config);
    ~ScriptedButtons() override;
    std::string_view backendName() const override { return "script"; }
    const std::vector<std::string>& names() const override { return debouncer_.names(); }
    bool pressed(std::size_t button) const override { return debouncer_.pressed(button); }
    bool finished() const { return next_ >= steps_.size(); }

private:
    void fire();

    EventLoop& loop_;
    ButtonDebouncer debouncer_;
    std::vector<ButtonScriptStep> steps_;
    std::size_t next_ = 0;
    Instant start_;
    Timer timer_;
};

// Buttons that come and go: a GPIO chip missing at start (a USB GPIO adapter that enumerates
// late) or lost while running (a loose plug, a hub reset). Without buttons it asks `open` every
// `interval`; when the buttons it has report Error or Disconnected (their lines stopped
// reporting), it lets them go and asks again. names() are the configured buttons throughout,
// and events carry those names, whatever subset the inner buttons have.
class WaitingButtons final : public Buttons {
public:
    // Returns buttons, or nullptr with `why` set; called on the loop's thread.
    using Opener = std::function<std::unique_ptr<Buttons>(std::string& why)>;
    WaitingButtons(EventLoop& loop, Opener open, std::vector<std::string> names,
                   std::unique_ptr<Buttons> initial, std::string why,
                   Duration interval = std::chrono::seconds(1));
    ~WaitingButtons() override;

    std::string_view backendName() const override;
    const std::vector<std::string>& names() const override { return names_; }
    bool pressed(std::size_t button) const override;
    bool connected() const { return inner_ != nullptr; }

private:
    void adopt(std::unique_ptr<Buttons> inner);
    void look();
    void lose();

    EventLoop& loop_;
    Opener open_;
    std::vector<std::string> names_;
    std::string why_;
    Duration interval_;
    std::unique_ptr<Buttons> inner_;
    std::vector<std::size_t> toOurs_;  // inner index -> index into names_
    Timer timer_;
    Timer loseTimer_;  // lets go of the inner buttons outside their own callback
};

// The configured backend, then gpiod (if built), then null; every failure is logged and kept.
// gpiod buttons are held in a WaitingButtons, so a chip that is missing or goes away is looked
// for again every second.
Opened<Buttons> openButtons(EventLoop& loop, const ButtonsConfig& config);

}  // namespace puppet::drivers
