#include <atomic>
#include <cmath>
#include <string>

#include <puppet/scene/DrawList.hpp>

namespace puppet::scene {

std::uint64_t newTextureKeys(std::uint32_t count) {
    static std::atomic<std::uint64_t> next{1};
    return next.fetch_add(count == 0 ? 1 : count, std::memory_order_relaxed);
}

namespace {

std::string at(std::size_t command) {
    return "draw command " + std::to_string(command) + ": ";
}

}  // namespace

Status validate(const DrawList& list) {
    constexpr int kMaxSide = 16384;
    for (std::size_t t = 0; t < list.textures.size(); ++t) {
        const TextureRef& tex = list.textures[t];
        const std::string where = "texture " + std::to_string(t) + ": ";
        if (tex.key == 0) {
            return fail(Errc::InvalidArgument, where + "key is 0 (take keys from newTextureKeys)");
        }
        if (tex.pixels == nullptr) {
            return fail(Errc::InvalidArgument, where + "no pixels");
        }
        if (tex.width <= 0 || tex.height <= 0 || tex.width > kMaxSide || tex.height > kMaxSide) {
            return fail(Errc::InvalidArgument, where + "size " + std::to_string(tex.width) + "x" +
                                                   std::to_string(tex.height) +
                                                   " outside 1..16384");
        }
        if (tex.stride < 4 * tex.width) {
            return fail(Errc::InvalidArgument, where + "stride " + std::to_string(tex.stride) +
                                                   " < 4 * width " + std::to_string(tex.width));
        }
    }
    const std::size_t vertexCount = list.vertices.size();
    for (std::size_t c = 0; c < list.commands.size(); ++c) {
        const DrawCmd& cmd = list.commands[c];
        if (cmd.texture >= list.textures.size()) {
            return fail(Errc::InvalidArgument, at(c) + "texture " + std::to_string(cmd.texture) +
                                                   " of " + std::to_string(list.textures.size()));
        }
        if (cmd.transform >= list.transforms.size()) {
            return fail(Errc::InvalidArgument, at(c) + "transform " +
                                                   std::to_string(cmd.transform) + " of " +
                                                   std::to_string(list.transforms.size()));
        }
        if (cmd.indexCount % 3 != 0) {
            return fail(Errc::InvalidArgument, at(c) + "index count " +
                                                   std::to_string(cmd.indexCount) +
                                                   " is not a multiple of 3");
        }
        const std::uint64_t end = std::uint64_t{cmd.firstIndex} + cmd.indexCount;
        if (end > list.indices.size()) {
            return fail(Errc::InvalidArgument, at(c) + "indices " + std::to_string(cmd.firstIndex) +
                                                   ".." + std::to_string(end) + " beyond " +
                                                   std::to_string(list.indices.size()));
        }
        if (!std::isfinite(cmd.opacity)) {
            return fail(Errc::InvalidArgument, at(c) + "opacity is not finite");
        }
        for (std::uint64_t i = cmd.firstIndex; i < end; ++i) {
            if (list.indices[i] >= vertexCount) {
                return fail(Errc::InvalidArgument, at(c) + "index " + std::to_string(i) +
                                                       " names vertex " +
                                                       std::to_string(list.indices[i]) + " of " +
                                                       std::to_string(vertexCount));
            }
        }
    }
    return {};
}

}  // namespace puppet::scene
