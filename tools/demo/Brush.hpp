#pragma once

// A small natural-media brush engine for the demo drawing: wobbly hand-drawn strokes of
// marker or crayon stamped along smoothed polylines, crayon hatching inside shapes, all
// composited onto paper by multiplication (ink darkens what is under it, as on paper).
// Deterministic: every random choice comes from a seeded hash, never from <random>.

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace puppet::demo {

// SplitMix64: a tiny deterministic generator.
class Rng {
public:
    explicit Rng(std::uint64_t seed) : state_(seed) {}
    std::uint64_t next();
    double uniform();                    // [0, 1)
    double range(double lo, double hi);  // [lo, hi)

private:
    std::uint64_t state_;
};

// Smooth 1D value noise in [-1, 1].
double noise1(double t, std::uint32_t seed);
// Smooth 2D value noise in [0, 1].
double noise2(double x, double y, std::uint32_t seed);

enum class Medium { Marker, Crayon };

struct Ink {
    cv::Vec3d color;  // sRGB 0..255
    Medium medium = Medium::Marker;
    double width = 8.0;     // px
    double opacity = 0.95;  // at full pressure
};

// Paper: float BGR in [0, 1] (sRGB-encoded), plus a tooth map that makes crayon grainy.
struct Paper {
    cv::Mat3f color;
    cv::Mat3f blank;  // the paper before any ink (what erase() restores)
    cv::Mat1f tooth;  // [0, 1]: high where the paper surface stands up and takes crayon
};

Paper makePaper(cv::Size size, std::uint32_t seed);

class Brush {
public:
    Brush(Paper& paper, std::uint32_t seed) : paper_(paper), rng_(seed) {}

    // A hand-drawn stroke through `points` (page px): smoothed, wobbled by `wobble` px,
    // with pressure varying along it. closed: the end overshoots the start a little.
    void stroke(const std::vector<cv::Point2d>& points, const Ink& ink, double wobble = 2.5,
                bool closed = false);
    // Colours the inside of `mask` (255 = inside) with back-and-forth crayon strokes at
    // `angle` radians, `spacing` px apart, going over the edge by about `overshoot` px.
    // zigzag: back and forth without lifting; false: separate parallel strokes (stripes).
    void hatch(const cv::Mat1b& mask, const Ink& ink, double angle, double spacing,
               double overshoot = 2.0, bool zigzag = true);

    // Fills `mask` solidly with `ink` (a marker pressed hard: pupils).
    void fill(const cv::Mat1b& mask, const Ink& ink);
    // Paints over: restores blank paper inside `mask`, so that a shape drawn next hides what
    // lies behind it (a dress over the top of the legs).
    void erase(const cv::Mat1b& mask);

private:
    void composite(const cv::Mat1f& coverage, cv::Rect box, const Ink& ink);
    Paper& paper_;
    Rng rng_;
    cv::Mat3f scratch_;  // hatching layer, page-sized, reset per shape where it is used
};

// Geometry helpers for shapes drawn by hand.
std::vector<cv::Point2d> wobblyEllipse(cv::Point2d centre, double rx, double ry, double rot,
                                       double irregularity, Rng& rng, int n = 48);
// The outline of a tube of half-width `radius` around a polyline, with round ends.
std::vector<cv::Point2d> sausage(const std::vector<cv::Point2d>& spine, double radius,
                                 int capSteps = 8);
cv::Mat1b fillMask(cv::Size size, const std::vector<cv::Point2d>& outline);

}  // namespace puppet::demo
