#pragma once

// The project's own demo drawing: a childlike figure with a big smiling face, drawn on a page
// with marker and crayon, and a "photo" of that page lying on a table, as the kiosk's camera
// would see it.

#include <cstdint>

#include <opencv2/core.hpp>

namespace puppet::demo {

// The page, flat (a scan): 8-bit BGR, `width` px wide, A4 proportions.
cv::Mat3b drawPage(int width, std::uint32_t seed);

// The page photographed on a wooden table: slight rotation and perspective, a soft shadow,
// uneven light, lens softness and sensor noise. 8-bit BGR, size `photo`.
cv::Mat3b photograph(const cv::Mat3b& page, cv::Size photo, std::uint32_t seed);

}  // namespace puppet::demo
