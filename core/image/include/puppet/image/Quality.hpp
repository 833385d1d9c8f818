#pragma once

// Photo quality measures used to report problems instead of guessing (issue 4): blur.

#include <opencv2/core.hpp>

namespace puppet::image {

struct Sharpness {
    double edgeWidthPx = 0.0;  // about 2 for a sharp edge, 2.5 sigma for a Gaussian blur
    double contrast = 0.0;     // paper minus darkest ink, grey levels
};

inline constexpr double kBlurredEdgeWidth = 9.0;  // px at the working scale: refuse
inline constexpr double kSoftEdgeWidth = 5.5;     // px: warn

// Edge width at the ink: the ink's contrast over the strongest gradients (the 99.5th percentile
// of the gradient magnitude near the ink). `page`: lighting-normalized; `ink`: the thresholded
// ink (255), same size.
Sharpness measureSharpness(const cv::Mat3b& page, const cv::Mat1b& ink);

}  // namespace puppet::image
