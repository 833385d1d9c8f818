#pragma once

// A small triangulator interface in front of CGAL (spec 2.6): a constrained Delaunay
// triangulation of a polygon with holes and required interior points, refined to a quality mesh.
// CGAL's 2D triangulation and meshing headers are GPL-3.0-or-later and slow to compile: they are
// included by src/Triangulate.cpp only, and this target is the only one that links CGAL.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec2.hpp>

#include <puppet/base/Result.hpp>

namespace puppet::triangulate {

// Rings are closed implicitly (the last point connects to the first) and must be simple; the
// outer ring and the holes must not cross each other. Any orientation.
struct Polygon {
    std::vector<glm::dvec2> outer;
    std::vector<std::vector<glm::dvec2>> holes;
};

struct Options {
    double minAngleDeg = 20.7;  // Delaunay refinement bound (CGAL B = sin^2); 0: no refinement
    double maxEdge = 0;         // longest edge allowed, same units as the points; 0: unbounded
    std::size_t maxVertices = 50000;  // refinement stops with an error beyond this
};

struct Mesh {
    std::vector<glm::dvec2> vertices;
    std::vector<std::array<std::uint32_t, 3>> triangles;  // counter-clockwise
    // For each required point: its vertex, or -1 when it lies outside the polygon (or in a
    // hole). Points that coincide share a vertex.
    std::vector<std::int32_t> pointVertex;
};

// The triangles cover exactly the inside of `polygon` (outer minus holes); every ring vertex and
// every inside required point is a vertex.
Result<Mesh> triangulate(const Polygon& polygon, std::span<const glm::dvec2> points,
                         const Options& options);

// CGAL::is_simple_2 on one ring.
bool isSimple(std::span<const glm::dvec2> ring);

}  // namespace puppet::triangulate
