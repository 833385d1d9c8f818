#pragma once

// Finding the sheet of paper in a camera frame and rectifying it (issue 4, "The page").
// Paper is the large, bright, low-chroma region of the frame; its outline is fitted with a
// quadrilateral whose corners give the homography to a flat page. A printed template sheet
// (Template.hpp) gives exact registration from its ArUco corner markers instead.

#include <array>
#include <string>

#include <opencv2/core.hpp>

#include <puppet/base/Result.hpp>

namespace puppet::image {

enum class PageKind {
    Outline,   // the sheet's four edges are visible: rectified by its corners
    Template,  // a template sheet, registered by its corner markers (exact)
    Cropped,   // paper runs out of the frame (or the image is already a crop): no perspective
               // correction, the paper region is used as it is
};

struct Page {
    PageKind kind = PageKind::Cropped;
    // Corners TL, TR, BR, BL in input image px (for Cropped: the paper region's bounding box).
    std::array<cv::Point2d, 4> corners{};
    // The rectified page, px: about the input's resolution on the page (a template's page at
    // most the input's diagonal on its longer side).
    cv::Size size;
    // Homography: rectified page px -> input image px.
    cv::Matx33d pageToImage = cv::Matx33d::eye();
    // Where the paper is on the rectified page (255 = paper, including the ink on it; the table,
    // hands and the frame outside the sheet are 0), at the analysis resolution, for every kind:
    // at most PageOptions::analysisSide px on its longer side (less than `size` unless the page
    // is that small), with the page's proportions up to rounding. Resize it to the page image
    // you use (paperForPage in MaskOps.hpp).
    cv::Mat1b paper;
    bool cutOff = false;  // the sheet touches the frame edge (part of it may be missing)
};

struct PageOptions {
    int analysisSide = 512;   // longer side (px) of the copy the outline is searched in
    bool useTemplate = true;  // look for the template's ArUco markers first (when built in)
};

// A copy of a frame at most `side` px on its longer side (area averaging), made once and shared
// by the stages that do not need full resolution.
struct Preview {
    cv::Mat3b image;
    double scale = 1.0;  // preview px per input px (<= 1)
};
Preview makePreview(const cv::Mat3b& image, int side);

// Errors: BadImage "no page" when no paper-like region covers at least 15% of the frame,
// "too dark" when the frame is.
Result<Page> findPage(const cv::Mat3b& image, const PageOptions& options = {});
// The same with a preview of `image` already made: the search runs on it, only the template's
// corners are refined at full resolution.
Result<Page> findPage(const cv::Mat3b& image, const Preview& preview,
                      const PageOptions& options = {});

// The page as seen in the preview: pageToImage maps page px to preview px (same page size).
Page inPreview(const Page& page, const Preview& preview);

// The page at `scale` x its rectified size (scale <= 1 downsamples with area averaging first,
// so thin pencil lines survive): out(x, y) = image(pageToImage * (x / scale, y / scale)).
// `roi` (rectified page px at that scale) limits the output; empty = the whole page.
cv::Mat3b rectify(const cv::Mat3b& image, const Page& page, double scale, cv::Rect roi = {});

// The homography out px -> input image px for rectify(image, page, scale, roi).
cv::Matx33d rectifiedToImage(const Page& page, double scale, cv::Rect roi = {});

}  // namespace puppet::image
