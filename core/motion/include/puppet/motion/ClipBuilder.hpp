#pragma once

// Offline: BVH -> runtime Clip (ozz-style builder). The clip holds the world positions of the
// 16 drawing joints and the toes per frame, normalized as Clip.hpp says (metres, +Y up, frame 0
// hips above the origin facing +Z, lowest foot point on y = 0), with the source's frame time.

#include <filesystem>
#include <string>

#include <puppet/base/Result.hpp>
#include <puppet/motion/Bvh.hpp>
#include <puppet/motion/Clip.hpp>
#include <puppet/motion/Skeleton.hpp>

namespace puppet::motion {

struct BuildOptions {
    const MappingFile* mapping = nullptr;  // overrides the automatic mapping, up axis and units
    std::string name;                      // ClipInfo::name
};

Result<Clip> buildClip(const Bvh& bvh, const BuildOptions& options = {});

// A motion file as a clip, by its extension in any case: a .clip is read (loadClip); a .bvh is
// parsed and built, named after the file's stem, with `mapping` as in BuildOptions (a .clip
// ignores it). Errors: Unsupported for any other extension, else those of the readers.
Result<Clip> loadMotion(const std::filesystem::path& path, const MappingFile* mapping = nullptr);

// Metres per unit for a skeleton of the given estimated height in source units, preferring the
// convention's usual unit when it gives a plausible human. Sets `unitName`.
double detectUnitScale(double heightInUnits, const std::string& convention, std::string& unitName);

// Net and furthest yaw of the hips (degrees, CCW seen from above) over a clip's frames.
struct Turn {
    double net = 0;
    double furthest = 0;
};
Turn measureTurn(const Clip& clip);

}  // namespace puppet::motion
