#pragma once

// The display of last resort: no GL context, nothing drawn, frames paced at the refresh rate so
// the kiosk's loop keeps its timing. It always opens.

#include <chrono>
#include <string_view>

#include <puppet/display/Display.hpp>

namespace puppet::display {

class NullDisplay final : public Display {
public:
    // paced: present() sleeps until the next refresh tick (off for tests).
    NullDisplay(Size size, Rotation rotation, double refreshHz = 60.0, bool paced = true);

    std::string_view name() const override { return "null"; }
    int width() const override { return logical_.width; }
    int height() const override { return logical_.height; }
    Rotation rotation() const override { return rotation_; }
    double refreshHz() const override { return refreshHz_; }
    Result<Frame> beginFrame() override;
    Status present() override;

private:
    Size physical_, logical_;
    Rotation rotation_;
    double refreshHz_;
    bool paced_;
    std::uint64_t frames_ = 0;
    std::chrono::steady_clock::time_point next_{};
};

}  // namespace puppet::display
