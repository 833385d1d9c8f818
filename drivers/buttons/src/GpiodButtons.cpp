#include <algorithm>
#include <charconv>
#include <optional>
#include <poll.h>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include <gpiod.hpp>

#include <puppet/drivers/GpiodButtons.hpp>

namespace puppet::drivers {

std::optional<unsigned> parseLineOffset(const std::string& spec) {
    unsigned value = 0;
    if (spec.empty() || spec.size() > 6) {
        return std::nullopt;
    }
    const auto [ptr, ec] = std::from_chars(spec.data(), spec.data() + spec.size(), value);
    if (ec != std::errc() || ptr != spec.data() + spec.size()) {
        return std::nullopt;
    }
    return value;
}

namespace {

std::bitset<32> biasFlags(LineBias bias) {
    switch (bias) {
        case LineBias::PullUp:
            return gpiod::line_request::FLAG_BIAS_PULL_UP;
        case LineBias::PullDown:
            return gpiod::line_request::FLAG_BIAS_PULL_DOWN;
        case LineBias::Disabled:
            return gpiod::line_request::FLAG_BIAS_DISABLE;
        case LineBias::AsIs:
            break;
    }
    return {};
}

}  // namespace

struct GpiodButtons::Impl {
    struct Line {
        gpiod::line line;
        bool activeLow = true;
        std::size_t index = 0;
        std::unique_ptr<FdWatch> watch;
    };

    Impl(EventLoop& l, std::vector<std::string> names, ButtonTiming timing)
        : loop(l), debouncer(l, std::move(names), timing) {}

    EventLoop& loop;
    gpiod::chip chip;
    ButtonDebouncer debouncer;
    std::vector<Line> lines;  // reserved up front: FdWatch callbacks hold indices, not pointers
};

GpiodButtons::GpiodButtons(EventLoop& loop, const GpioButtonsConfig& config) {
    if (config.buttons.empty()) {
        throw std::runtime_error("no buttons are configured");
    }
    gpiod::chip chip;
    try {
        chip.open(config.chip, gpiod::chip::OPEN_LOOKUP);
    } catch (const std::exception& e) {
        throw std::runtime_error("GPIO chip '" + config.chip + "' cannot be opened: " + e.what());
    }

    struct Found {
        gpiod::line line;
        const ButtonLine* button;
    };
    std::vector<Found> found;
    for (const ButtonLine& b : config.buttons) {
        gpiod::line line;
        try {
            if (const auto offset = parseLineOffset(b.line)) {
                if (*offset >= chip.num_lines()) {
                    throw std::runtime_error("the chip has only " +
                                             std::to_string(chip.num_lines()) + " lines");
                }
                line = chip.get_line(*offset);
            } else {
                line = chip.find_line(b.line);
                if (!line) {
                    throw std::runtime_error("no line of that name on " + chip.name());
                }
            }
            gpiod::line_request request;
            request.consumer = config.consumer;
            request.request_type = gpiod::line_request::EVENT_BOTH_EDGES;
            request.flags = biasFlags(config.bias);
            line.request(request);
            found.push_back(Found{line, &b});
        } catch (const std::exception& e) {
            problems_.push_back("button '" + b.name + "' on line '" + b.line + "': " + e.what());
        }
    }
    if (found.empty()) {
        std::string why = "none of the " + std::to_string(config.buttons.size()) +
                          " button lines on '" + config.chip + "' could be requested";
        for (const auto& p : problems_) {
            why += "; " + p;
        }
        throw std::runtime_error(why);
    }

    std::vector<std::string> names;
    for (const auto& f : found) {
        names.push_back(f.button->name);
    }
    impl_ = std::make_unique<Impl>(loop, std::move(names), config.timing);
    impl_->chip = std::move(chip);
    impl_->debouncer.setHandler([this](const ButtonEvent& e) { emit(e); });
    impl_->lines.reserve(found.size());
    for (std::size_t i = 0; i < found.size(); ++i) {
        impl_->lines.push_back(Impl::Line{found[i].line, found[i].button->activeLow, i, nullptr});
    }
    for (auto& l : impl_->lines) {
        const int physical = l.line.get_value();
        impl_->debouncer.setInitial(l.index, (physical == 0) == l.activeLow);
        const std::size_t index = l.index;
        l.watch = std::make_unique<FdWatch>(
            loop, l.line.event_get_fd(), POLLIN, [this, index](short revents) {
                auto& line = impl_->lines[index];
                if ((revents & (POLLERR | POLLHUP | POLLNVAL)) != 0 && (revents & POLLIN) == 0) {
                    line.watch->setEvents(0);
                    report(DeviceEventKind::Error,
                           "button '" + impl_->debouncer.names()[index] +
                               "': its GPIO line stopped reporting events",
                           impl_->loop.now());
                    return;
                }
                try {
                    Instant last = impl_->loop.now();
                    for (const gpiod::line_event& ev : line.line.event_read_multiple()) {
                        const Instant now = impl_->loop.now();
                        const Instant t =
                            plausibleTimestamp(fromNanoseconds(ev.timestamp.count()), now);
                        const bool high = ev.event_type == gpiod::line_event::RISING_EDGE;
                        impl_->debouncer.onLevel(index, high != line.activeLow, t);
                        last = std::max(last, t);
                    }
                    // The kernel keeps 16 events per line and drops the rest: after a burst
                    // (a bouncy switch while the loop was busy) the last edge, a release, may be
                    // lost. The level now says where the button really is.
                    // Never before the last edge read (the kernel's clock may run ahead of ours).
                    impl_->debouncer.onLevelRead(
                        index, (line.line.get_value() == 0) == line.activeLow, last);
                } catch (const std::exception& e) {
                    report(DeviceEventKind::Error,
                           "button '" + impl_->debouncer.names()[index] +
                               "': reading its events failed: " + e.what(),
                           impl_->loop.now());
                }
            });
    }
    for (const auto& p : problems_) {
        report(DeviceEventKind::Error, p, loop.now());
    }
}

GpiodButtons::~GpiodButtons() = default;

const std::vector<std::string>& GpiodButtons::names() const {
    return impl_->debouncer.names();
}

bool GpiodButtons::pressed(std::size_t button) const {
    return impl_->debouncer.pressed(button);
}

}  // namespace puppet::drivers
