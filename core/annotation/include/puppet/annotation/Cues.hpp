#pragma once

// Orientation cues found automatically (paper section 3.1, spec 1.3-1.5; issue 4): the marks
// inside the head (eyes, pupils, nose, mouth and other marks) become part regions with the
// attributes the paper's study suggests; a face or nose displaced to one side makes the head a
// silhouette segment facing that side; each foot's direction comes from its shape at the ankle.

#include <string>

#include <glm/vec2.hpp>
#include <opencv2/core.hpp>

#include <puppet/annotation/Annotation.hpp>

namespace puppet::annotation {

struct CueReport {
    int marks = 0;         // marks found inside the head
    Dir face = Dir::None;  // where the face looks (drawing side)
    std::string note;      // for people
};

// Adds parts, the head/body segments (only when the face looks to a side) and the feet
// directions to `a`, which has its drawing, mask and joints. Existing parts and segments are
// replaced. Never fails: a drawing without cues keeps none.
CueReport findCues(Annotation& a);

// The head: the figure above the neck (the narrowest place between the head point and the
// torso), the connected piece that holds the head point. Drawing px; empty when not found.
cv::Mat1b headRegion(const Annotation& a, int* cutY = nullptr);

// Dark marks inside the figure, away from its outline (255), drawing px. `region` limits them
// (empty: the whole figure).
cv::Mat1b innerInk(const Annotation& a, const cv::Mat1b& region = {});

// The mark under drawing px `p` (one connected piece of innerInk, its inside filled), or empty.
cv::Mat1b markAt(const Annotation& a, cv::Point p);

// A foot's direction from the figure's shape around the ankle: the foot reaching clearly farther
// to one side of the leg's line than to the other points that way.
Dir footDirection(const cv::Mat1b& mask, glm::dvec2 knee, glm::dvec2 ankle);

}  // namespace puppet::annotation
