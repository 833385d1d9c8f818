#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <string>

#include <glm/geometric.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/triangulate/Triangulate.hpp>

#include "Internal.hpp"

namespace puppet::rig::detail {

glm::dvec2 toC(glm::dvec2 px, glm::dvec2 rootPx) {
    return {px.x - rootPx.x, rootPx.y - px.y};
}
glm::dvec2 toPx(glm::dvec2 c, glm::dvec2 rootPx) {
    return {c.x + rootPx.x, rootPx.y - c.y};
}

namespace {

using Ring = std::vector<glm::dvec2>;

constexpr double kSharpDeg = 28;  // convex corners sharper than this are trimmed (spec 2.6 A7)
constexpr double kTrimPx = 1.0;   // how far along each edge a sharp corner is cut

double cross2(glm::dvec2 a, glm::dvec2 b) {
    return a.x * b.y - a.y * b.x;
}

double signedArea(const Ring& r) {
    double s = 0;
    for (std::size_t i = 0; i < r.size(); ++i) {
        s += cross2(r[i], r[(i + 1) % r.size()]);
    }
    return 0.5 * s;
}

// Convex corners of the domain sharper than kSharpDeg cannot be meshed with a 20-degree minimum
// angle: cut them by kTrimPx along both edges (the new corners are obtuse). `domainLeft`: the
// domain lies to the left of the ring's edges (a counter-clockwise outer ring, or a clockwise
// hole).
Ring trimSharpCorners(const Ring& r, bool domainLeft, int& trimmed) {
    Ring out;
    out.reserve(r.size() + 8);
    const std::size_t n = r.size();
    const double cosSharp = std::cos(kSharpDeg * std::numbers::pi / 180);
    for (std::size_t i = 0; i < n; ++i) {
        const glm::dvec2 p = r[(i + n - 1) % n], v = r[i], q = r[(i + 1) % n];
        const glm::dvec2 a = p - v, b = q - v;
        const double la = glm::length(a), lb = glm::length(b);
        const double turn = cross2(v - p, q - v);
        const bool convex = domainLeft ? turn > 0 : turn < 0;
        if (convex && la > 0 && lb > 0 && glm::dot(a, b) / (la * lb) > cosSharp) {
            const double ca = std::min(kTrimPx, 0.4 * la), cb = std::min(kTrimPx, 0.4 * lb);
            out.push_back(v + a * (ca / la));
            out.push_back(v + b * (cb / lb));
            ++trimmed;
        } else {
            out.push_back(v);
        }
    }
    return out;
}

// A contour traced through a one-pixel-wide spur runs out and back over the same pixel centres
// (A, S1, S2, S1, A): not a simple polygon at any tolerance. The spur is dropped (its pixels stay
// within the mask's squares: at most its length off the polygon).
Ring removeSpurs(Ring ring) {
    for (int pass = 0; pass < 2; ++pass) {  // the second pass closes spurs across the seam
        Ring out;
        out.reserve(ring.size());
        for (const glm::dvec2& p : ring) {
            if (!out.empty() && out.back() == p) {
                continue;
            }
            if (out.size() >= 2 && out[out.size() - 2] == p) {
                out.pop_back();  // the spur's tip; p is already on top
                continue;
            }
            out.push_back(p);
        }
        while (out.size() >= 2 && out.front() == out.back()) {
            out.pop_back();
        }
        if (out.size() == ring.size()) {
            return out;
        }
        // Rotate so that a spur split by the start is contiguous in the next pass.
        std::rotate(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(out.size() / 2),
                    out.end());
        ring = std::move(out);
    }
    return ring;
}

// A one-pixel bridge between two blobs is visited twice by the contour (once along each side):
// each visit moves a quarter pixel outward, leaving a 0.5 px wide neck instead of a touching
// point (still within the pixel squares).
void separateTouchingVertices(Ring& ring, bool domainLeft) {
    std::map<std::pair<double, double>, int> seen;
    std::vector<std::size_t> touching;
    for (std::size_t i = 0; i < ring.size(); ++i) {
        if (++seen[{ring[i].x, ring[i].y}] == 2) {
            touching.push_back(i);
        }
    }
    if (touching.empty()) {
        return;
    }
    const std::size_t n = ring.size();
    Ring moved = ring;
    for (std::size_t i = 0; i < n; ++i) {
        if (seen[{ring[i].x, ring[i].y}] < 2) {
            continue;
        }
        const glm::dvec2 t = ring[(i + 1) % n] - ring[(i + n - 1) % n];
        const double len = glm::length(t);
        if (len <= 0) {
            continue;
        }
        // Outward: right of the direction when the domain is on the left.
        const glm::dvec2 out = (domainLeft ? glm::dvec2(t.y, -t.x) : glm::dvec2(-t.y, t.x)) / len;
        moved[i] = ring[i] + 0.25 * out;
    }
    ring = std::move(moved);
}

// Douglas-Peucker on a closed ring of pixel centres (spec 2.6) that keeps the `forced` points
// (the meshing loop forces the pixel centres its slivers overhang, see meshMask).
Ring simplifyRing(const Ring& ring, double eps, const std::vector<std::uint8_t>& forced) {
    const std::size_t n = ring.size();
    if (n < 4) {
        return ring;
    }
    std::size_t far = 0;
    double farD = -1;
    for (std::size_t i = 1; i < n; ++i) {
        const double d = glm::length(ring[i] - ring[0]);
        if (d > farD) {
            farD = d;
            far = i;
        }
    }
    std::vector<std::uint8_t> keep = forced;
    keep.resize(n, 0);
    keep[0] = keep[far] = 1;
    std::vector<std::pair<std::size_t, std::size_t>> stack;  // chains a..b (b == n: back to 0)
    for (std::size_t a = 0; a < n;) {
        std::size_t b = a + 1;
        while (b < n && !keep[b]) {
            ++b;
        }
        stack.emplace_back(a, b);
        a = b;
    }
    while (!stack.empty()) {
        const auto [a, b] = stack.back();
        stack.pop_back();
        const glm::dvec2 pa = ring[a], pb = ring[b % n];
        const glm::dvec2 ab = pb - pa;
        const double len = glm::length(ab);
        double worst = eps;
        std::size_t at = 0;
        for (std::size_t k = a + 1; k < b; ++k) {
            const glm::dvec2 ap = ring[k] - pa;
            const double d = len > 0 ? std::abs(cross2(ab, ap)) / len : glm::length(ap);
            if (d > worst) {
                worst = d;
                at = k;
            }
        }
        if (at > 0) {
            keep[at] = 1;
            stack.emplace_back(a, at);
            stack.emplace_back(at, b);
        }
    }
    Ring out;
    for (std::size_t i = 0; i < n; ++i) {
        if (keep[i]) {
            out.push_back(ring[i]);
        }
    }
    return out;
}

struct Nearest {
    double dist = std::numeric_limits<double>::max();
    std::size_t ring = 0, seg = 0;
    double t = 0;
    glm::dvec2 point{};
};

Nearest nearestOnRings(const std::vector<Ring>& rings, glm::dvec2 p) {
    Nearest best;
    for (std::size_t k = 0; k < rings.size(); ++k) {
        const Ring& r = rings[k];
        for (std::size_t i = 0; i < r.size(); ++i) {
            const glm::dvec2 a = r[i], b = r[(i + 1) % r.size()];
            const glm::dvec2 ab = b - a;
            const double len2 = glm::dot(ab, ab);
            const double t = len2 > 0 ? std::clamp(glm::dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
            const glm::dvec2 c = a + t * ab;
            const double d = glm::length(p - c);
            if (d < best.dist) {
                best = {d, k, i, t, c};
            }
        }
    }
    return best;
}

bool insideRing(const Ring& r, glm::dvec2 p) {
    bool in = false;
    for (std::size_t i = 0, j = r.size() - 1; i < r.size(); j = i++) {
        if ((r[i].y > p.y) != (r[j].y > p.y) &&
            p.x < (r[j].x - r[i].x) * (p.y - r[i].y) / (r[j].y - r[i].y) + r[i].x) {
            in = !in;
        }
    }
    return in;
}

// The contour chains of the largest piece of the mask and its holes, in C coordinates, with
// spurs dropped and one-pixel bridges split.
struct Chain {
    Ring points;
    std::vector<std::uint8_t> forced;  // points every simplification keeps
};

Result<std::vector<Chain>> traceChains(const cv::Mat1b& mask, const MeshRequest& req,
                                       std::vector<std::string>& notes) {
    std::vector<std::vector<cv::Point>> contours;
    std::vector<cv::Vec4i> hierarchy;
    cv::findContours(mask, contours, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_NONE);
    int outer = -1;
    double outerArea = 0;
    int pieces = 0;
    for (std::size_t i = 0; i < contours.size(); ++i) {
        if (hierarchy[i][3] >= 0) {
            continue;
        }
        ++pieces;
        const double area = cv::contourArea(contours[i]);
        if (outer < 0 || area > outerArea) {
            outer = static_cast<int>(i);
            outerArea = area;
        }
    }
    if (outer < 0 || outerArea < 4) {
        return fail(Errc::NoFigure, "the mask has no area to mesh");
    }
    if (pieces > 1) {
        notes.push_back("mesh: kept the largest of " + std::to_string(pieces) + " mask pieces");
    }
    std::vector<const std::vector<cv::Point>*> raw{&contours[static_cast<std::size_t>(outer)]};
    for (int c = hierarchy[static_cast<std::size_t>(outer)][2]; c >= 0;
         c = hierarchy[static_cast<std::size_t>(c)][0]) {
        if (std::abs(cv::contourArea(contours[static_cast<std::size_t>(c)])) >= req.minHoleAreaPx) {
            raw.push_back(&contours[static_cast<std::size_t>(c)]);
        }
    }
    const glm::dvec2 tl(req.areaTl.x, req.areaTl.y);
    std::vector<Chain> chains;
    for (std::size_t k = 0; k < raw.size(); ++k) {
        Chain c;
        c.points.reserve(raw[k]->size());
        for (const auto& p : *raw[k]) {
            c.points.push_back(toC(glm::dvec2(p.x, p.y) + tl, req.rootPx));
        }
        c.points = removeSpurs(std::move(c.points));
        if (c.points.size() < 3) {
            continue;
        }
        // The outer ring's domain is its inside; a hole's domain is outside it.
        const bool domainLeft = (signedArea(c.points) > 0) == (k == 0);
        separateTouchingVertices(c.points, domainLeft);
        c.forced.assign(c.points.size(), 0);
        chains.push_back(std::move(c));
    }
    return chains;
}

// Simplified rings (the tolerance halves until a ring is simple); holes that stay self-touching
// are dropped, an outer ring that does is an error.
Result<std::vector<Ring>> simplifyChains(const std::vector<Chain>& chains, const MeshRequest& req,
                                         std::vector<std::string>& notes) {
    std::vector<Ring> rings;
    for (std::size_t k = 0; k < chains.size(); ++k) {
        Ring ring;
        bool simple = false;
        for (double eps = req.simplifyPx; eps >= 0.2 && !simple; eps *= 0.5) {
            ring = simplifyRing(chains[k].points, eps, chains[k].forced);
            simple = ring.size() >= 3 && triangulate::isSimple(ring);
        }
        if (!simple) {
            if (k == 0) {
                return fail(Errc::Internal, "the mask's contour is not a simple polygon");
            }
            notes.push_back("mesh: dropped a hole whose contour touches itself");
            continue;
        }
        rings.push_back(std::move(ring));
    }
    return rings;
}

}  // namespace

int regularizeMask(cv::Mat1b& mask, std::vector<cv::Point>& added) {
    // Thin pixels: in no 2 x 2 block of the mask.
    const int w = mask.cols, h = mask.rows;
    auto in = [&](int x, int y) {
        return x >= 0 && y >= 0 && x < w && y < h && mask(y, x);
    };
    std::vector<cv::Point> thin;
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            if (!mask(y, x)) {
                continue;
            }
            bool block = false;
            for (int dy = -1; dy <= 0 && !block; ++dy) {
                for (int dx = -1; dx <= 0 && !block; ++dx) {
                    block = in(x + dx, y + dy) && in(x + dx + 1, y + dy) &&
                            in(x + dx, y + dy + 1) && in(x + dx + 1, y + dy + 1);
                }
            }
            if (!block) {
                thin.emplace_back(x, y);
            }
        }
    }
    const std::size_t before = added.size();
    for (const cv::Point& p : thin) {
        for (int dy = -1; dy <= 1; ++dy) {
            for (int dx = -1; dx <= 1; ++dx) {
                const cv::Point q = p + cv::Point(dx, dy);
                if (q.x >= 0 && q.y >= 0 && q.x < w && q.y < h && !mask(q)) {
                    mask(q) = 255;
                    added.push_back(q);
                }
            }
        }
    }
    return static_cast<int>(added.size() - before) + joinPinches(mask, added);
}

