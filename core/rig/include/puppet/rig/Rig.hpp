#pragma once

// The 2.5D character rig (paper section 3.2; spec section 2): read-only once built, shared by
// every character instance that shows this drawing. Everything the per-frame code needs is here
// (meshes, textures, handles, labels, part layers, ARAP factorizations); nothing else is read.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec2.hpp>
#include <opencv2/core.hpp>

#include <puppet/annotation/Annotation.hpp>
#include <puppet/base/Joints.hpp>
#include <puppet/deform/Arap.hpp>

namespace puppet::rig {

// Character coordinates C (spec section 0), one frame per view: pixels, x right, y up, origin at
// that view's rest root keypoint: c = (x - view.rootPx.x, view.rootPx.y - y) for drawing px
// (x, y). Drawing px: x right, y down, pixel (i, j) has its centre at (i, j).

struct Mesh {
    std::vector<glm::dvec2> rest;                         // #V, C coordinates
    std::vector<glm::vec2> uv;                            // #V, texture coordinates, v down
    std::vector<std::array<std::uint32_t, 3>> triangles;  // #F, counter-clockwise in C
    std::array<std::int32_t, kJointCount> handle{};       // vertex of each joint, -1 if dropped;
                                                          // root and hip share one vertex
    std::vector<std::uint8_t> triBone;  // #F: distal joint (puppet::Joint) of the driving bone
    std::vector<float> triBoneDist;     // #F: geodesic distance (px) to that bone
    std::vector<std::int16_t> triSeg;   // #F: silhouette segment id at the centroid, -1 root
};

// A base mesh for one combination of foot orientations (drawing-left foot, drawing-right foot).
// Dir::None: that foot has no variants.
struct FootKey {
    Dir dl = Dir::None;
    Dir dr = Dir::None;
    bool operator==(const FootKey&) const = default;
};

struct Variant {
    FootKey feet;
    int textureFront = -1;  // index into Rig::textures (front and back share one placement,
    int textureBack = -1;   // so one uv set serves both)
    Mesh mesh;
    std::vector<std::uint32_t> handleVertices;  // ARAP handle order: distinct handle vertices
    std::vector<std::int8_t> handleJoint;       // joint of each handle (root for root+hip)
    deform::ArapData arap;                      // precomputed on handleVertices
};

// One layer per part region (spec 2.8, 3.9), every part of the annotation, parents first.
struct PartLayer {
    int partId = 0;
    int parentLayer = -1;       // index in View::parts, -1 when attached to the body
    int maskedAncestor = -1;    // enclosed clipping reference: layer index, or -1 ...
    int enclosingSegment = -1;  // ... with this segment id (-1 with -1 above: the whole figure)
    int texture = -1;           // layer texture (alpha = mask dilated 1 px), -1 if mask-less
    cv::Rect box;               // layer texture's placement, drawing px (as the texture origin)
    glm::dvec2 anchor{};        // C coordinates
    Dir effDir = Dir::None;     // direction after mirroring into this view
    bool mirrored = false;
    annotation::Translate translate = annotation::Translate::None;
    bool enclosed = false;
    bool hideOnBack = false;
    // drawn: the layer is drawn as its own quad (it moves: translate != None on it or on an
    // ancestor part); otherwise its pixels are in the base textures and its layer only serves
    // as a transform parent or a clip reference.
    bool drawn = false;
    int depth = 0;             // hierarchy depth among parts (0: attached to the body)
    glm::dmat3 keyLeft{1.0};   // transform at theta = pi/2, anchor-relative, C axes
    glm::dmat3 keyRight{1.0};  // transform at theta = 3pi/2
    int attachSegment = -1;    // segment id the anchor lies in, -1 root
};

struct View {
    Dir side = Dir::Left;
    glm::dvec2 rootPx{};                           // this view's rest root, drawing px
    std::array<glm::dvec2, kJointCount> joints{};  // rest keypoints, C coordinates
    // Joints of each drawing-side limb: limbs[Limb::LeftArm] is the drawing-left arm's
    // {shoulder, elbow, hand} (spec 2.3), likewise legs {hip, knee, foot}.
    std::array<std::array<Joint, 3>, kLimbCount> limbs{};
    std::vector<Variant> variants;  // 1, 2 or 4; [0] has both feet as drawn in this view
    std::vector<PartLayer> parts;   // parents before children

    // The variant for these foot sides (a foot without variants matches any side); -1 if the
    // view has no variants.
    int variantFor(Dir dl, Dir dr) const;
};

struct Texture {
    cv::Mat4b rgba;    // BGRA as OpenCV stores it, straight alpha
    cv::Point origin;  // drawing px of pixel (0, 0); may be negative (mirrored beyond the page)
};

// A silhouette segment's place in the hierarchy (Mesh::triSeg and PartLayer::enclosingSegment
// name segments by id; an enclosure by a segment covers its child segments too).
struct SegmentInfo {
    int id = 0;
    int parent = -1;  // id, -1 for the figure
};

struct Rig {
    std::string name;
    std::vector<SegmentInfo> segments;
    std::array<View, 2> views;  // [0] left view, [1] right view
    std::vector<Texture> textures;
    cv::Size imageSize;        // the drawing's size in px
    glm::dvec2 rootPx{};       // rest root in drawing px
    double heightPx = 0;       // figure mask height
    double legLengthPx = 0;    // mean hip-knee-foot length over both legs (spec 3.2)
    int background = -1;       // story-mode page with the figure inpainted out, or -1
    bool viewsShared = false;  // no orientation cues: views[1] is views[0] (same textures, ARAP)

    const View& view(Dir side) const { return views[side == Dir::Right ? 1 : 0]; }
    // True when segment `id` is `ancestor` or lies below it (false for unknown ids).
    bool segmentWithin(int id, int ancestor) const;
};

}  // namespace puppet::rig
