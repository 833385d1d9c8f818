// Any bytes into the .clip reader: an Error or a valid Clip, never a crash.

#include <array>
#include <cstdint>
#include <cstdlib>
#include <span>

#include <puppet/motion/ClipFile.hpp>
#include <puppet/motion/Sample.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace puppet::motion;
    auto clip = decodeClip(std::span<const std::uint8_t>(data, size));
    if (!clip) {
        return 0;
    }
    if (!validate(*clip)) {
        std::abort();  // decodeClip only returns valid clips
    }
    std::array<glm::dvec3, kClipPoints> pose{};
    sample(*clip, 0.37, Wrap::Repeat, pose);
    sample(*clip, 1e9, Wrap::Clamp, pose);
    return 0;
}
