#include "Rig.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include <glm/geometric.hpp>

namespace puppet::clips {

namespace {

using motion::Channel;

constexpr double kRadians = std::numbers::pi / 180.0;

// Node order is the BVH file order (depth first), so the parser reads back the same indices.
enum Node : int {
    kHips,
    kSpine,
    kSpine1,
    kSpine2,
    kNeck,
    kHead,
    kHeadEnd,
    kLShoulder,
    kLArm,
    kLForeArm,
    kLHand,
    kLHandEnd,
    kRShoulder,
    kRArm,
    kRForeArm,
    kRHand,
    kRHandEnd,
    kLUpLeg,
    kLLeg,
    kLFoot,
    kLToe,
    kLToeEnd,
    kRUpLeg,
    kRLeg,
    kRFoot,
    kRToe,
    kRToeEnd,
    kNodeCount,
};

struct NodeSpec {
    const char* name;
    int parent;
    glm::dvec3 offset;  // metres, in the parent's frame, arms hanging, feet forward
};

// Lengths: Drillis and Contini's fractions of a 1.61 m figure (thigh 0.245 H, shank 0.246 H,
// upper arm 0.186 H, forearm 0.146 H, hand 0.108 H, shoulder width 0.23 H).
constexpr std::array<NodeSpec, kNodeCount> kNodes = {{
    {"Hips", -1, {0, 0, 0}},
    {"Spine", kHips, {0, 0.08, 0}},
    {"Spine1", kSpine, {0, 0.13, 0}},
    {"Spine2", kSpine1, {0, 0.13, 0}},
    {"Neck", kSpine2, {0, 0.10, 0}},
    {"Head", kNeck, {0, 0.10, 0.01}},
    {"", kHead, {0, 0.15, 0}},
    {"LeftShoulder", kSpine2, {0.03, 0.07, 0}},
    {"LeftArm", kLShoulder, {0.15, -0.01, 0}},
    {"LeftForeArm", kLArm, {0, -0.29, 0}},
    {"LeftHand", kLForeArm, {0, -0.24, 0}},
    {"", kLHand, {0, -0.17, 0}},
    {"RightShoulder", kSpine2, {-0.03, 0.07, 0}},
    {"RightArm", kRShoulder, {-0.15, -0.01, 0}},
    {"RightForeArm", kRArm, {0, -0.29, 0}},
    {"RightHand", kRForeArm, {0, -0.24, 0}},
    {"", kRHand, {0, -0.17, 0}},
    {"LeftUpLeg", kHips, {0.09, -0.07, 0}},
    {"LeftLeg", kLUpLeg, {0, -0.40, 0}},
    {"LeftFoot", kLLeg, {0, -0.40, 0}},
    {"LeftToeBase", kLFoot, {0, -0.045, 0.12}},
    {"", kLToe, {0, 0, 0.06}},
    {"RightUpLeg", kHips, {-0.09, -0.07, 0}},
    {"RightLeg", kRUpLeg, {0, -0.40, 0}},
    {"RightFoot", kRLeg, {0, -0.40, 0}},
    {"RightToeBase", kRFoot, {0, -0.045, 0.12}},
    {"", kRToe, {0, 0, 0.06}},
}};

// Sole below the ankle, and the heel, in the foot's frame.
constexpr glm::dvec3 kHeel{0, -0.05, -0.04};
constexpr double kSoleBelowAnkle = 0.05;

glm::dmat3 rx(double deg) {
    return motion::axisRotation(0, deg);
}
glm::dmat3 ry(double deg) {
    return motion::axisRotation(1, deg);
}
glm::dmat3 rz(double deg) {
    return motion::axisRotation(2, deg);
}

// The smallest rotation taking unit vector a to unit vector b.
glm::dmat3 swing(const glm::dvec3& a, const glm::dvec3& b) {
    const glm::dvec3 axis = glm::cross(a, b);
    const double s = glm::length(axis);
    const double c = glm::dot(a, b);
    if (s < 1e-12) {
        if (c > 0) {
            return glm::dmat3(1.0);
        }
        // Half turn about any axis perpendicular to a.
        glm::dvec3 p = std::abs(a.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
        p = glm::normalize(p - glm::dot(p, a) * a);
        return 2.0 * glm::outerProduct(p, p) - glm::dmat3(1.0);
    }
    const glm::dvec3 k = axis / s;
    const glm::dmat3 kx(0, k.z, -k.y, -k.z, 0, k.x, k.y, -k.x, 0);  // cross-product matrix
    return glm::dmat3(1.0) + s * kx + (1 - c) * (kx * kx);
}

// Euler angles (degrees) of R = Rz(z) Rx(x) Ry(y), the channel order the rig writes.
glm::dvec3 eulerZxy(const glm::dmat3& m) {
    // glm is column-major: m[c][r].
    const double sx = std::clamp(m[1][2], -1.0, 1.0);
    const double x = std::asin(sx);
    double z = 0;
    double y = 0;
    if (std::abs(sx) < 1 - 1e-9) {
        z = std::atan2(-m[1][0], m[1][1]);
        y = std::atan2(-m[0][2], m[2][2]);
    } else {  // gimbal lock: fold the whole turn into z
        z = std::atan2(m[0][1], m[0][0]);
    }
    return glm::dvec3(z, x, y) / kRadians;
}

double nearest(double angle, double previous) {
    return angle + 360.0 * std::round((previous - angle) / 360.0);
}

// Direction a limb bone points after bending `degrees` from `along` toward `toward`.
glm::dvec3 bendToward(const glm::dvec3& along, const glm::dvec3& toward, const glm::dvec3& fallback,
                      double degrees) {
    glm::dvec3 w = toward - glm::dot(toward, along) * along;
    if (glm::length(w) < 1e-6) {
        w = fallback - glm::dot(fallback, along) * along;
    }
    w = glm::normalize(w);
    const double a = degrees * kRadians;
    return std::cos(a) * along + std::sin(a) * w;
}

}  // namespace

Rig::Rig() {
    for (int i = 0; i < kNodeCount; ++i) {
        const NodeSpec& spec = kNodes[static_cast<std::size_t>(i)];
        motion::BvhNode node;
        node.parent = spec.parent;
        node.offset = spec.offset;
        node.endSite = spec.name[0] == '\0';
        node.name = node.endSite
                        ? kNodes[static_cast<std::size_t>(spec.parent)].name + std::string("_End")
                        : spec.name;
        if (!node.endSite) {
            node.firstChannel = skeleton_.channelCount;
            if (i == kHips) {
                node.channels = {Channel::Xposition, Channel::Yposition, Channel::Zposition,
                                 Channel::Zrotation, Channel::Xrotation, Channel::Yrotation};
                node.channelCount = 6;
                node.positionReplacesOffset = true;
            } else {
                node.channels = {Channel::Zrotation, Channel::Xrotation, Channel::Yrotation};
                node.channelCount = 3;
            }
            skeleton_.channelCount += node.channelCount;
        }
        skeleton_.nodes.push_back(std::move(node));
    }
}

double Rig::height() {
    double h = kSoleBelowAnkle;
    for (int i : {kLLeg, kLFoot}) {
        h += -kNodes[static_cast<std::size_t>(i)].offset.y;
    }
    h += -kNodes[kLUpLeg].offset.y;
    for (int i : {kSpine, kSpine1, kSpine2, kNeck, kHead, kHeadEnd}) {
        h += kNodes[static_cast<std::size_t>(i)].offset.y;
    }
    return h;
}

Rig::Solved Rig::solve(const Pose& pose) const {
    Solved s;
    auto& R = s.rotation;
    auto& P = s.position;
    const glm::dvec3 up(0, 1, 0);
    const glm::dvec3 forward(0, 0, 1);
    const glm::dvec3 down(0, -1, 0);

    R[kHips] = ry(pose.yaw) * rz(pose.roll) * rx(pose.pitch);
    const glm::dmat3 spineStep =
        ry(pose.spineTwist / 3) * rz(-pose.spineSide / 3) * rx(pose.spineBend / 3);
    R[kSpine] = R[kHips] * spineStep;
    R[kSpine1] = R[kSpine] * spineStep;
    R[kSpine2] = R[kSpine1] * spineStep;
    const glm::dmat3 neckStep =
        ry(pose.neckTurn / 2) * rz(-pose.neckTilt / 2) * rx(pose.neckNod / 2);
    R[kNeck] = R[kSpine2] * neckStep;
    R[kHead] = R[kNeck] * neckStep;
    R[kHeadEnd] = R[kHead];

    const glm::dmat3& chest = R[kSpine2];
    auto arm = [&](const ArmPose& a, double side, std::size_t clavicle) {
        const std::size_t upper = clavicle + 1;
        const std::size_t fore = clavicle + 2;
        const std::size_t hand = clavicle + 3;
        R[clavicle] = chest * rz(side * a.shrug);
        // The upper arm in the chest's frame: raised sideways, swung forward, and turned about
        // its own axis (external rotation, 90 degrees at bendUp = 1), which turns the side it
        // bends toward (the biceps, in front of a hanging arm) from the front to the outside.
        R[upper] = chest * rz(side * a.abduct) * rx(-a.flex) * ry(side * 90 * a.bendUp);
        // In the arm's own frame the elbow and the wrist bend toward the biceps and inward.
        const glm::dvec3 biceps = glm::normalize(forward + glm::dvec3(-side, 0, 0) * a.bendIn);
        const glm::dvec3 foreLocal = bendToward(down, biceps, forward, std::max(0.0, a.elbow));
        R[fore] = R[upper] * swing(down, foreLocal);
        const glm::dvec3 handLocal = bendToward(down, biceps, forward, a.wrist);
        R[hand] = R[fore] * swing(down, handLocal);
        R[hand + 1] = R[hand];
    };
    arm(pose.leftArm, 1, kLShoulder);
    arm(pose.rightArm, -1, kRShoulder);

    auto leg = [&](const LegPose& l, double side, std::size_t thigh) {
        R[thigh] = R[kHips] * rz(side * l.abduct) * rx(-l.flex);
        R[thigh + 1] = R[thigh] * rx(std::max(0.0, l.knee));
        R[thigh + 2] = R[thigh + 1] * rx(-l.ankle);
        R[thigh + 3] = R[thigh + 2];
        R[thigh + 4] = R[thigh + 2];
    };
    leg(pose.leftLeg, 1, kLUpLeg);
    leg(pose.rightLeg, -1, kRUpLeg);

    // Positions with the hips at height 0, then lifted so the lowest contact is at `air`.
    P[kHips] = glm::dvec3(pose.x, 0, pose.z);
    for (int i = 1; i < kNodeCount; ++i) {
        const NodeSpec& n = kNodes[static_cast<std::size_t>(i)];
        P[static_cast<std::size_t>(i)] = P[static_cast<std::size_t>(n.parent)] +
                                         R[static_cast<std::size_t>(n.parent)] * n.offset;
    }
    double lowest = 1e9;
    for (int foot : {kLFoot, kRFoot}) {
        lowest = std::min(
            {lowest,
             (P[static_cast<std::size_t>(foot)] + R[static_cast<std::size_t>(foot)] * kHeel).y,
             P[static_cast<std::size_t>(foot + 1)].y, P[static_cast<std::size_t>(foot + 2)].y});
    }
    if (pose.handsOnGround) {
        lowest = std::min({lowest, P[kLHandEnd].y, P[kRHandEnd].y, P[kLHand].y, P[kRHand].y});
    }
    const double lift = pose.air - lowest;
    for (auto& p : P) {
        p.y += lift;
    }
    return s;
}

void Rig::positions(const Pose& pose, std::span<glm::dvec3> out) const {
    const Solved s = solve(pose);
    std::copy_n(s.position.begin(), std::min<std::size_t>(out.size(), kNodeCount), out.begin());
}

void Rig::channels(const Pose& pose, std::span<const double> previous,
                   std::span<double> out) const {
    const Solved s = solve(pose);
    for (int i = 0; i < kNodeCount; ++i) {
        const motion::BvhNode& node = skeleton_.nodes[static_cast<std::size_t>(i)];
        if (node.endSite) {
            continue;
        }
        const glm::dmat3 local =
            node.parent < 0 ? s.rotation[static_cast<std::size_t>(i)]
                            : glm::transpose(s.rotation[static_cast<std::size_t>(node.parent)]) *
                                  s.rotation[static_cast<std::size_t>(i)];
        const glm::dvec3 zxy = eulerZxy(local);
        std::size_t k = node.firstChannel;
        if (i == kHips) {
            for (int a = 0; a < 3; ++a) {
                out[k++] = s.position[kHips][a];
            }
        }
        for (int a = 0; a < 3; ++a, ++k) {
            out[k] = previous.size() == out.size() ? nearest(zxy[a], previous[k]) : zxy[a];
        }
    }
}

}  // namespace puppet::clips
