#pragma once

// Shared by the rig build's translation units (not installed).

#include <array>
#include <map>
#include <span>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <opencv2/core.hpp>

#include <puppet/annotation/Annotation.hpp>
#include <puppet/base/Joints.hpp>
#include <puppet/base/Result.hpp>
#include <puppet/rig/Views.hpp>

namespace puppet::rig::detail {

// The annotation's trees as indices (into Annotation::segments / ::parts).
struct Hierarchy {
    std::map<int, int> segIndex, partIndex;  // id -> index
    std::vector<int> segParent;              // index, -1 for the figure
    std::vector<std::vector<int>> segChildren;
    std::vector<int> segDepth;
    std::vector<int> segOrder;        // shallow first
    std::vector<int> partParentPart;  // index, -1 when the parent is a segment or the root
    std::vector<int> partParentSeg;   // index when parent_kind is Segment, else -1
    std::vector<int> partOwnerSeg;    // nearest segment ancestor (index), -1 for the root
    std::vector<std::vector<int>> partChildren;
    std::vector<int> partDepth;
    std::vector<int> partOrder;   // parents first
    std::vector<bool> partMoves;  // translate != None here or on an ancestor part
    std::vector<bool> partHob;    // hideOnBack here or on an ancestor part

    bool segInSubtree(int seg, int root) const;      // seg == root or below it
    bool partInSubtree(int part, int root) const;    // part == root or below it
    bool partUnderSegment(int part, int seg) const;  // owned by seg or a segment below it
};

Result<Hierarchy> buildHierarchy(const annotation::Annotation& a);

// Telea inpainting (spec 2.4) of the RGB of `rgba` where `hole` is set, working on the hole's
// bounding box plus the radius only. Alpha is untouched. Both images have the same size.
void inpaintRgb(cv::Mat4b& rgba, const cv::Mat1b& hole, int radius);

// Bounding box of the non-zero pixels (empty rect for an empty mask).
cv::Rect maskBox(const cv::Mat1b& mask);

// Mask centroid in the mask's pixel coordinates; false when empty.
bool centroid(const cv::Mat1b& mask, glm::dvec2& out);

// Spec 2.8 anchor of a masked region in its pixel coordinates: centroid (None), the middle of the
// box's right side (Left), of its left side (Right). False when empty.
bool maskAnchor(const cv::Mat1b& mask, Dir dir, glm::dvec2& out);

// Pixel-wise AND of two masks of the same size.
cv::Mat1b andMask(const cv::Mat1b& a, const cv::Mat1b& b);

// A 3x3 structuring element dilation by `px` pixels (square).
cv::Mat1b dilatePx(const cv::Mat1b& mask, int px);

// Grows every image of the view so that `need` (drawing px) lies inside its area (Views.cpp).
void growView(ViewImage& v, cv::Rect need);

// Spec 2.7: geodesic nearest-bone labels over the mask (shortest paths on the 8-neighbour grid,
// weights 1 and 7/5), seeded with 20 samples on every bone but the zero-length root->hip. Large
// masks are labelled on a grid of 2 x 2 pixel cells (a cell is inside when any pixel is).
// `jointsLocal` in the mask's pixel coordinates.
struct BoneField {
    cv::Point origin;  // mask px of cell (0, 0)
    int scale = 1;     // mask px per cell
    cv::Mat1b label;   // distal joint index of the nearest bone, 255 outside / unreached
    cv::Mat1f dist;    // geodesic distance in mask px

    std::uint8_t labelAt(int x, int y) const;  // mask px
};
BoneField boneField(const cv::Mat1b& mask, const std::array<glm::dvec2, kJointCount>& jointsLocal);

// The label and distance at p (mask px), or at the nearest labelled cell within `radius` cells.
bool boneAt(const BoneField& f, glm::dvec2 p, int radius, std::uint8_t& label, float& dist);

// Spec 2.6: the contour of a mask, simplified, sharp corners trimmed, keypoints inserted, a
// constrained Delaunay quality mesh in C coordinates. Keypoints outside the mask within snapPx
// move onto its boundary (a new ring vertex); farther ones are dropped (handle -1).
// Pieces of a mask that touch at a corner only (a diagonal pinch) make its contour touch itself:
// each pinch gets one more pixel (listed in `added`). Returns the number of pixels added.
int joinPinches(cv::Mat1b& mask, std::vector<cv::Point>& added);

// One-pixel-thin parts of a mask (pixels in no 2 x 2 block of it) trace as contours that run over
// the same pixel centres twice: they are thickened to 3 x 3, then pinches joined. The pixels
// added are listed; returns their number.
int regularizeMask(cv::Mat1b& mask, std::vector<cv::Point>& added);

// Gives the `added` mask pixels the mean colour of their 8 mask neighbours that have one (alpha
// of images[0] set), in passes until every added pixel has one (added pixels may neighbour
// each other), and the segment of such a neighbour. Each of `images` (front, back, ...) is
// averaged the same way; alpha becomes 255.
void fillAddedPixels(const cv::Mat1b& mask, const std::vector<cv::Point>& added,
                     std::span<cv::Mat4b* const> images, cv::Mat1s& segment);

struct MeshRequest {
    const cv::Mat1b* mask = nullptr;  // local px
    cv::Point areaTl;                 // drawing px of mask pixel (0, 0)
    glm::dvec2 rootPx{};              // origin of C
    std::array<glm::dvec2, kJointCount> jointsPx{};
    double snapPx = 0;
    double simplifyPx = 1, minAngleDeg = 20.7, maxEdgePx = 0, minHoleAreaPx = 16;
};
struct MeshResult {
    std::vector<glm::dvec2> rest;  // C
    std::vector<std::array<std::uint32_t, 3>> triangles;
    std::array<std::int32_t, kJointCount> handle{};
    std::vector<std::string> notes;
};
Result<MeshResult> meshMask(const MeshRequest& request);

glm::dvec2 toC(glm::dvec2 px, glm::dvec2 rootPx);
glm::dvec2 toPx(glm::dvec2 c, glm::dvec2 rootPx);

}  // namespace puppet::rig::detail
