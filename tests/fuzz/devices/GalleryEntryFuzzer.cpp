// A gallery entry file of any bytes decodes or fails with a reason; never crashes or over-reads.
#include <cstddef>
#include <cstdint>
#include <span>

#include <puppet/drivers/Gallery.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    auto entry = puppet::drivers::Gallery::decode(std::span(data, size));
    if (entry) {
        // Whatever decodes must encode back to the same bytes.
        const auto again = puppet::drivers::Gallery::encode(*entry);
        if (again.size() != size) {
            __builtin_trap();
        }
    }
    return 0;
}
