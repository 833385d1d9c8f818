#include <algorithm>
#include <cmath>
#include <limits>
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

// Contour rings of the largest piece of the mask (local px), simplified with Douglas-Peucker.
Result<std::vector<Ring>> contourRings(const cv::Mat1b& mask, const MeshRequest& req,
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
    std::vector<Ring> rings;
    for (std::size_t k = 0; k < raw.size(); ++k) {
        Ring ring;
        bool simple = false;
        for (double eps = req.simplifyPx; eps >= 0.2 && !simple; eps *= 0.5) {
            std::vector<cv::Point> approx;
            cv::approxPolyDP(*raw[k], approx, eps, true);
            ring.clear();
            for (const auto& p : approx) {
                ring.push_back(toC(glm::dvec2(p.x, p.y) + tl, req.rootPx));
            }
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

Result<MeshResult> meshMask(const MeshRequest& req) {
    MeshResult out;
    auto ringsOr = contourRings(*req.mask, req, out.notes);
    if (!ringsOr) {
        // A contour that touches itself (one-pixel bridges): open the mask and try once more.
        cv::Mat1b opened;
        cv::morphologyEx(*req.mask, opened, cv::MORPH_OPEN,
                         cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
        ringsOr = contourRings(opened, req, out.notes);
        if (!ringsOr) {
            return tl::unexpected(ringsOr.error());
        }
        out.notes.push_back("mesh: opened the mask (3x3) to get a simple contour");
    }
    std::vector<Ring> rings = std::move(*ringsOr);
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

    // Keypoints: inside (and not hugging the boundary), snapped onto it, or dropped.
    std::array<glm::dvec2, kJointCount> pts{};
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
        for (const Ring& r : rings) {
            for (const auto& v : r) {
                if (glm::length(v - pts[ju]) < 0.5 && n.dist < 1e-9) {
                    pts[ju] = v;  // the ring vertex standing in for a snapped point
                }
            }
        }
    }

    triangulate::Polygon poly;
    poly.outer = rings[0];
    poly.holes.assign(rings.begin() + 1, rings.end());
    triangulate::Options opt;
    opt.minAngleDeg = req.minAngleDeg;
    opt.maxEdge = req.maxEdgePx;
    auto mesh = triangulate::triangulate(poly, pts, opt);
    if (!mesh) {
        return tl::unexpected(mesh.error());
    }
    out.rest = std::move(mesh->vertices);
    out.triangles = std::move(mesh->triangles);
    for (std::size_t ju = 0; ju < pts.size(); ++ju) {
        out.handle[ju] = mesh->pointVertex[ju];
    }
    return out;
}

}  // namespace puppet::rig::detail
