#pragma once

// BVH (Biovision Hierarchy) motion capture files: the reader, a writer, and forward kinematics.
// Offline code (tools and the clip builder); the frame loop only samples built clips.
//
// What the reader accepts: any rotation order per joint, 0 to 6 channels on any joint (each
// channel at most once), End Site present or absent, any number of frames from 1, LF or CRLF,
// tabs or spaces, numbers in fixed or scientific notation. Everything is checked against
// BvhLimits before memory is reserved, and every error names the line and what was expected.

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include <puppet/base/Result.hpp>

namespace puppet::motion {

enum class Channel : std::uint8_t {
    Xposition,
    Yposition,
    Zposition,
    Xrotation,
    Yrotation,
    Zrotation
};

std::string_view name(Channel c);
constexpr bool isRotation(Channel c) {
    return c >= Channel::Xrotation;
}
// 0, 1, 2 for X, Y, Z.
constexpr int axisOf(Channel c) {
    return static_cast<int>(c) % 3;
}

// A ROOT, JOINT or End Site entry of the hierarchy.
struct BvhNode {
    std::string name;  // End Sites are named after their parent joint plus "_End"
    int parent = -1;   // index into Bvh::nodes; -1 only for the root
    bool endSite = false;
    glm::dvec3 offset{0.0};  // source units, in the parent's frame
    std::uint8_t channelCount = 0;
    std::array<Channel, 6> channels{};  // in file order; rotations compose in this order
    std::uint32_t firstChannel = 0;     // column of channels[0] within a frame
    // Position channels give the whole local translation (true) or are added to the offset
    // (false). The root's always replace its offset (the BVH convention). For other joints the
    // reader decides from frame 0: values near the offset replace it, values near zero add to it.
    bool positionReplacesOffset = false;
    std::uint32_t line = 0;  // 1-based line of its ROOT / JOINT / End Site keyword
};

// The frame times accepted (seconds): 10 kHz capture to a slide show. Beyond them a walking
// clip's loops would carry the root past any float (a tiny time) or freeze the pose (a huge one).
inline constexpr double kMinFrameTime = 1e-4;
inline constexpr double kMaxFrameTime = 10.0;

struct Bvh {
    std::vector<BvhNode> nodes;      // file order: parents before children; nodes[0] is the ROOT
    std::uint32_t channelCount = 0;  // values per frame
    std::uint32_t frameCount = 0;    // >= 1
    double frameTime = 0;            // seconds, kMinFrameTime..kMaxFrameTime
    std::vector<double> motion;      // frameCount x channelCount: source units and degrees

    int jointCount() const;    // ROOT + JOINT entries
    int endSiteCount() const;  // End Site entries
    // Index of the joint (not End Site) with exactly this name, or -1.
    int find(std::string_view jointName) const;
    std::span<const double> frame(std::uint32_t f) const {
        return std::span<const double>(motion).subspan(std::size_t{f} * channelCount, channelCount);
    }
};

// Safety limits; the defaults hold every real file we know by a wide margin.
struct BvhLimits {
    std::uint64_t maxBytes = 128ull << 20;  // file size
    std::uint32_t maxJoints = 2048;         // ROOT + JOINT entries (End Sites likewise)
    std::uint32_t maxDepth = 256;           // nesting of joints
    std::uint32_t maxFrames = 216'000;      // 30 minutes at 120 fps (the data's longest: 3602)
    std::uint32_t maxChannels = 6 * 2048;   // values per frame
    std::uint64_t maxValues = 32'000'000;   // frames x channels (8 bytes each in memory)
};

// Parses a whole BVH text. Errors are Errc::ParseError ("line N: expected ..., got ...") or
// Errc::TooLarge (a limit, with its line).
Result<Bvh> parseBvh(std::string_view text, const BvhLimits& limits = {});
Result<Bvh> loadBvh(const std::filesystem::path& path, const BvhLimits& limits = {});

// BVH text that parseBvh reads back to the same hierarchy and motion (values printed with
// `precision` significant digits).
std::string writeBvh(const Bvh& bvh, int precision = 7);
Status saveBvh(const Bvh& bvh, const std::filesystem::path& path);

// Forward kinematics of one frame. Writes the world position (source units and axes) and world
// orientation of every node, End Sites included: both spans hold nodes.size() elements.
// Rotations compose in channel order: "Zrotation Xrotation Yrotation" is Rz * Rx * Ry applied
// to column vectors, so the last listed is applied first. No allocation.
void forwardKinematics(const Bvh& bvh, std::uint32_t frame, std::span<glm::dvec3> positions,
                       std::span<glm::dmat3> orientations);
// The same with every channel at zero (the offsets' pose, which is not always a standing pose).
void restPose(const Bvh& bvh, std::span<glm::dvec3> positions);

// The rotation of an Euler channel, angle in degrees.
glm::dmat3 axisRotation(int axis, double degrees);

}  // namespace puppet::motion
