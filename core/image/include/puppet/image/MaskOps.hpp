#pragma once

// Small operations on binary masks (CV_8UC1, 0 or 255) shared by the understanding stages and the
// importer. All sizes are in pixels of the mask.

#include <opencv2/core.hpp>

#include <puppet/base/Result.hpp>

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

// A paper mask (Page::paper, 255 = paper) for a page image of `page` px: empty stays empty (no
// mask), `page` px is used as it is, and a mask of the page's proportions at another resolution
// (Page::paper is kept at the analysis resolution) is resized to it, nearest neighbour; the
// proportions agree when they differ by no more than rounding at the two resolutions does.
// Errors: InvalidArgument for a mask of other proportions (it belongs to another page), or a
// mask for an empty page.
Result<cv::Mat1b> paperForPage(const cv::Mat1b& paper, cv::Size page);
// Only the check: whether paperForPage(paper, page) succeeds, without resizing.
Status checkPaperFits(const cv::Mat1b& paper, cv::Size page);

// Intersection over union of two masks (0 when both are empty or their sizes differ).
double iou(const cv::Mat1b& a, const cv::Mat1b& b);

}  // namespace puppet::image
