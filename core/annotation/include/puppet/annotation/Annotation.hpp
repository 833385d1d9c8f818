#pragma once

// The annotation document (paper section 3.1; spec section 1): everything the 2.5D rig is built
// from. Written by drawing understanding (or imported from the predecessor), corrected by staff
// on the touchscreen, saved as annotations.json plus PNG masks (core/annotation/FORMAT.md).
// Every pixel coordinate below is in drawing px (the pixels of `image`): x right, y down.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec2.hpp>
#include <opencv2/core.hpp>

#include <puppet/base/Joints.hpp>

namespace puppet::annotation {

inline constexpr int kFormatVersion = 1;

enum class Translate : std::uint8_t { None, Smooth, Discrete };
enum class ParentKind : std::uint8_t { Root, Segment, Part };

// A silhouette segment: a band of the figure split off top to bottom (hair, head, torso, ...)
// with the direction it faces. Segments with the same parent partition that parent's pixels.
struct Segment {
    int id = 0;
    int parent = -1;  // -1: the figure itself, else another segment's id
    Dir dir = Dir::None;
    std::string label;                  // "hair", "head", "torso", ... (for people; no semantics)
    cv::Mat1b mask;                     // image size, 255 inside
    std::optional<double> mirrorAxisX;  // image px; default: the junction midpoint (spec 2.2)
};

struct Foot {
    bool present = true;
    Dir dir = Dir::None;  // None: drawn from the front, no foot variants
};

// A part region: an internal orientation cue (eyes, pupils, nose, mouth, buttons, ...).
struct Part {
    int id = 0;
    int parent = -1;  // -1 with ParentKind::Root, else a segment id or a part id
    ParentKind parentKind = ParentKind::Root;
    std::string label;  // "eye", "pupil", "nose", "mouth", ... (for people; no semantics)
    cv::Mat1b mask;     // image size; empty: a mask-less group of its child parts
    Translate translate = Translate::None;
    Dir dir = Dir::None;
    bool enclosed = false;
    bool hideOnBack = false;
    // Keyview transforms, anchor-relative (spec 2.8); absent: the spec's defaults.
    std::optional<glm::dmat3> transformLeft, transformRight;
};

// Where the drawing came from, so coordinates can be reported in the input photo's pixels.
struct Source {
    std::string image;                                // the input file, as given
    cv::Size imageSize;                               // after EXIF orientation
    cv::Matx33d drawingToImage = cv::Matx33d::eye();  // homography: drawing px -> input px
};

struct Annotation {
    cv::Mat4b image;  // RGBA drawing (BGRA order, as OpenCV), the figure's page region
    cv::Mat1b mask;   // figure = 255, same size as image, one connected component
    std::array<glm::dvec2, kJointCount> joints{};  // drawing px: x right, y down
    std::vector<Segment> segments;  // empty: the whole figure is one segment facing None
    Foot leftFoot, rightFoot;       // the left_foot and right_foot chains
    std::vector<Part> parts;
    Source source;
};

}  // namespace puppet::annotation
