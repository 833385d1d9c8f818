#pragma once

// The project's own demo drawing: a childlike figure with a big smiling face, drawn on a page
// with marker and crayon, and a "photo" of that page lying on a table, as the kiosk's camera
// would see it.

#include <array>
#include <cstdint>

#include <opencv2/core.hpp>

namespace puppet::demo {

// The drawing with what we know about it because we drew it: the figure's silhouette, its
// head, the face parts and the 16 joints (in puppet::Joint order), all in page px (y down).
// Tests build exact annotations from it; nothing in the product reads these.
struct DemoFigure {
    cv::Mat3b page;                         // 8-bit BGR, A4 proportions
    cv::Mat1b figure;                       // 255 inside the silhouette (outlines included)
    cv::Mat1b head;                         // the figure above the neck (head, hair, curls)
    std::array<cv::Mat1b, 2> eyes, pupils;  // drawing-left first
    cv::Mat1b mouth, nose;
    std::array<cv::Point2d, 16> joints{};
};

DemoFigure drawFigure(int width, std::uint32_t seed);

// The page, flat (a scan): 8-bit BGR, `width` px wide, A4 proportions.
cv::Mat3b drawPage(int width, std::uint32_t seed);

// The page photographed on a wooden table: slight rotation and perspective, a soft shadow,
// uneven light, lens softness and sensor noise. 8-bit BGR, size `photo`.
cv::Mat3b photograph(const cv::Mat3b& page, cv::Size photo, std::uint32_t seed);

}  // namespace puppet::demo
