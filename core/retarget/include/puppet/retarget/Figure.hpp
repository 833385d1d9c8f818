#pragma once

// The drawn skeleton that the retargeter poses (spec 2.1-2.3, 3.2, 3.5): per view, the rest
// keypoints and drawing-side limb chains of the rig and the foot orientations of its mesh
// variants, plus the figure facts the character plane needs. Built once per rig (core/scene
// builds it from a rig::Rig), then shared read-only by every character showing that drawing.

#include <array>
#include <span>

#include <glm/vec2.hpp>

#include <puppet/base/Joints.hpp>
#include <puppet/base/Result.hpp>

namespace puppet::retarget {

inline constexpr int kMaxVariants = 4;  // 2^(#oriented feet), spec 2.5

// Foot orientations of one mesh variant: drawing-left and drawing-right foot (None: no variant
// for that foot, spec 2.1).
struct FeetKey {
    Dir dl = Dir::None;
    Dir dr = Dir::None;
};

// Input of makeFigure(): one view as the rig holds it.
struct ViewSpec {
    std::array<glm::dvec2, kJointCount> rest{};  // rest keypoints, C coordinates (px, y up)
    // Joints of each drawing-side limb, indexed by Limb (LeftArm = drawing-left arm):
    // {shoulder, elbow, hand} or {hip, knee, foot} (spec 2.3).
    std::array<std::array<Joint, 3>, kLimbCount> limbs{};
    std::span<const FeetKey> variants;  // 1..kMaxVariants
};

struct FigureView {
    std::array<glm::dvec2, kJointCount> rest{};
    std::array<std::array<Joint, 3>, kLimbCount> limbs{};
    std::array<FeetKey, kMaxVariants> variants{};
    int variantCount = 1;
    bool footOriented[2] = {false, false};  // drawing-left, drawing-right foot has variants
    // Derived from rest: length of the bone ending at each joint (0 for the root), px, and the
    // rest angle of the torso->neck bone, rad.
    std::array<double, kJointCount> boneLength{};
    double neckRestAngle = 0;
};

struct Figure {
    std::array<FigureView, 2> views;  // [0] Left view, [1] Right view
    double heightPx = 0;              // figure mask height
    double legLengthPx = 0;           // mean hip-knee-foot length over both legs (spec 3.2)
    double groundPx = 0;  // -min y of the figure's meshes in C: root height above the feet

    const FigureView& view(Dir side) const { return views[side == Dir::Right ? 1 : 0]; }
};

// Validates a figure (finite keypoints, limb chains that are the 4 limbs of the 16-joint
// skeleton, drawn bones of non-zero length, 1-4 variants, positive sizes) and derives its
// bone lengths. The error message names what is wrong.
Result<Figure> makeFigure(const ViewSpec& left, const ViewSpec& right, double heightPx,
                          double legLengthPx, double groundPx);

}  // namespace puppet::retarget
