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
    // Not-a-number reaches no pixel on the GPU, silently: a broken pose or transform is said.
    const auto finite4 = [](const glm::vec4& v) {
        return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && std::isfinite(v.w);
    };
    if (!finite4(list.clearColor)) {
        return fail(Errc::InvalidArgument, "the clear colour is not finite");
    }
    for (std::size_t t = 0; t < list.transforms.size(); ++t) {
        const glm::mat4& m = list.transforms[t];
        if (!finite4(m[0]) || !finite4(m[1]) || !finite4(m[2]) || !finite4(m[3])) {
            return fail(Errc::InvalidArgument, "transform " + std::to_string(t) + " is not finite");
        }
    }
    for (std::size_t v = 0; v < list.vertices.size(); ++v) {
        const Vertex& p = list.vertices[v];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.u) ||
            !std::isfinite(p.v)) {
            return fail(Errc::InvalidArgument, "vertex " + std::to_string(v) + " is not finite");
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
        if (!std::isfinite(cmd.opacity) || !finite4(cmd.tint)) {
            return fail(Errc::InvalidArgument, at(c) + "opacity or tint is not finite");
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
