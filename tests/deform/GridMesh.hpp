#pragma once

// Test meshes for ARAP: a stick figure cut from a regular grid (torso, head, two arms, two legs)
// with its joints on grid vertices, and the measures of spec D4/D5.

#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

namespace puppet::deform::testing {

struct TestMesh {
    std::vector<glm::dvec2> rest;
    std::vector<std::array<std::uint32_t, 3>> triangles;  // CCW
    std::vector<std::uint32_t> handles;
    double height = 0;  // bounding-box height (the H of the spec's tolerances)
};

// Cells (i, j) of an integer grid of pitch `h` whose centre passes `inside`, split into two
// triangles each with alternating diagonals.
template <class Inside>
TestMesh gridMesh(int nx, int ny, double h, Inside inside) {
    TestMesh m;
    std::map<std::pair<int, int>, std::uint32_t> index;
    auto vertex = [&](int i, int j) {
        auto [it, added] = index.try_emplace({i, j}, static_cast<std::uint32_t>(m.rest.size()));
        if (added) {
            m.rest.emplace_back(i * h, j * h);
        }
        return it->second;
    };
    for (int j = 0; j < ny; ++j) {
        for (int i = 0; i < nx; ++i) {
            if (!inside((i + 0.5) * h, (j + 0.5) * h)) {
                continue;
            }
            const auto a = vertex(i, j), b = vertex(i + 1, j), c = vertex(i + 1, j + 1),
                       d = vertex(i, j + 1);
            if ((i + j) % 2 == 0) {
                m.triangles.push_back({a, b, c});
                m.triangles.push_back({a, c, d});
            } else {
                m.triangles.push_back({a, b, d});
                m.triangles.push_back({b, c, d});
            }
        }
    }
    double lo = 1e300, hi = -1e300;
    for (const auto& p : m.rest) {
        lo = std::min(lo, p.y);
        hi = std::max(hi, p.y);
    }
    m.height = hi - lo;
    return m;
}

inline std::uint32_t nearestVertex(const TestMesh& m, glm::dvec2 p) {
    std::uint32_t best = 0;
    double bd = 1e300;
    for (std::uint32_t i = 0; i < m.rest.size(); ++i) {
        const glm::dvec2 d = m.rest[i] - p;
        if (glm::dot(d, d) < bd) {
            bd = glm::dot(d, d);
            best = i;
        }
    }
    return best;
}

// A stick figure 40 x 60 units (pitch 2): x in [0, 40], y up in [0, 60].
// Handles: 0 root (20, 24), 1 neck (20, 44), 2 head top (20, 56), 3/4 shoulders (14/26, 40),
// 5/6 elbows (8/32, 40), 7/8 hands (2/38, 40), 9/10 knees (14/26, 12), 11/12 feet (14/26, 2).
struct Figure {
    TestMesh mesh;
    std::array<glm::dvec2, 13> joints;
};

inline Figure stickFigure() {
    auto inside = [](double x, double y) {
        const bool torso = x > 12 && x < 28 && y > 20 && y < 44;
        const bool head = x > 14 && x < 26 && y >= 44 && y < 58;
        const bool arms = x > 0 && x < 40 && y > 36 && y < 44;
        const bool legL = x > 10 && x < 18 && y > 0 && y <= 20;
        const bool legR = x > 22 && x < 30 && y > 0 && y <= 20;
        return torso || head || arms || legL || legR;
    };
    Figure f;
    f.mesh = gridMesh(20, 30, 2.0, inside);
    f.joints = {
        glm::dvec2(20, 24), {20, 44}, {20, 56}, {14, 40}, {26, 40}, {8, 40}, {32, 40}, {2, 40},
        {38, 40},           {14, 12}, {26, 12}, {14, 2},  {26, 2}};
    for (const auto& j : f.joints) {
        f.mesh.handles.push_back(nearestVertex(f.mesh, j));
    }
    for (std::size_t i = 0; i < f.joints.size(); ++i) {
        f.joints[i] = f.mesh.rest[f.mesh.handles[i]];
    }
    return f;
}

inline glm::dvec2 rotateAbout(glm::dvec2 p, glm::dvec2 c, double a) {
    const glm::dvec2 d = p - c;
    return c +
           glm::dvec2(std::cos(a) * d.x - std::sin(a) * d.y, std::sin(a) * d.x + std::cos(a) * d.y);
}

// Handle targets for a pose: arms rotated about the shoulders (upper arm by `arm`, forearm a
// further `fore`), legs about the hips at (14|26, 22) by `leg`, the head about the neck by `head`.
inline std::vector<glm::dvec2> pose(const Figure& f, double arm, double fore, double leg,
                                    double head) {
    std::vector<glm::dvec2> t(f.joints.begin(), f.joints.end());
    t[2] = rotateAbout(t[2], t[1], head);
    for (int s = 0; s < 2; ++s) {
        const double sign = s == 0 ? -1.0 : 1.0;  // left arm rotates down-clockwise mirror
        const glm::dvec2 sh = t[static_cast<std::size_t>(3 + s)];
        const glm::dvec2 el = rotateAbout(t[static_cast<std::size_t>(5 + s)], sh, sign * arm);
        const glm::dvec2 ha0 = rotateAbout(t[static_cast<std::size_t>(7 + s)], sh, sign * arm);
        t[static_cast<std::size_t>(5 + s)] = el;
        t[static_cast<std::size_t>(7 + s)] = rotateAbout(ha0, el, sign * fore);
        const glm::dvec2 hip(s == 0 ? 14.0 : 26.0, 22.0);
        t[static_cast<std::size_t>(9 + s)] =
            rotateAbout(t[static_cast<std::size_t>(9 + s)], hip, sign * leg);
        t[static_cast<std::size_t>(11 + s)] =
            rotateAbout(t[static_cast<std::size_t>(11 + s)], hip, sign * leg);
    }
    return t;
}

// Spec D5: sum over triangles of area * |J - polar(J)|_F^2 (polar: the nearest rotation), and
// the number of triangles whose orientation flipped.
struct Distortion {
    double rigidEnergy = 0;
    int flipped = 0;
};

inline Distortion distortion(const TestMesh& m, const std::vector<glm::dvec2>& v) {
    Distortion d;
    for (const auto& t : m.triangles) {
        const glm::dvec2 r1 = m.rest[t[1]] - m.rest[t[0]], r2 = m.rest[t[2]] - m.rest[t[0]];
        const glm::dvec2 d1 = v[t[1]] - v[t[0]], d2 = v[t[2]] - v[t[0]];
        const double det = r1.x * r2.y - r2.x * r1.y;
        // J = [d1 d2] [r1 r2]^-1
        const double i00 = r2.y / det, i01 = -r2.x / det, i10 = -r1.y / det, i11 = r1.x / det;
        const double a = d1.x * i00 + d2.x * i10, b = d1.x * i01 + d2.x * i11;
        const double c = d1.y * i00 + d2.y * i10, e = d1.y * i01 + d2.y * i11;
        const double phi = std::atan2(c - b, a + e);
        const double co = std::cos(phi), si = std::sin(phi);
        const double f =
            (a - co) * (a - co) + (b + si) * (b + si) + (c - si) * (c - si) + (e - co) * (e - co);
        d.rigidEnergy += 0.5 * std::abs(det) * f;
        const double ddet = d1.x * d2.y - d2.x * d1.y;
        if ((ddet > 0) != (det > 0)) {
            ++d.flipped;
        }
    }
    return d;
}

}  // namespace puppet::deform::testing