int joinPinches(cv::Mat1b& mask, std::vector<cv::Point>& added) {
    int total = 0;
    for (int pass = 0; pass < 4; ++pass) {
        int n = 0;
        for (int y = 0; y + 1 < mask.rows; ++y) {
            for (int x = 0; x + 1 < mask.cols; ++x) {
                const bool a = mask(y, x), b = mask(y, x + 1), c = mask(y + 1, x),
                           d = mask(y + 1, x + 1);
                if ((a && d && !b && !c) || (b && c && !a && !d)) {
                    const cv::Point p(a ? x + 1 : x, y);
                    mask(p) = 255;
                    added.push_back(p);
                    ++n;
                }
            }
        }
        total += n;
        if (n == 0) {
            break;
        }
    }
    return total;
}

namespace {

struct Polygonized {
    std::vector<Ring> rings;
    std::array<glm::dvec2, kJointCount> points{};  // NaN: not a handle
    std::vector<std::string> notes;
};

// Spec 2.6 steps 2-3: simplified rings, sharp corners trimmed, keypoints inside, snapped onto
// the boundary (as ring vertices) or dropped.
Result<Polygonized> polygonize(const std::vector<Chain>& chains, const MeshRequest& req) {
    Polygonized out;
    auto ringsOr = simplifyChains(chains, req, out.notes);
    if (!ringsOr) {
        return tl::unexpected(ringsOr.error());
    }
    std::vector<Ring>& rings = out.rings;
    rings = std::move(*ringsOr);
    int trimmed = 0;
    {
        const bool outerCcw = signedArea(rings[0]) > 0;
        for (std::size_t k = 0; k < rings.size(); ++k) {
            // The domain is left of a CCW outer ring; holes run the other way round it.
            const bool ccw = signedArea(rings[k]) > 0;
            const bool domainLeft = k == 0 ? outerCcw : !ccw;
            Ring t = trimSharpCorners(rings[k], domainLeft, trimmed);
            if (triangulate::isSimple(t)) {
                rings[k] = std::move(t);
            }
        }
    }
    if (trimmed > 0) {
        out.notes.push_back("mesh: trimmed " + std::to_string(trimmed) + " sharp corner(s)");
    }
    std::array<glm::dvec2, kJointCount>& pts = out.points;
    struct Insert {
        std::size_t ring, seg;
        double t;
        glm::dvec2 p;
    };
    std::vector<Insert> inserts;
    for (int j = 0; j < kJointCount; ++j) {
        const std::size_t ju = static_cast<std::size_t>(j);
        const glm::dvec2 c = toC(req.jointsPx[ju], req.rootPx);
        bool inside = insideRing(rings[0], c);
        for (std::size_t k = 1; k < rings.size() && inside; ++k) {
            inside = !insideRing(rings[k], c);
        }
        const Nearest n = nearestOnRings(rings, c);
        if (inside && n.dist >= 0.75) {
            pts[ju] = c;
        } else if (inside || n.dist <= req.snapPx) {
            pts[ju] = n.point;
            inserts.push_back({n.ring, n.seg, n.t, n.point});
            if (n.dist > 0.05 && (!inside || n.dist > 0.75)) {
                out.notes.push_back("mesh: " + std::string(name(static_cast<Joint>(j))) +
                                    " moved " + std::to_string(n.dist).substr(0, 4) +
                                    " px onto the mask's boundary");
            }
        } else {
            pts[ju] = glm::dvec2(std::numeric_limits<double>::quiet_NaN());
            out.notes.push_back("mesh: " + std::string(name(static_cast<Joint>(j))) + " is " +
                                std::to_string(n.dist).substr(0, 5) +
                                " px outside the mask: not a handle");
        }
    }
    // Snapped points become ring vertices (a point on a constraint would be split anyway; as a
    // ring vertex it is exact). Near an existing vertex, that vertex is used instead.
    std::sort(inserts.begin(), inserts.end(), [](const Insert& a, const Insert& b) {
        return a.ring != b.ring ? a.ring < b.ring : a.seg != b.seg ? a.seg > b.seg : a.t > b.t;
    });
    for (const Insert& ins : inserts) {
        Ring& r = rings[ins.ring];
        const glm::dvec2 a = r[ins.seg], b = r[(ins.seg + 1) % r.size()];
        if (glm::length(ins.p - a) < 0.5 || glm::length(ins.p - b) < 0.5) {
            continue;
        }
        r.insert(r.begin() + static_cast<std::ptrdiff_t>(ins.seg + 1), ins.p);
    }
    for (std::size_t ju = 0; ju < pts.size(); ++ju) {
        if (std::isnan(pts[ju].x)) {
            continue;
        }
        const Nearest n = nearestOnRings(rings, pts[ju]);
        if (n.dist >= 1e-9) {
            continue;
        }
        for (const Ring& r : rings) {
            for (const auto& v : r) {
                if (glm::length(v - pts[ju]) < 0.5) {
                    pts[ju] = v;  // the ring vertex standing in for a snapped point
                }
            }
        }
    }
    return out;
}

}  // namespace

