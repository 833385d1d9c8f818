#pragma once

// Small operations on binary masks (CV_8UC1, 0 or 255) shared by the understanding stages and the
// importer. All sizes are in pixels of the mask.

#include <opencv2/core.hpp>

namespace puppet::image {

// A matrix expression of 8-bit masks, evaluated (`cv::Mat1b m = a & b;` is ambiguous to g++'s
// -Wconversion; `cv::Mat1b m = eval(a & b);` is not).
inline cv::Mat1b eval(const cv::MatExpr& e) {
    cv::Mat1b m;
    m = e;
    return m;
}

// Any nonzero (or > threshold) pixel becomes 255, the rest 0.
cv::Mat1b binarize(const cv::Mat& m, int threshold = 127);

// The largest 8-connected component of `m` (255), or an all-zero mask when `m` is empty.
// `pieces`, when given, receives the number of components found.
cv::Mat1b largestComponent(const cv::Mat1b& m, int* pieces = nullptr);

// Fills holes (background regions not connected to the border, 4-connected) whose area is at
// most `maxArea` px; maxArea < 0 fills every hole.
cv::Mat1b fillHoles(const cv::Mat1b& m, double maxArea = -1.0);

// Intersection over union of two masks (0 when both are empty or their sizes differ).
double iou(const cv::Mat1b& a, const cv::Mat1b& b);

}  // namespace puppet::image
