#pragma once

// A runtime motion clip: read-only data built offline from a BVH (or by our clip authoring
// tool) and shared by every character that plays it. The frame loop only samples it.

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include <puppet/base/Joints.hpp>

namespace puppet::motion {

// The points a clip keeps per frame: the 16 drawing joints (same order as puppet::Joint; root
// and hip are both the skeleton's hips) followed by the toes, which only orient the skeleton.
inline constexpr int kClipPoints = kJointCount + 2;
inline constexpr int kRightToe = kJointCount;
inline constexpr int kLeftToe = kJointCount + 1;

// What the clip builder found out about its source.
struct ClipInfo {
    std::string name;        // file stem or authored name
    std::string convention;  // "fair", "rokoko", "mixamo", "cmu-3dsmax", "cmu-motionbuilder",
                             // "cmu-daz", "cmu-asf", "makehuman", "biovision", "3dsmax-biped",
                             // "unreal", "topology", "mapping-file", "authored"
    char upAxis = 'Y';       // the source's up axis ('X', 'Y' or 'Z'); clips are always stored Y-up
    double unitScale = 1.0;  // metres per source unit
    double turnDegrees = 0;  // net yaw of the hips over the clip, degrees, CCW seen from above
    int sourceJoints = 0;    // ROOT + JOINT entries of the source (End Sites are not joints)
    std::array<std::string, kJointCount> mapping;  // drawing joint -> source joint name

    // Added with the clip builder (version 1 of the clip file).
    bool upNegative = false;    // the source's up is -upAxis
    std::string unitName;       // "m", "dm", "cm", "mm", "in", "cmu" (1/0.45 inch), "custom"
    double heightMetres = 0;    // the skeleton's standing height estimated from its bones
    double maxTurnDegrees = 0;  // the yaw of the hips furthest from the start (signed), degrees
    int sourceEndSites = 0;     // End Site entries of the source
    int sourceChannels = 0;     // values per frame of the source
    std::array<std::string, 2> toeMapping;  // right, left toe -> source joint name ("" if none)
};

// Normalized: metres, right-handed, +Y up; at frame 0 the hips are above the origin, the
// skeleton faces +Z (its chest normal, ground-projected) and the lowest foot touches y = 0.
struct Clip {
    ClipInfo info;
    double frameTime = 1.0 / 30.0;  // seconds per frame, kMinFrameTime..kMaxFrameTime
    std::uint32_t frameCount = 0;   // >= 1
    bool hasToes = false;           // false: the toe points equal the ankles
    std::vector<glm::vec3> points;  // frameCount x kClipPoints, row-major by frame
    // The last frame repeats the first (up to the hips' travel on the ground and a whole number
    // of turns), so Wrap::Repeat plays it seamlessly. Authored clips loop; captured ones rarely.
    bool loops = false;

    double duration() const { return frameTime * (frameCount > 0 ? frameCount - 1 : 0); }
    std::span<const glm::vec3> frame(std::uint32_t f) const {
        return std::span<const glm::vec3>(points).subspan(std::size_t{f} * kClipPoints,
                                                          kClipPoints);
    }
};

}  // namespace puppet::motion
