#pragma once

// The figure mask (issue 4, "The figure"): ink is found with the predecessor's classical steps
// (darkest channel, adaptive mean threshold, closing, dilation, hole filling) on the
// lighting-normalized page; then the figure is chosen among the marks (size, centrality, not a
// line along the page edge, not cut by the frame), gaps in its outline are bridged so that its
// inside fills, and pages that hold no figure are refused with a reason.

#include <string>

#include <opencv2/core.hpp>

#include <puppet/base/Result.hpp>

namespace puppet::image {

// All pixel sizes are at the working scale (the page's longer side is about 1000 px there, the
// scale the predecessor worked at).
struct FigureOptions {
    int adaptiveBlock = 115;           // px, odd: the neighbourhood of the adaptive threshold
    double adaptiveC = 8.0;            // grey levels darker than the neighbourhood mean
    int closeIterations = 2;           // 3x3 closing, then
    int dilateIterations = 2;          // 3x3 dilation (the outline's width is part of the figure)
    double gapRadiusFraction = 0.004;  // of the longer side: outline gaps bridged for filling
    double maxInkFraction = 0.30;      // more ink than this on the paper: noise or texture
    double minFigureFraction = 0.08;   // the figure's box must span 8% of the longer side
    int maxScribbleLoops = 45;         // more small closed loops than this: a scribble
    double secondFigureScore = 0.5;    // another mark scoring this much of the figure's: two
    double maxSpeckFraction = 0.5;     // more of the ink in specks than this: noise
    int speckAreaPx = 6;               // an ink piece this small (raw threshold) is a speck
    // The surface itself (grey card, a textured table, noise), not a drawing on it: a "figure"
    // covering this much of the paper and reaching three of the paper's edges (its bounding
    // box's, within 1% of the side: inside the frame on an outlined or template sheet), or this
    // much ink on the paper around the figure (real pages: at most 0.13, on photos of drawings
    // with shading).
    double maxPaperCover = 0.9;
    double maxInkAround = 0.2;
};

struct Figure {
    cv::Mat1b mask;             // page size, figure = 255, one 8-connected piece, holes filled
    cv::Mat1b ink;              // page size, the thresholded ink before morphology (all marks)
    cv::Rect box;               // the mask's bounding box
    int marks = 0;              // how many separate marks were considered
    double inkFraction = 0.0;   // ink pixels / paper pixels
    double inkAround = 0.0;     // the same on the paper more than 2% of the side from the figure
    int loops = 0;              // small closed loops in the figure's ink (scribble measure)
    bool secondFigure = false;  // another mark scored nearly as high (two figures?)
    bool leavesPaper = false;   // the figure runs up to the paper's edge (cut off by it?)
};

// `page`: lighting-normalized BGR; `paper` (optional): 255 where the sheet is, the page's size or
// its proportions at another resolution (Page::paper; resized as paperForPage does).
// Errors: Errc::NoFigure with a reason for people, whose message begins "the page is empty",
// "no paper is visible", "this looks like noise or a texture", "this looks like speckle or
// noise", "the page is blank", "this looks like a line", "this looks like a textured surface",
// "only small marks were found" or "this looks like a scribble"; Errc::InvalidArgument for a
// `paper` of other proportions than the page (a caller's mistake, not the drawing's).
Result<Figure> segmentFigure(const cv::Mat3b& page, const cv::Mat1b& paper = {},
                             const FigureOptions& options = {});

}  // namespace puppet::image
