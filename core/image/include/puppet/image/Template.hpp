#pragma once

// The optional printed template sheet: four ArUco markers (DICT_4X4_50, ids 0..3 at the top-left,
// top-right, bottom-right and bottom-left corners) give exact page registration, whatever the
// perspective, light or hands over the paper's edge. tools/template prints it (PNG or PDF).

#include <array>
#include <optional>

#include <opencv2/core.hpp>

#include <puppet/image/Page.hpp>

namespace puppet::image {

struct TemplateLayout {
    double pageWidthMm = 210.0;  // A4 portrait
    double pageHeightMm = 297.0;
    double markerMm = 20.0;              // a marker's side, black border included
    double marginMm = 10.0;              // from the paper's edge to the marker's outer edge
    std::array<int, 4> ids{0, 1, 2, 3};  // TL, TR, BR, BL

    // The four corners of marker i (0 TL, 1 TR, 2 BR, 3 BL of the sheet) in mm, in ArUco's order
    // (TL, TR, BR, BL of the marker itself); origin at the sheet's top-left, x right, y down.
    std::array<cv::Point2d, 4> markerCornersMm(int i) const;
};

// True when this build has OpenCV's aruco module (otherwise templates are not recognized).
bool haveTemplateSupport();

// The marker's cells, (bits + 2) x (bits + 2) with its black border; 255 = black, 0 = white.
// Empty without aruco.
cv::Mat1b markerCells(int id);

// The sheet at `dpi` (white, markers black), 8-bit gray. Empty without aruco.
cv::Mat1b renderTemplate(const TemplateLayout& layout, double dpi);

// The sheets the kiosk knows, told apart by their markers: A4 (ids 0-3, the default layout)
// and US Letter (ids 4-7). The same ids on both once rectified a Letter sheet as A4, 10%
// squashed.
TemplateLayout a4Layout();
TemplateLayout letterLayout();

// The page registered by at least three of the four markers of whichever known sheet is in
// the photo (or of `layout` only), or nothing; also nothing when the markers' spacing does not
// agree with their size (within 25%: not a sheet of ours, or cut-out markers). The rectified
// page has the sheet's proportions at about the photo's resolution (from the markers' size),
// at most the photo's diagonal (and kMaxInputSide) on its longer side; `paper` excludes the
// markers and is at most `paperSide` px on its longer side (see Page::paper).
std::optional<Page> findTemplate(const cv::Mat3b& image);
std::optional<Page> findTemplate(const cv::Mat3b& image, const TemplateLayout& layout);
// The same, detecting on `preview` (image scaled by `previewScale` <= 1) and refining the
// corners on `image`.
std::optional<Page> findTemplate(const cv::Mat3b& image, const cv::Mat3b& preview,
                                 double previewScale, int paperSide = PageOptions{}.analysisSide);
std::optional<Page> findTemplate(const cv::Mat3b& image, const cv::Mat3b& preview,
                                 double previewScale, const TemplateLayout& layout,
                                 int paperSide = PageOptions{}.analysisSide);

}  // namespace puppet::image