Result<MeshResult> meshMask(const MeshRequest& req) {
    MeshResult out;
    auto chainsOr = traceChains(*req.mask, req, out.notes);
    if (chainsOr) {
        if (auto probe = simplifyChains(*chainsOr, req, out.notes); !probe) {
            chainsOr = tl::unexpected(probe.error());
        }
    }
    if (!chainsOr) {
        // A contour that touches itself in a way not repaired: open the mask and try once more.
        cv::Mat1b opened;
        cv::morphologyEx(*req.mask, opened, cv::MORPH_OPEN,
                         cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
        chainsOr = traceChains(opened, req, out.notes);
        if (!chainsOr) {
            return tl::unexpected(chainsOr.error());
        }
        out.notes.push_back("mesh: opened the mask (3x3) to get a simple contour");
    }
    std::vector<Chain> chains = std::move(*chainsOr);
    triangulate::Options opt;
    opt.minAngleDeg = req.minAngleDeg;
    opt.maxEdge = req.maxEdgePx;
    // A simplified edge can overhang a concave run of pixel centres by up to the tolerance, and
    // a thin triangle there can have its centroid off the mask (A7): such a run's overhung
    // pixel centre is then kept as a vertex and the polygon meshed again.
    const cv::Rect all(0, 0, req.mask->cols, req.mask->rows);
    const glm::dvec2 tl(req.areaTl.x, req.areaTl.y);
    for (int attempt = 0;; ++attempt) {
        auto poly = polygonize(chains, req);
        if (!poly) {
            return tl::unexpected(poly.error());
        }
        triangulate::Polygon polygon;
        polygon.outer = poly->rings[0];
        polygon.holes.assign(poly->rings.begin() + 1, poly->rings.end());
        auto mesh = triangulate::triangulate(polygon, poly->points, opt);
        if (!mesh) {
            return tl::unexpected(mesh.error());
        }
        std::vector<glm::dvec2> off;
        for (const auto& t : mesh->triangles) {
            const glm::dvec2 c =
                (mesh->vertices[t[0]] + mesh->vertices[t[1]] + mesh->vertices[t[2]]) / 3.0;
            const glm::dvec2 l = toPx(c, req.rootPx) - tl;
            const cv::Point q(static_cast<int>(std::lround(l.x)),
                              static_cast<int>(std::lround(l.y)));
            if (!all.contains(q) || !(*req.mask)(q)) {
                off.push_back(c);
            }
        }
        bool forcedMore = false;
        for (const glm::dvec2& c : off) {
            // Every pixel centre of the contour near the stray centroid becomes a vertex.
            for (auto& chain : chains) {
                for (std::size_t i = 0; i < chain.points.size(); ++i) {
                    if (!chain.forced[i] && glm::length(chain.points[i] - c) <= 2.0) {
                        chain.forced[i] = 1;
                        forcedMore = true;
                    }
                }
            }
        }
        if (off.empty() || !forcedMore || attempt == 6) {
            if (!off.empty()) {
                out.notes.push_back("mesh: " + std::to_string(off.size()) +
                                    " triangle centroid(s) off the mask");
            }
            out.notes.insert(out.notes.end(), poly->notes.begin(), poly->notes.end());
            out.rest = std::move(mesh->vertices);
            out.triangles = std::move(mesh->triangles);
            for (std::size_t ju = 0; ju < out.handle.size(); ++ju) {
                out.handle[ju] = mesh->pointVertex[ju];
            }
            return out;
        }
    }
}

}  // namespace puppet::rig::detail
