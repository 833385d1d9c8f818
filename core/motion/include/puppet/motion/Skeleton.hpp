#pragma once

// Mapping a BVH skeleton onto the clip's points: the 16 drawing joints (puppet::Joint order)
// and the two toes. Rows of spec section 3.5: root and hip are both the skeleton's hips (the
// joint the legs hang from), torso the top of the spine (where neck and arms attach), neck the
// first neck joint, shoulder the upper-arm joint (not the clavicle), elbow the forearm joint,
// hand the wrist, hip the thigh joint, knee the shin joint, foot the ankle; toes when present.
//
// By name for the common conventions, else by topology (chains from the root, sides by
// geometry). A mapping file (format in core/motion/MAPPING.md) overrides either.

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

#include <puppet/base/Result.hpp>
#include <puppet/motion/Bvh.hpp>
#include <puppet/motion/Clip.hpp>

namespace puppet::motion {

// Clip point names: the 16 drawing joint names, then "right_toe", "left_toe".
std::string_view clipPointName(int point);

struct SkeletonMap {
    std::array<int, kClipPoints> nodes{};  // index into Bvh::nodes; a toe is -1 when absent
    std::string convention;                // see ClipInfo::convention
};

// A user's mapping file: any subset of the clip points by BVH joint name, plus optional
// up axis and unit scale. Points it leaves out are found automatically.
struct MappingFile {
    std::array<std::string, kClipPoints> names;  // empty: automatic; "none" for a toe: no toe
    char upAxis = 0;                             // 'X', 'Y' or 'Z'; 0: detect
    bool upNegative = false;                     // "-z" and the like
    double unitScale = 0;                        // metres per source unit; 0: detect
    std::string source;                          // where it came from (for messages)
};

Result<MappingFile> parseMappingFile(std::string_view text);
Result<MappingFile> loadMappingFile(const std::filesystem::path& path);

// World positions of some frames (source units and axes), for analysis.
struct PoseSamples {
    std::vector<std::uint32_t> frames;  // frame indices, frame 0 first
    std::size_t nodeCount = 0;
    std::vector<glm::dvec3> positions;  // frames.size() x nodeCount
    std::span<const glm::dvec3> at(std::size_t sample) const {
        return std::span<const glm::dvec3>(positions).subspan(sample * nodeCount, nodeCount);
    }
};
PoseSamples samplePoses(const Bvh& bvh, std::uint32_t maxSamples = 96);

// The conventions mapByName knows, most specific first.
std::span<const std::string_view> knownConventions();

// By joint names; fails when no known convention names all 16 joints.
Result<SkeletonMap> mapByName(const Bvh& bvh);
// By the shape of the hierarchy and the motion; fails with the reason when the skeleton does
// not have five limb ends (head, two hands, two feet) or its sides cannot be told apart.
Result<SkeletonMap> mapByTopology(const Bvh& bvh, const PoseSamples& poses);
// The mapping file's names first, then by name, then by topology.
Result<SkeletonMap> mapSkeleton(const Bvh& bvh, const MappingFile* file = nullptr);

// Checks a mapping: every joint set and distinct (root = hip), each limb a chain of
// descendants (shoulder > elbow > hand, hip > knee > foot), left and right different.
Status validate(const Bvh& bvh, const SkeletonMap& map);

}  // namespace puppet::motion
