#pragma once

// Automatic drawing understanding (issue 4): a camera frame or photo in, a complete annotation
// document out, with nobody at the kiosk. Page -> rectified, lighting-normalized page -> figure
// mask -> drawing crop -> 16 joints -> orientation cues. No learned weights, offline.
//
// The document's drawing (Annotation::image) is the figure's region of the rectified,
// lighting-normalized page (paper white), with a margin, at most `drawingSide` px on its longer
// side; Source::drawingToImage maps its pixels back to the input's.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include <puppet/annotation/Annotation.hpp>
#include <puppet/annotation/Skeleton.hpp>
#include <puppet/base/Result.hpp>
#include <puppet/image/Figure.hpp>
#include <puppet/image/Page.hpp>

namespace puppet::annotation {

struct UnderstandOptions {
    int workSide = 1000;     // px: the page's longer side while segmenting (the predecessor's)
    int drawingSide = 1024;  // px: the drawing's longer side at most
    double margin = 0.05;    // around the figure in the drawing, fraction of its longer side
    bool findCues = true;    // eyes, mouth, nose, face and feet directions
    image::PageOptions page;
    image::FigureOptions figure;
    SkeletonOptions skeleton;
};

// Milliseconds spent in each stage.
struct StageTimes {
    double page = 0, rectify = 0, lighting = 0, figure = 0, drawing = 0, skeleton = 0, cues = 0,
           total = 0;
};

struct Understanding {
    Annotation annotation;  // drawing px; validated
    image::PageKind pageKind = image::PageKind::Cropped;
    std::vector<std::string> warnings;  // problems that did not stop it ("page cut off", ...)
    bool doubtful = false;    // a warning a person should look at (the figure runs off the page)
    double confidence = 0.0;  // of the biped skeleton, 0..1 (SkeletonFit)
    std::string skeletonNote;
    std::vector<std::vector<cv::Point2d>> axis;  // medial axis, drawing px (for the overlay)
    StageTimes ms;
};

// `image`: 8-bit BGR as displayed (EXIF orientation applied). Errors: BadImage (too dark,
// blurred, no page) and NoFigure (blank, noise, scribble, too small), each with a reason for
// people; InvalidArgument for an empty image.
Result<Understanding> understand(const cv::Mat3b& image, const UnderstandOptions& options = {});

// Drawing px -> input image px through Source::drawingToImage.
cv::Point2d toImage(const Annotation& a, glm::dvec2 drawingPx);

// The figure mask in input image px (figure = 255), `imageSize` as the input after EXIF.
cv::Mat1b maskInImage(const Annotation& a, cv::Size imageSize);

// Joints, medial axis, skeleton bones, part outlines and feet directions drawn on the drawing
// (BGR), for a person to check.
cv::Mat3b drawOverlay(const Annotation& a, const std::vector<std::vector<cv::Point2d>>& axis = {});

}  // namespace puppet::annotation
