#include <cmath>
#include <exception>
#include <queue>
#include <string>
#include <vector>

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Delaunay_mesh_face_base_2.h>
#include <CGAL/Delaunay_mesh_size_criteria_2.h>
#include <CGAL/Delaunay_mesh_vertex_base_2.h>
#include <CGAL/Delaunay_mesher_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2_algorithms.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <puppet/triangulate/Triangulate.hpp>

namespace puppet::triangulate {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<std::int32_t, K,
                                                       CGAL::Delaunay_mesh_vertex_base_2<K>>;
// Face info: nesting level (0 outside, 1 inside the outer ring, 2 inside a hole).
using Fb = CGAL::Triangulation_face_base_with_info_2<int, K, CGAL::Delaunay_mesh_face_base_2<K>>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::Exact_predicates_tag>;
using Criteria = CGAL::Delaunay_mesh_size_criteria_2<Cdt>;
using Mesher = CGAL::Delaunay_mesher_2<Cdt, Criteria>;
using Point = K::Point_2;

// In domain <=> odd nesting level, found by crossing constrained edges from the infinite face.
void markDomain(Cdt& cdt) {
    for (auto f = cdt.all_faces_begin(); f != cdt.all_faces_end(); ++f) {
        f->info() = -1;
    }
    std::queue<Cdt::Face_handle> border;
    border.push(cdt.infinite_face());
    cdt.infinite_face()->info() = 0;
    // Level by level: a flood fill inside one level, crossing constraints queues the next one.
    while (!border.empty()) {
        std::queue<Cdt::Face_handle> next;
        while (!border.empty()) {
            const Cdt::Face_handle start = border.front();
            border.pop();
            const int level = start->info();
            std::queue<Cdt::Face_handle> fill;
            fill.push(start);
            while (!fill.empty()) {
                const Cdt::Face_handle f = fill.front();
                fill.pop();
                for (int i = 0; i < 3; ++i) {
                    const Cdt::Face_handle n = f->neighbor(i);
                    if (n->info() != -1) {
                        continue;
                    }
                    if (cdt.is_constrained(Cdt::Edge(f, i))) {
                        n->info() = level + 1;
                        next.push(n);
                    } else {
                        n->info() = level;
                        fill.push(n);
                    }
                }
            }
        }
        border = std::move(next);
    }
    for (auto f = cdt.all_faces_begin(); f != cdt.all_faces_end(); ++f) {
        f->set_in_domain(!cdt.is_infinite(f) && f->info() % 2 == 1);
    }
}

Status addRing(Cdt& cdt, std::span<const glm::dvec2> ring, const char* what) {
    if (ring.size() < 3) {
        return fail(Errc::InvalidArgument,
                    std::string(what) + " ring has " + std::to_string(ring.size()) + " points");
    }
    for (const auto& p : ring) {
        if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
            return fail(Errc::InvalidArgument, std::string(what) + " ring has a non-finite point");
        }
    }
    Cdt::Vertex_handle first = cdt.insert(Point(ring[0].x, ring[0].y));
    Cdt::Vertex_handle prev = first;
    for (std::size_t i = 1; i < ring.size(); ++i) {
        Cdt::Vertex_handle v = cdt.insert(Point(ring[i].x, ring[i].y), prev->face());
        if (v != prev) {
            cdt.insert_constraint(prev, v);
        }
        prev = v;
    }
    if (prev != first) {
        cdt.insert_constraint(prev, first);
    }
    return {};
}

bool insideDomain(const Cdt& cdt, const Point& p) {
    Cdt::Locate_type lt;
    int li = 0;
    const Cdt::Face_handle f = cdt.locate(p, lt, li);
    switch (lt) {
        case Cdt::VERTEX:
            return true;  // a ring vertex, or a point inserted before
        case Cdt::EDGE:
            return cdt.is_constrained(Cdt::Edge(f, li)) || f->is_in_domain() ||
                   f->neighbor(li)->is_in_domain();
        case Cdt::FACE:
            return f->is_in_domain();
        default:
            return false;
    }
}

