#pragma once

// CIE L*a*b* (D65) in OpenCV's 8-bit convention (L* x 255/100, a* + 128, b* + 128), computed
// directly. OpenCV's own cvtColor(COLOR_BGR2Lab) builds bit-exact tables on first use, which
// costs a few hundred milliseconds per process: too much for a command that runs once.

#include <opencv2/core.hpp>

namespace puppet::image {

cv::Mat3b bgrToLab(const cv::Mat3b& bgr);

}  // namespace puppet::image
