#include <algorithm>
#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>

#include <puppet/scene/CharacterParts.hpp>

namespace puppet::scene {
namespace {

constexpr double kPi = std::numbers::pi;

struct Trs {
    glm::dvec2 t{0.0};
    double phi = 0;
    double sx = 1, sy = 1, k = 0;
};

Trs decompose(const glm::dmat3& m) {
    Trs d;
    d.t = glm::dvec2(m[2][0], m[2][1]);
    const glm::dvec2 c0(m[0][0], m[0][1]), c1(m[1][0], m[1][1]);
    d.sx = glm::length(c0);
    d.phi = d.sx > 0 ? std::atan2(c0.y, c0.x) : 0.0;
    const double c = std::cos(d.phi), s = std::sin(d.phi);
    // R(-phi) c1 = (k, sy)
    d.k = c * c1.x + s * c1.y;
    d.sy = -s * c1.x + c * c1.y;
    return d;
}

glm::dmat3 compose(const Trs& d) {
    const double c = std::cos(d.phi), s = std::sin(d.phi);
    glm::dmat3 m(1.0);
    m[0][0] = c * d.sx;
    m[0][1] = s * d.sx;
    m[1][0] = c * d.k - s * d.sy;
    m[1][1] = s * d.k + c * d.sy;
    m[2][0] = d.t.x;
    m[2][1] = d.t.y;
    return m;
}

double lerpScale(double a, double b, double w) {
    if (a > 0 && b > 0) {
        return std::exp((1 - w) * std::log(a) + w * std::log(b));
    }
    if (a < 0 && b < 0) {
        return -std::exp((1 - w) * std::log(-a) + w * std::log(-b));
    }
    return (1 - w) * a + w * b;  // a reflection on one side only, or a zero scale
}

}  // namespace

double keyviewWeight(double theta) {
    return 0.5 * (1.0 - std::sin(theta));
}

glm::dmat3 interpolateKeyviews(const glm::dmat3& left, const glm::dmat3& right, double w) {
    if (w <= 0) {
        return left;
    }
    if (w >= 1) {
        return right;
    }
    const Trs a = decompose(left), b = decompose(right);
    Trs r;
    r.t = (1 - w) * a.t + w * b.t;
    double dphi = std::remainder(b.phi - a.phi, 2 * kPi);
    r.phi = a.phi + w * dphi;
    r.sx = lerpScale(a.sx, b.sx, w);
    r.sy = lerpScale(a.sy, b.sy, w);
    r.k = (1 - w) * a.k + w * b.k;
    return compose(r);
}

glm::dmat3 keyviewTransform(annotation::Translate translate, const glm::dmat3& left,
                            const glm::dmat3& right, double theta, Dir view) {
    switch (translate) {
        case annotation::Translate::Smooth:
            return interpolateKeyviews(left, right, keyviewWeight(theta));
        case annotation::Translate::Discrete:
            return view == Dir::Right ? right : left;
        case annotation::Translate::None:
            break;
    }
    return glm::dmat3(1.0);
}

glm::dmat3 anchoredMap(const glm::dmat3& t, const glm::dvec2& anchor) {
    glm::dmat3 m = t;
    const glm::dvec2 aa(t[0][0] * anchor.x + t[1][0] * anchor.y,
                        t[0][1] * anchor.x + t[1][1] * anchor.y);
    m[2][0] = anchor.x + t[2][0] - aa.x;
    m[2][1] = anchor.y + t[2][1] - aa.y;
    m[0][2] = 0;
    m[1][2] = 0;
    m[2][2] = 1;
    return m;
}

glm::dvec2 apply(const glm::dmat3& m, const glm::dvec2& p) {
    return {m[0][0] * p.x + m[1][0] * p.y + m[2][0], m[0][1] * p.x + m[1][1] * p.y + m[2][1]};
}

bool barycentric(const glm::dvec2& p, const glm::dvec2& p0, const glm::dvec2& p1,
                 const glm::dvec2& p2, double b[3]) {
    const glm::dvec2 e1 = p1 - p0, e2 = p2 - p0, d = p - p0;
    const double det = e1.x * e2.y - e1.y * e2.x;
    if (!(std::abs(det) > 0)) {
        return false;
    }
    b[1] = (d.x * e2.y - d.y * e2.x) / det;
    b[2] = (e1.x * d.y - e1.y * d.x) / det;
    b[0] = 1 - b[1] - b[2];
    return true;
}

void closestBarycentric(const glm::dvec2& p, const glm::dvec2& p0, const glm::dvec2& p1,
                        const glm::dvec2& p2, double b[3]) {
    if (barycentric(p, p0, p1, p2, b) && b[0] >= 0 && b[1] >= 0 && b[2] >= 0) {
        return;
    }
    // Nearest point on the three edges.
    const glm::dvec2 v[3] = {p0, p1, p2};
    double best = INFINITY;
    for (int e = 0; e < 3; ++e) {
        const int i = e, j = (e + 1) % 3;
        const glm::dvec2 d = v[j] - v[i];
        const double len2 = glm::dot(d, d);
        const double s = len2 > 0 ? std::clamp(glm::dot(p - v[i], d) / len2, 0.0, 1.0) : 0.0;
        const glm::dvec2 q = v[i] + s * d;
        const double dist = glm::dot(p - q, p - q);
        if (dist < best) {
            best = dist;
            b[0] = b[1] = b[2] = 0;
            b[i] = 1 - s;
            b[j] = s;
        }
    }
}

double polarAngle(const glm::dmat2& j) {
    // j = [[a, b], [c, d]] (rows); glm columns: j[0] = (a, c), j[1] = (b, d).
    return std::atan2(j[0][1] - j[1][0], j[0][0] + j[1][1]);
}

}  // namespace puppet::scene