Result<Mesh> run(const Polygon& polygon, std::span<const glm::dvec2> points,
                 const Options& options) {
    Cdt cdt;
    if (auto s = addRing(cdt, polygon.outer, "outer"); !s) {
        return tl::unexpected(s.error());
    }
    for (const auto& hole : polygon.holes) {
        if (auto s = addRing(cdt, hole, "hole"); !s) {
            return tl::unexpected(s.error());
        }
    }
    markDomain(cdt);

    Mesh mesh;
    mesh.pointVertex.assign(points.size(), -1);
    std::vector<Cdt::Vertex_handle> pointHandle(points.size());
    std::vector<bool> inside(points.size(), false);
    for (std::size_t i = 0; i < points.size(); ++i) {
        if (!std::isfinite(points[i].x) || !std::isfinite(points[i].y)) {
            continue;
        }
        inside[i] = insideDomain(cdt, Point(points[i].x, points[i].y));
    }
    for (std::size_t i = 0; i < points.size(); ++i) {
        if (inside[i]) {
            pointHandle[i] = cdt.insert(Point(points[i].x, points[i].y));
        }
    }
    markDomain(cdt);

    if (options.minAngleDeg > 0 || options.maxEdge > 0) {
        const double s = std::sin(options.minAngleDeg * M_PI / 180.0);
        Mesher mesher(cdt, Criteria(s * s, options.maxEdge));
        mesher.init(true);
        while (!mesher.is_refinement_done()) {
            mesher.step_by_step_refine_mesh();
            if (cdt.number_of_vertices() > options.maxVertices) {
                return fail(Errc::TooLarge, "mesh refinement exceeded " +
                                                std::to_string(options.maxVertices) + " vertices");
            }
        }
    }

    for (auto v = cdt.finite_vertices_begin(); v != cdt.finite_vertices_end(); ++v) {
        v->info() = -1;
    }
    for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
        if (!f->is_in_domain()) {
            continue;
        }
        std::array<std::uint32_t, 3> tri{};
        for (int i = 0; i < 3; ++i) {
            const Cdt::Vertex_handle v = f->vertex(i);
            if (v->info() < 0) {
                v->info() = static_cast<std::int32_t>(mesh.vertices.size());
                mesh.vertices.emplace_back(v->point().x(), v->point().y());
            }
            tri[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(v->info());
        }
        mesh.triangles.push_back(tri);
    }
    if (mesh.triangles.empty()) {
        return fail(Errc::InvalidArgument, "the polygon encloses no area");
    }
    for (std::size_t i = 0; i < points.size(); ++i) {
        if (inside[i]) {
            mesh.pointVertex[i] = pointHandle[i]->info();
        }
    }
    return mesh;
}

}  // namespace

Result<Mesh> triangulate(const Polygon& polygon, std::span<const glm::dvec2> points,
                         const Options& options) {
    if (options.minAngleDeg < 0 || options.minAngleDeg > 30) {
        return fail(Errc::InvalidArgument,
                    "minimum angle " + std::to_string(options.minAngleDeg) +
                        " degrees is outside [0, 30] (refinement may not terminate)");
    }
    try {
        return run(polygon, points, options);
    } catch (const std::exception& e) {
        return fail(Errc::Internal, std::string("triangulation failed: ") + e.what());
    }
}

bool isSimple(std::span<const glm::dvec2> ring) {
    if (ring.size() < 3) {
        return false;
    }
    std::vector<Point> pts;
    pts.reserve(ring.size());
    for (const auto& p : ring) {
        pts.emplace_back(p.x, p.y);
    }
    try {
        return CGAL::is_simple_2(pts.begin(), pts.end(), K());
    } catch (const std::exception&) {
        return false;
    }
}

}  // namespace puppet::triangulate
