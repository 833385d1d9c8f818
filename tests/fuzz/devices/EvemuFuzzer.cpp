// evemu text of any content parses or fails with a reason; what parses runs through the
// protocol B state machine and the calibration without crashing.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include <puppet/drivers/FakeTouchDevice.hpp>
#include <puppet/drivers/MultiTouch.hpp>
#include <puppet/drivers/TouchCalibration.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace puppet::drivers;
    auto rec = parseEvemuRecording(std::string_view(reinterpret_cast<const char*>(data), size));
    if (!rec) {
        return 0;
    }
    MtStateMachine mt(rec->caps);
    auto transform = TouchTransform::make(rec->caps, TouchCalibration{});
    for (const auto& ev : rec->events) {
        if (mt.feed(ev, nullptr) && transform) {
            for (const auto& c : mt.changes()) {
                float x = 0, y = 0;
                transform->apply(c.x, c.y, x, y);
                if (!(x >= 0 && y >= 0 && x < 800 && y < 480)) {
                    __builtin_trap();
                }
            }
        }
    }
    return 0;
}
