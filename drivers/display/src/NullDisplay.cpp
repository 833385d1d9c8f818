#include <thread>

#include <puppet/display/NullDisplay.hpp>

namespace puppet::display {

NullDisplay::NullDisplay(Size size, Rotation rotation, double refreshHz, bool paced)
    : physical_(size),
      logical_(logicalSize(size, rotation)),
      rotation_(rotation),
      refreshHz_(refreshHz > 0 ? refreshHz : 60.0),
      paced_(paced) {}

Result<Frame> NullDisplay::beginFrame() {
    Frame f;
    f.width = logical_.width;
    f.height = logical_.height;
    f.framebufferWidth = physical_.width;
    f.framebufferHeight = physical_.height;
    f.clipTransform = clipTransform(rotation_);
    f.drawable = false;
    f.number = ++frames_;
    return f;
}

Status NullDisplay::present() {
    if (!paced_) {
        return {};
    }
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / refreshHz_));
    const auto now = std::chrono::steady_clock::now();
    if (next_.time_since_epoch().count() == 0 || now - next_ > 4 * period) {
        next_ = now;  // first frame, or we fell far behind: do not try to catch up
    }
    next_ += period;
    std::this_thread::sleep_until(next_);
    return {};
}

}  // namespace puppet::display
