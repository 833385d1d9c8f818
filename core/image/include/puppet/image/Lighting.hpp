#pragma once

// Lighting normalization: the paper's brightness and tint are estimated over the page (a smooth
// field, robust to ink and to large coloured-in areas) and divided out, so the paper reads white
// and shadows and uneven light disappear while the ink keeps its colour.

#include <opencv2/core.hpp>

namespace puppet::image {

struct PaperLight {
    cv::Mat3f field;         // paper colour per pixel (BGR, 0..255), same size as the page
    double paperLuma = 0.0;  // the brightest paper's luma before normalization (0..255)
};

// `paper` (optional, 255 = paper) excludes the table and hands from the estimate: the page's
// size or its proportions at another resolution (see paperForPage). An empty page, or a `paper`
// of other proportions, gives an empty field and paperLuma 0.
PaperLight estimatePaperLight(const cv::Mat3b& page, const cv::Mat1b& paper = {});

// page * 255 / field, per channel, saturated. `paper`: as above; outside it the result is white.
// An empty page, or a `paper` of other proportions, gives an empty image (and an empty `light`):
// paperForPage tells why.
cv::Mat3b normalizeLighting(const cv::Mat3b& page, const cv::Mat1b& paper = {},
                            PaperLight* light = nullptr);

}  // namespace puppet::image
