#pragma once

// Synthetic skeletons, clips and figures for the retargeting tests (no data files needed).
// World: metres, +Y up; the skeleton faces +Z at yaw 0 (its left is +X).

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <puppet/base/Joints.hpp>
#include <puppet/motion/Clip.hpp>
#include <puppet/retarget/Figure.hpp>

namespace puppet::retarget::testing {

using PosePoints = std::array<glm::dvec3, motion::kClipPoints>;

inline constexpr std::size_t at(Joint j) {
    return static_cast<std::size_t>(j);
}
inline constexpr std::size_t at(Limb l) {
    return static_cast<std::size_t>(l);
}

// A T-pose with the hips 1 m above the origin, facing +Z.
inline PosePoints tPose() {
    PosePoints p{};
    p[at(Joint::Root)] = {0, 1.0, 0};
    p[at(Joint::Hip)] = {0, 1.0, 0};
    p[at(Joint::Torso)] = {0, 1.45, 0};
    p[at(Joint::Neck)] = {0, 1.6, 0};
    for (int side = 0; side < 2; ++side) {
        const double x = side == 0 ? 1.0 : -1.0;  // left is +X
        const Joint sh = side == 0 ? Joint::LeftShoulder : Joint::RightShoulder;
        const Joint el = side == 0 ? Joint::LeftElbow : Joint::RightElbow;
        const Joint ha = side == 0 ? Joint::LeftHand : Joint::RightHand;
        const Joint hi = side == 0 ? Joint::LeftHip : Joint::RightHip;
        const Joint kn = side == 0 ? Joint::LeftKnee : Joint::RightKnee;
        const Joint ft = side == 0 ? Joint::LeftFoot : Joint::RightFoot;
        p[at(sh)] = {0.18 * x, 1.5, 0};
        p[at(el)] = {0.48 * x, 1.5, 0};
        p[at(ha)] = {0.75 * x, 1.5, 0};
        p[at(hi)] = {0.1 * x, 0.95, 0};
        p[at(kn)] = {0.1 * x, 0.5, 0};
        p[at(ft)] = {0.1 * x, 0.08, 0};
        p[side == 0 ? motion::kLeftToe : motion::kRightToe] = {0.1 * x, 0.0, 0.15};
    }
    return p;
}

// Rotates every point by `yaw` (CCW seen from above) about the vertical through `pivot`.
inline PosePoints yawed(const PosePoints& pose, double yaw, const glm::dvec3& pivot) {
    PosePoints out = pose;
    const double c = std::cos(yaw), s = std::sin(yaw);
    for (auto& q : out) {
        const glm::dvec3 d = q - pivot;
        q = pivot + glm::dvec3(c * d.x + s * d.z, d.y, -s * d.x + c * d.z);
    }
    return out;
}

inline PosePoints translated(const PosePoints& pose, const glm::dvec3& t) {
    PosePoints out = pose;
    for (auto& q : out) {
        q += t;
    }
    return out;
}

// Reflection across the plane x = 0 with left/right names swapped: the mirror image of a motion.
inline PosePoints mirroredX(const PosePoints& pose) {
    PosePoints out{};
    const auto swapName = [](std::size_t i) -> std::size_t {
        if (i == motion::kLeftToe) {
            return motion::kRightToe;
        }
        if (i == motion::kRightToe) {
            return motion::kLeftToe;
        }
        static constexpr std::array<Joint, kJointCount> sw = {
            Joint::Root,         Joint::Hip,       Joint::Torso,     Joint::Neck,
            Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftHand,  Joint::RightShoulder,
            Joint::RightElbow,   Joint::RightHand, Joint::LeftHip,   Joint::LeftKnee,
            Joint::LeftFoot,     Joint::RightHip,  Joint::RightKnee, Joint::RightFoot};
        return at(sw[i]);
    };
    for (std::size_t i = 0; i < pose.size(); ++i) {
        const glm::dvec3 q = pose[i];
        out[swapName(i)] = {-q.x, q.y, q.z};
    }
    return out;
}

// Sets the 3-joint chain `a, b, c` from a start with two bone directions and lengths.
inline void setChain(PosePoints& p, Joint a, Joint b, Joint c, const glm::dvec3& d1, double l1,
                     const glm::dvec3& d2, double l2) {
    p[at(b)] = p[at(a)] + l1 * glm::normalize(d1);
    p[at(c)] = p[at(b)] + l2 * glm::normalize(d2);
}

inline motion::Clip clipFrom(const std::vector<PosePoints>& poses, double frameTime = 1.0 / 60) {
    motion::Clip clip;
    clip.info.name = "synthetic";
    clip.info.convention = "authored";
    clip.frameTime = frameTime;
    clip.frameCount = static_cast<std::uint32_t>(poses.size());
    clip.hasToes = true;
    for (const auto& pose : poses) {
        for (const auto& q : pose) {
            clip.points.emplace_back(static_cast<float>(q.x), static_cast<float>(q.y),
                                     static_cast<float>(q.z));
        }
    }
    return clip;
}

// A front-facing stick figure (C px, y up), symmetric: its drawing-left limbs are the right_*
// labels, as for a figure drawn facing the viewer.
inline std::array<glm::dvec2, kJointCount> figureRest() {
    std::array<glm::dvec2, kJointCount> r{};
    r[at(Joint::Root)] = {0, 0};
    r[at(Joint::Hip)] = {0, 0};
    r[at(Joint::Torso)] = {0, 120};
    r[at(Joint::Neck)] = {0, 220};
    r[at(Joint::RightShoulder)] = {-50, 180};
    r[at(Joint::RightElbow)] = {-110, 170};
    r[at(Joint::RightHand)] = {-170, 160};
    r[at(Joint::LeftShoulder)] = {50, 180};
    r[at(Joint::LeftElbow)] = {110, 170};
    r[at(Joint::LeftHand)] = {170, 160};
    r[at(Joint::RightHip)] = {-30, -5};
    r[at(Joint::RightKnee)] = {-35, -90};
    r[at(Joint::RightFoot)] = {-40, -180};
    r[at(Joint::LeftHip)] = {30, -5};
    r[at(Joint::LeftKnee)] = {35, -90};
    r[at(Joint::LeftFoot)] = {40, -180};
    return r;
}

inline std::array<std::array<Joint, 3>, kLimbCount> frontLimbs() {
    return {{{Joint::RightShoulder, Joint::RightElbow, Joint::RightHand},
             {Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftHand},
             {Joint::RightHip, Joint::RightKnee, Joint::RightFoot},
             {Joint::LeftHip, Joint::LeftKnee, Joint::LeftFoot}}};
}

// Both views identical (a drawing without orientation cues); `feet` lists the mesh variants.
inline Figure testFigure(std::span<const FeetKey> feet = {}) {
    static const FeetKey kSingle[1] = {FeetKey{}};
    ViewSpec v;
    v.rest = figureRest();
    v.limbs = frontLimbs();
    v.variants = feet.empty() ? std::span<const FeetKey>(kSingle) : feet;
    const double leg = 0.5 * (2 * (std::hypot(5.0, 85.0) + std::hypot(5.0, 90.0)));
    auto f = makeFigure(v, v, 420.0, leg, 200.0);
    return *f;
}

// Deterministic pseudo-random numbers (splitmix64), the same on every platform.
class Random {
public:
    explicit Random(std::uint64_t seed) : state_(seed) {}
    double uniform() {  // [0, 1)
        std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        z ^= z >> 31;
        return static_cast<double>(z >> 11) * 0x1.0p-53;
    }
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

private:
    std::uint64_t state_;
};

}  // namespace puppet::retarget::testing
