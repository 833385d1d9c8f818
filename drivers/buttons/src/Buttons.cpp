#include <cerrno>
#include <charconv>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <puppet/base/Log.hpp>
#include <puppet/drivers/Buttons.hpp>

#if PUPPET_HAVE_GPIOD
#include <puppet/drivers/GpiodButtons.hpp>
#endif

namespace puppet::drivers {

const char* name(ButtonAction action) {
    switch (action) {
        case ButtonAction::Press:
            return "press";
        case ButtonAction::Release:
            return "release";
        case ButtonAction::LongPress:
            return "long-press";
    }
    return "unknown";
}

struct ButtonDebouncer::State {
    State(EventLoop& loop, ButtonDebouncer& owner, std::size_t index)
        : settleTimer(loop, [&owner, index] { owner.settle(index); }),
          longTimer(loop, [&owner, index] { owner.longPress(index); }) {}
    bool raw = false;     // last edge's level
    bool stable = false;  // the debounced level
    Instant lastEdge{};
    Instant pressedAt{};
    bool longReported = false;
    bool longDeferred = false;  // the threshold passed while a release was still settling
    Timer settleTimer;
    Timer longTimer;
};

ButtonDebouncer::ButtonDebouncer(EventLoop& loop, std::vector<std::string> names,
                                 ButtonTiming timing)
    : loop_(loop), names_(std::move(names)), timing_(timing) {
    states_.reserve(names_.size());
    for (std::size_t i = 0; i < names_.size(); ++i) {
        states_.push_back(std::make_unique<State>(loop_, *this, i));
    }
}

ButtonDebouncer::~ButtonDebouncer() = default;

void ButtonDebouncer::setInitial(std::size_t button, bool pressed) {
    if (button >= states_.size()) {
        return;
    }
    State& s = *states_[button];
    s.raw = s.stable = pressed;
    s.lastEdge = s.pressedAt = loop_.now();
    // Held at start-up: not a press the user just made, so no long-press either.
    s.longReported = pressed;
}

void ButtonDebouncer::onLevel(std::size_t button, bool pressed, Instant t) {
    if (button >= states_.size()) {
        return;
    }
    State& s = *states_[button];
    s.raw = pressed;
    s.lastEdge = t;
    s.settleTimer.startAt(t + timing_.debounce);
}

void ButtonDebouncer::onLevelRead(std::size_t button, bool pressed, Instant t) {
    if (button < states_.size() && states_[button]->raw != pressed) {
        onLevel(button, pressed, t);
    }
}

bool ButtonDebouncer::pressed(std::size_t button) const {
    return button < states_.size() && states_[button]->stable;
}

void ButtonDebouncer::settle(std::size_t button) {
    State& s = *states_[button];
    if (s.raw == s.stable) {
        // A glitch that came back before it settled; if it hid the long-press threshold, the
        // button was held all along.
        if (s.longDeferred) {
            s.longDeferred = false;
            longPress(button);
        }
        return;
    }
    s.longDeferred = false;
    s.stable = s.raw;
    ButtonEvent e;
    e.button = button;
    e.name = names_[button];
    e.time = s.lastEdge;
    if (s.stable) {
        s.pressedAt = s.lastEdge;
        s.longReported = false;
        s.longTimer.startAt(s.pressedAt + timing_.longPress);
        e.action = ButtonAction::Press;
    } else {
        s.longTimer.stop();
        e.action = ButtonAction::Release;
        e.held = s.lastEdge - s.pressedAt;
        e.wasLongPress = s.longReported;
    }
    if (handler_) {
        handler_(e);
    }
}

void ButtonDebouncer::longPress(std::size_t button) {
    State& s = *states_[button];
    if (!s.stable || s.longReported) {
        return;
    }
    if (!s.raw) {
        s.longDeferred = true;  // released just before the threshold, unless that is a bounce
        return;
    }
    s.longReported = true;
    ButtonEvent e;
    e.button = button;
    e.name = names_[button];
    e.action = ButtonAction::LongPress;
    e.time = s.pressedAt + timing_.longPress;
    e.held = timing_.longPress;
    if (handler_) {
        handler_(e);
    }
}

void Buttons::report(DeviceEventKind kind, std::string message, Instant time) const {
    log::write(kind == DeviceEventKind::Error || kind == DeviceEventKind::Disconnected
                   ? log::Level::Warning
                   : log::Level::Info,
               "buttons", message);
    if (status_) {
        status_(DeviceEvent{kind, std::move(message), time});
    }
}

Result<std::vector<ButtonScriptStep>> parseButtonScript(std::string_view text,
                                                        std::span<const ButtonLine> buttons) {
    std::vector<ButtonScriptStep> steps;
    std::size_t lineNo = 0;
    double lastMs = 0;
    std::size_t pos = 0;
    while (pos <= text.size()) {
        const std::size_t end = std::min(text.find('\n', pos), text.size());
        std::string line(text.substr(pos, end - pos));
        pos = end + 1;
        ++lineNo;
        if (const auto hash = line.find('#'); hash != std::string::npos) {
            line.resize(hash);
        }
        std::istringstream in(line);
        std::string timeText, button, level, extra;
        if (!(in >> timeText)) {
            if (end == text.size()) {
                break;
            }
            continue;  // blank or comment
        }
        const std::string where = "button script line " + std::to_string(lineNo) + ": ";
        if (!(in >> button >> level)) {
            return fail(Errc::ParseError, where + "expected '<ms> <button> <level>'");
        }
        if (in >> extra) {
            return fail(Errc::ParseError, where + "unexpected '" + extra + "'");
        }
        double ms = 0;
        const auto [ptr, ec] =
            std::from_chars(timeText.data(), timeText.data() + timeText.size(), ms);
        if (ec != std::errc() || ptr != timeText.data() + timeText.size() || !(ms >= 0) ||
            ms > 1e9) {
            return fail(Errc::ParseError, where + "'" + timeText + "' is not a time in ms");
        }
        if (ms < lastMs) {
            return fail(Errc::ParseError,
                        where + "time " + timeText + " ms is before the " + "previous line's");
        }
        lastMs = ms;
        std::size_t index = buttons.size();
        for (std::size_t i = 0; i < buttons.size(); ++i) {
            if (buttons[i].name == button) {
                index = i;
            }
        }
        if (index == buttons.size()) {
            return fail(Errc::ParseError, where + "no button named '" + button + "'");
        }
        bool pressed = false;
        if (level == "down") {
            pressed = true;
        } else if (level == "up") {
            pressed = false;
        } else if (level == "low" || level == "0") {
            pressed = buttons[index].activeLow;
        } else if (level == "high" || level == "1") {
            pressed = !buttons[index].activeLow;
        } else {
            return fail(Errc::ParseError,
                        where + "level '" + level + "' is not down, up, low, high, 0 or 1");
        }
        steps.push_back(ButtonScriptStep{
            std::chrono::duration_cast<Duration>(std::chrono::duration<double, std::milli>(ms)),
            index, pressed});
        if (end == text.size()) {
            break;
        }
    }
    return steps;
}

namespace {

std::vector<std::string> namesOf(std::span<const ButtonLine> buttons) {
    std::vector<std::string> names;
    for (const auto& b : buttons) {
        names.push_back(b.name);
    }
    return names;
}

std::string scriptText(const ScriptedButtonsConfig& config) {
    if (config.scriptPath.empty()) {
        return config.script;
    }
    std::ifstream in(config.scriptPath);
    if (!in) {
        throw std::invalid_argument("cannot read the button script " + config.scriptPath);
    }
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

}  // namespace

ScriptedButtons::ScriptedButtons(EventLoop& loop, const ScriptedButtonsConfig& config)
    : loop_(loop),
      debouncer_(loop, namesOf(config.buttons), config.timing),
      start_(loop.now()),
      timer_(loop, [this] { fire(); }) {
    auto steps = parseButtonScript(scriptText(config), config.buttons);
    if (!steps) {
        throw std::invalid_argument(steps.error().message);
    }
    steps_ = std::move(*steps);
    debouncer_.setHandler([this](const ButtonEvent& e) { emit(e); });
    if (!steps_.empty()) {
        timer_.startAt(start_ + steps_.front().at);
    }
}

ScriptedButtons::~ScriptedButtons() = default;

void ScriptedButtons::fire() {
    const Instant now = loop_.now();
    while (next_ < steps_.size() && start_ + steps_[next_].at <= now) {
        const auto& step = steps_[next_++];
        debouncer_.onLevel(step.button, step.pressed, start_ + step.at);
    }
    if (next_ < steps_.size()) {
        timer_.startAt(start_ + steps_[next_].at);
    }
}

WaitingButtons::WaitingButtons(EventLoop& loop, Opener open, std::vector<std::string> names,
                               std::unique_ptr<Buttons> initial, std::string why, Duration interval)
    : loop_(loop),
      open_(std::move(open)),
      names_(std::move(names)),
      why_(std::move(why)),
      interval_(interval),
      timer_(loop, [this] { look(); }),
      loseTimer_(loop, [this] { lose(); }) {
    if (initial) {
        problems_ = initial->problems();
        adopt(std::move(initial));
    } else {
        timer_.start(interval_);
    }
}

WaitingButtons::~WaitingButtons() = default;

std::string_view WaitingButtons::backendName() const {
    return inner_ ? inner_->backendName() : "null";
}

bool WaitingButtons::pressed(std::size_t button) const {
    if (!inner_) {
        return false;
    }
    for (std::size_t i = 0; i < toOurs_.size(); ++i) {
        if (toOurs_[i] == button) {
            return inner_->pressed(i);
        }
    }
    return false;
}

void WaitingButtons::adopt(std::unique_ptr<Buttons> inner) {
    inner_ = std::move(inner);
    toOurs_.clear();
    for (const auto& n : inner_->names()) {
        std::size_t ours = 0;
        while (ours < names_.size() && names_[ours] != n) {
            ++ours;
        }
        toOurs_.push_back(ours);  // names_.size(): not a configured button (not passed on)
    }
    inner_->setHandler([this](const ButtonEvent& e) {
        if (e.button >= toOurs_.size() || toOurs_[e.button] >= names_.size()) {
            return;
        }
        ButtonEvent out = e;
        out.button = toOurs_[e.button];
        out.name = names_[out.button];
        emit(out);
    });
    inner_->setStatusHandler([this](const DeviceEvent& e) {
        forward(e);  // the inner buttons logged it
        if (e.kind == DeviceEventKind::Error || e.kind == DeviceEventKind::Disconnected) {
            loseTimer_.start(Duration::zero());
        }
    });
}

void WaitingButtons::lose() {
    if (!inner_) {
        return;
    }
    inner_.reset();
    toOurs_.clear();
    report(DeviceEventKind::Disconnected,
           "the buttons stopped reporting; looking for them again every " +
               std::to_string(static_cast<long long>(toMilliseconds(interval_))) + " ms",
           loop_.now());
    timer_.start(interval_);
}

void WaitingButtons::look() {
    std::unique_ptr<Buttons> found = lookFor<Buttons>(open_, why_, "buttons");
    if (!found) {
        timer_.start(interval_);
        return;
    }
    problems_ = found->problems();
    adopt(std::move(found));
    std::string which;
    for (const auto& n : inner_->names()) {
        which += (which.empty() ? "" : ", ") + n;
    }
    report(DeviceEventKind::Reconnected, "buttons found: " + which, loop_.now());
}

Opened<Buttons> openButtons(EventLoop& loop, const ButtonsConfig& config) {
    using B = Backend<Buttons, ButtonsConfig>;
    std::vector<B> backends;
#if PUPPET_HAVE_GPIOD
    backends.push_back(B{"gpiod", true, [](EventLoop& l, const ButtonsConfig& c) {
                             return std::unique_ptr<Buttons>(new GpiodButtons(l, c.gpio));
                         }});
#endif
    backends.push_back(B{"script", false, [](EventLoop& l, const ButtonsConfig& c) {
                             return std::unique_ptr<Buttons>(new ScriptedButtons(l, c.script));
                         }});
    backends.push_back(B{"null", false, [](EventLoop&, const ButtonsConfig&) {
                             return std::unique_ptr<Buttons>(new NullButtons());
                         }});
    auto opened =
        openFirst<Buttons, ButtonsConfig>(backends, config.backend, loop, config, "buttons");
#if PUPPET_HAVE_GPIOD
    const bool gpiod = opened.backend == "gpiod";
    const bool gpiodFailed = opened.backend == "null" && !config.gpio.buttons.empty() &&
                             (config.backend == "gpiod" || config.backend == "auto");
    if (gpiod || gpiodFailed) {
        std::vector<std::string> names;
        for (const auto& b : config.gpio.buttons) {
            names.push_back(b.name);
        }
        std::string why = "no buttons";
        for (const auto& f : opened.failures) {
            why += "; " + f;
        }
        auto open = [&loop, gpio = config.gpio](std::string& failure) {
            failure.clear();
            try {
                return std::unique_ptr<Buttons>(new GpiodButtons(loop, gpio));
            } catch (const std::exception& e) {
                failure = e.what();
            }
            return std::unique_ptr<Buttons>();
        };
        opened.device = std::make_unique<WaitingButtons>(
            loop, std::move(open), std::move(names),
            gpiod ? std::move(opened.device) : std::unique_ptr<Buttons>(), std::move(why));
    }
#endif
    return opened;
}

}  // namespace puppet::drivers
