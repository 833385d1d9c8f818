#pragma once

// The 16 joints of a drawn character (the predecessor's skeleton; spec section 1.1) and the
// vocabulary of sides that every stage shares.

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

namespace puppet {

// Order is fixed: it is the index used in files, draw lists and the CLI's JSON.
// `Left*` is the figure's own (anatomical) left: on the drawing's right for a front-facing figure.
enum class Joint : std::uint8_t {
    Root,
    Hip,
    Torso,
    Neck,
    RightShoulder,
    RightElbow,
    RightHand,
    LeftShoulder,
    LeftElbow,
    LeftHand,
    RightHip,
    RightKnee,
    RightFoot,
    LeftHip,
    LeftKnee,
    LeftFoot,
};

inline constexpr int kJointCount = 16;

inline constexpr std::array<std::string_view, kJointCount> kJointNames = {
    "root",      "hip",       "torso",     "neck",       "right_shoulder", "right_elbow",
    "right_hand", "left_shoulder", "left_elbow", "left_hand", "right_hip",     "right_knee",
    "right_foot", "left_hip",  "left_knee", "left_foot",
};

// Parent of each joint (-1 for the root). Bones are named by their distal joint.
inline constexpr std::array<std::int8_t, kJointCount> kJointParent = {
    -1, 0, 1, 2, 2, 4, 5, 2, 7, 8, 0, 10, 11, 0, 13, 14,
};

constexpr int index(Joint j) { return static_cast<int>(j); }
constexpr std::string_view name(Joint j) { return kJointNames[static_cast<std::size_t>(j)]; }
constexpr std::optional<Joint> parent(Joint j) {
    const int p = kJointParent[static_cast<std::size_t>(j)];
    return p < 0 ? std::nullopt : std::optional<Joint>(static_cast<Joint>(p));
}
std::optional<Joint> jointFromName(std::string_view name);

// The bones the pose drives (spec 3.5), by their distal joint: each needs a drawn length to
// show a direction. The others (root to hip, hip to shoulders and hips) only carry the trunk.
inline constexpr std::array<Joint, 10> kDrivenBones = {
    Joint::Torso,      Joint::Neck,     Joint::LeftElbow, Joint::LeftHand,  Joint::RightElbow,
    Joint::RightHand,  Joint::LeftKnee, Joint::LeftFoot,  Joint::RightKnee, Joint::RightFoot,
};

// A direction a silhouette segment, part region or foot faces on the page; also the two views.
enum class Dir : std::uint8_t { None, Left, Right };

constexpr Dir opposite(Dir d) {
    return d == Dir::Left ? Dir::Right : d == Dir::Right ? Dir::Left : Dir::None;
}
std::string_view name(Dir d);
std::optional<Dir> dirFromName(std::string_view name);

// The four limbs. For the skeleton, Left/Right are anatomical; for the character they are
// drawing sides (DL = drawing-left, DR = drawing-right; spec section 2.3).
enum class Limb : std::uint8_t { LeftArm, RightArm, LeftLeg, RightLeg };
inline constexpr int kLimbCount = 4;

}  // namespace puppet
