#pragma once

// Buttons on GPIO lines through libgpiod 1.6 (the v1 C++ API; built when PUPPET_HAVE_GPIOD).
// Each line is requested for both edges, its event fd watched by the loop, and its edges fed to
// the shared ButtonDebouncer. Active-low is applied here, not by the kernel, so the debouncer
// always sees "pressed". libgpiod stays inside GpiodButtons.cpp.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <puppet/drivers/Buttons.hpp>

namespace puppet::drivers {

class GpiodButtons final : public Buttons {
public:
    // Throws std::runtime_error when the chip cannot be opened or none of the lines can be
    // requested. Lines that are missing or busy are left out and listed in problems().
    GpiodButtons(EventLoop& loop, const GpioButtonsConfig& config);
    ~GpiodButtons() override;

    std::string_view backendName() const override { return "gpiod"; }
    const std::vector<std::string>& names() const override;
    bool pressed(std::size_t button) const override;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// "17" -> 17; anything that is not a plain decimal offset -> nullopt (then it is a line name).
std::optional<unsigned> parseLineOffset(const std::string& spec);

}  // namespace puppet::drivers
