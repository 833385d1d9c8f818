#pragma once

// Building the 2.5D rig from an annotation document (spec 2.2-2.10): views by mirroring, front
// and back textures by inpainting, foot variants, quality meshes with the joints as vertices,
// triangle labels, part layers with anchors and keyview transforms, ARAP factorizations, and a
// story-mode background. Per drawing, never per frame; never throws.

#include <string>
#include <vector>

#include <puppet/annotation/Annotation.hpp>
#include <puppet/base/Result.hpp>
#include <puppet/rig/Rig.hpp>

namespace puppet::rig {

struct BuildOptions {
    double simplifyPx = 1.0;            // Douglas-Peucker tolerance of the contour (spec 2.6)
    double minAngleDeg = 20.7;          // Delaunay refinement bound (CGAL B = 0.125)
    double maxEdgeFraction = 1.0 / 25;  // longest mesh edge, of the figure height (or half its
                                        // width, when that is larger), and at least minEdgePx
    double minEdgePx = 3.0;  // a figure a few px tall gets no sub-pixel mesh (995 vertices at 8 px)
    double minHoleAreaPx = 16;  // smaller holes of a mask are filled
    int inpaintRadius = 5;      // Telea (spec 2.4)
    bool background = true;     // story-mode page with the figure inpainted out
    bool factorize = true;      // ARAP precomputation (off: a rig to inspect only)
};

struct BuildReport {
    double totalMs = 0;
    double viewsMs = 0, texturesMs = 0, feetMs = 0, meshMs = 0, labelsMs = 0, arapMs = 0,
           partsMs = 0, backgroundMs = 0;
    std::vector<std::string> notes;  // joints snapped or dropped, repaired contours, ...
};

// Validates the document (annotation::validate) and builds its rig.
Result<Rig> build(const annotation::Annotation& a, const BuildOptions& options = {},
                  BuildReport* report = nullptr);

// Mesh quality, for tests, the CLI and rig-show.
struct MeshQuality {
    double minAngleDeg = 0;
    int degenerate = 0;  // triangles with (near) zero area
    int inverted = 0;    // clockwise triangles in C
};
MeshQuality quality(const Mesh& mesh);

// (Re)computes every variant's ARAP data from its mesh and handles (used after loading a file).
Status factorize(Rig& rig);

}  // namespace puppet::rig
