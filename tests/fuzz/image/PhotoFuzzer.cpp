// Any bytes as a photo file: decoded to 8-bit BGR within the limits, or refused with a reason.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <puppet/image/Read.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace puppet;
    const std::vector<std::uint8_t> bytes(data, data + size);
    const auto img = image::decodeImage(bytes, "fuzz.jpg");
    if (img) {
        const auto pixels =
            static_cast<std::uint64_t>(img->cols) * static_cast<std::uint64_t>(img->rows);
        if (img->empty() || img->cols > image::kMaxInputSide || img->rows > image::kMaxInputSide ||
            pixels > image::kMaxInputPixels) {
            __builtin_trap();
        }
    } else if (img.error().message.empty()) {
        __builtin_trap();
    }
    return 0;
}
