// Any bytes into the BVH reader: an Error or a Bvh, never a crash, a hang or unbounded memory.
// What parses is also mapped, built into a clip, and written back (the text must read again).

#include <cstdint>
#include <cstdlib>
#include <string_view>
#include <vector>

#include <puppet/motion/Bvh.hpp>
#include <puppet/motion/ClipBuilder.hpp>
#include <puppet/motion/ClipFile.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace puppet::motion;
    BvhLimits limits;  // small enough that one input stays fast
    limits.maxBytes = 1 << 20;
    limits.maxJoints = 200;
    limits.maxFrames = 2000;
    limits.maxValues = 200000;
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    auto bvh = parseBvh(text, limits);
    if (!bvh) {
        if (bvh.error().message.empty()) {
            std::abort();
        }
        return 0;
    }
    std::vector<glm::dvec3> positions(bvh->nodes.size());
    std::vector<glm::dmat3> orientations(bvh->nodes.size());
    forwardKinematics(*bvh, bvh->frameCount - 1, positions, orientations);
    auto clip = buildClip(*bvh);
    if (clip) {
        const auto bytes = encodeClip(*clip);
        if (!decodeClip(bytes) && validate(*clip)) {
            std::abort();  // a valid clip must read back
        }
    }
    BvhLimits generous = limits;
    generous.maxBytes = 64 << 20;
    generous.maxValues = 64'000'000;
    if (!parseBvh(writeBvh(*bvh, 17), generous)) {
        std::abort();  // what the writer writes, the reader reads
    }
    return 0;
}
