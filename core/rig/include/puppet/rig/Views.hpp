#pragma once

// The first stage of the rig build (spec 2.2): a left or right view of the drawing, made by
// mirroring silhouette segments with their subtrees and then the remaining part regions. The rig
// builder uses it; tests and rig-show use it to look at the views before meshing.

#include <array>
#include <vector>

#include <glm/vec2.hpp>
#include <opencv2/core.hpp>

#include <puppet/annotation/Annotation.hpp>
#include <puppet/base/Joints.hpp>
#include <puppet/base/Result.hpp>

namespace puppet::rig {

// Every image covers `area` (drawing px; it may extend past the page when a mirrored segment
// does). Index vectors follow the annotation's segments and parts.
struct ViewImage {
    Dir side = Dir::Left;
    cv::Rect area;
    cv::Mat4b rgba;                   // BGRA; alpha = mask
    cv::Mat1b mask;                   // the view's figure mask
    cv::Mat1s segment;                // deepest segment (index into segments) per pixel, -1 none
    std::vector<cv::Mat1b> partMask;  // per part, area-sized; empty for mask-less groups
    std::array<glm::dvec2, kJointCount> joints{};   // drawing px
    std::array<bool, kJointCount> jointMirrored{};  // mirrored an odd number of times
    std::vector<Dir> segmentDir, partDir;           // effective directions (spec 2.2)
    std::vector<bool> segmentMirrored, partMirrored;

    cv::Point toLocal(cv::Point drawingPx) const { return drawingPx - area.tl(); }
};

// Mirrors the annotation into the view facing `side` (Dir::Left or Dir::Right). Axes are rounded
// to the half pixel so that mirroring maps pixel centres onto pixel centres (an exact
// involution). Mirrored static parts leave an inpainted footprint (Telea, radius
// `inpaintRadius`). A segment whose mirror would take it farther off the drawing than the
// drawing's own size (a mirror_axis_x far from it) is an error, not a view that grows without
// bound.
Result<ViewImage> buildView(const annotation::Annotation& a, Dir side, int inpaintRadius = 5);

// True when no segment or part faces left or right: both views are the drawing itself.
bool hasOrientationCues(const annotation::Annotation& a);

}  // namespace puppet::rig
