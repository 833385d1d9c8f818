// Raw input_event records of any content (a misbehaving driver) through the state machine, with
// a resync query that answers garbage too.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include <puppet/drivers/FakeTouchDevice.hpp>
#include <puppet/drivers/MultiTouch.hpp>

namespace {
class GarbageQuery final : public puppet::drivers::MtStateQuery {
public:
    GarbageQuery(const std::uint8_t* d, std::size_t n) : d_(d), n_(n) {}
    bool query(puppet::drivers::MtSnapshot& out) override {
        if (n_ < 4) {
            return false;
        }
        out.currentSlot = static_cast<int>(d_[0]) - 2;
        for (std::size_t i = 0; i < out.slots.size(); ++i) {
            out.slots[i].trackingId = static_cast<int>(d_[(i + 1) % n_]) - 1;
            out.slots[i].x = d_[(i + 2) % n_] * 7;
            out.slots[i].y = d_[(i + 3) % n_] * 3;
        }
        return true;
    }

private:
    const std::uint8_t* d_;
    std::size_t n_;
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace puppet::drivers;
    TouchCaps caps = fakeTouchCaps();
    caps.slots = size > 0 ? 1 + data[0] % 12 : 1;
    caps.multitouch = size < 2 || (data[1] & 1) == 0;
    MtStateMachine mt(caps);
    GarbageQuery query(data, size);
    for (std::size_t off = 2; off + sizeof(input_event) <= size; off += sizeof(input_event)) {
        input_event ev;
        std::memcpy(&ev, data + off, sizeof ev);
        mt.feed(ev, (ev.code & 1) ? &query : nullptr);
        if (mt.activeContacts() > caps.slots) {
            __builtin_trap();
        }
    }
    mt.cancelAll(Instant{});
    if (mt.activeContacts() != 0) {
        __builtin_trap();
    }
    return 0;
}
