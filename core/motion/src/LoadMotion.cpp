#include <algorithm>
#include <cctype>

#include <puppet/motion/ClipBuilder.hpp>
#include <puppet/motion/ClipFile.hpp>

namespace puppet::motion {

Result<Clip> loadMotion(const std::filesystem::path& path, const MappingFile* mapping) {
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (ext == ".clip") {
        return loadClip(path);
    }
    if (ext != ".bvh") {
        return fail(Errc::Unsupported, "expected a .bvh or .clip file");
    }
    auto bvh = loadBvh(path);
    if (!bvh) {
        return tl::unexpected(bvh.error());
    }
    BuildOptions options;
    options.mapping = mapping;
    options.name = path.stem().string();
    return buildClip(*bvh, options);
}

}  // namespace puppet::motion
