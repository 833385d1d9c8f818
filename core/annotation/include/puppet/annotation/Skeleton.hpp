#pragma once

// The 16 joints from the figure mask alone (issue 4, no learned weights): the medial axis of the
// mask at a reduced resolution becomes a tree; its ends are assigned to the head, the two hands
// and the two feet by the geometry of a standing figure (feet lowest, head above the pelvis, arms
// branching from the trunk above the legs, limbs of similar lengths); shoulders and hips sit where
// the limbs leave the trunk, elbows and knees halfway along them (spec 1.1 for the joint set;
// `left_*` is the figure's own left, on the drawing's right). A stick figure's limbs drawn as
// single pen lines, even a pixel or two wide, are limbs at that resolution too, not outline
// noise to clean away.

#include <array>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <opencv2/core.hpp>

#include <puppet/base/Joints.hpp>
#include <puppet/base/Result.hpp>

namespace puppet::annotation {

struct SkeletonOptions {
    int workHeight = 192;  // px: the mask's bounding box is scaled to this height
};

struct SkeletonFit {
    std::array<glm::dvec2, kJointCount> joints{};  // mask px, inside the mask
    // How well a biped explains the figure, 0..1 (below about 0.3: not a standing biped, e.g.
    // a four-legged animal; the joints are still the best biped found).
    double confidence = 0.0;
    int ends = 0;           // ends of the medial axis after pruning (a biped has 5, often more)
    int extraLimbs = 0;     // long ends left over: limbs a biped does not have
    bool fallback = false;  // too few ends: joints placed by the figure's proportions
    std::string note;       // for people: what was found
    // The medial axis after pruning, mask px (for the overlay): one polyline per branch.
    std::vector<std::vector<cv::Point2d>> axis;
};

// Errors: NoFigure for an empty mask.
Result<SkeletonFit> fitSkeleton(const cv::Mat1b& mask, const SkeletonOptions& options = {});

// Zhang-Suen thinning of a binary mask (255 in, 255 out), one pixel wide, 8-connected.
cv::Mat1b thin(const cv::Mat1b& mask);

}  // namespace puppet::annotation
