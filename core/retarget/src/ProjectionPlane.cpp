#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

#include <puppet/retarget/ProjectionPlane.hpp>

namespace puppet::retarget {
namespace {

using glm::dmat3;
using glm::dvec3;

constexpr double kHalfPi = std::numbers::pi / 2;
constexpr double kArmijo = 1e-4;
constexpr double kStep0 = 0.2;  // lambda_0, rad
constexpr double kGradTol = 1e-7;
constexpr double kMinStep = 1e-8;
constexpr double kTieEnergy = 1e-12;

bool finite(const dvec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

dmat3 outer(const dvec3& a, const dvec3& b) {
    // glm is column-major: column j is a * b[j].
    return dmat3(a * b.x, a * b.y, a * b.z);
}

// Great-circle distance D = d_gc(n, v) of unit vectors and the unit tangent u at n along which
// D grows (u = -P_n v / sin D); hasDir is false at v and at -v, where u is undefined.
struct Dist {
    double d = 0;
    double sinD = 0;
    double cosD = 1;
    dvec3 u{0.0};
    bool hasDir = false;
};

Dist distanceTo(const dvec3& n, const dvec3& v) {
    Dist r;
    r.cosD = glm::dot(n, v);
    r.sinD = glm::length(glm::cross(n, v));
    r.d = std::atan2(r.sinD, r.cosD);
    const dvec3 w = r.cosD * n - v;
    const double wl = glm::length(w);
    if (wl > 1e-12) {
        r.u = w / wl;
        r.hasDir = true;
    }
    return r;
}

// Energy, Riemannian gradient (tangent at n) and Riemannian Hessian (3x3, acting on the tangent
// plane) of a sum of terms h(D) with D a great-circle distance. For h(D):
//   grad = h'(D) u,  Hess = h''(D) u u^T + h'(D) cot(D) (P_n - u u^T).
struct Eval {
    double e = 0;
    dvec3 g{0.0};
    dmat3 h{0.0};
};

struct Problem {
    dvec3 a{0.0};   // hinge axis, unit (valid when ws > 0)
    double ws = 0;  // straightness weight
    dvec3 vc{0.0};
    dvec3 vp{0.0};
    double inv1 = 0, inv2 = 0, inv3 = 0;  // 1 / sigma^2
};

void addTerm(Eval& ev, const Dist& dist, double h, double hp, double hpp, double hpCot,
             const dvec3& n, bool hessian) {
    ev.e += h;
    if (dist.hasDir) {
        ev.g += hp * dist.u;
    }
    if (!hessian) {
        return;
    }
    const dmat3 proj = dmat3(1.0) - outer(n, n);
    if (dist.hasDir) {
        const dmat3 uu = outer(dist.u, dist.u);
        ev.h += hpp * uu + hpCot * (proj - uu);
    } else {
        ev.h += hpp * proj;
    }
}

// exp(D^2 / 2 sigma^2): the attractors as printed (spec 4.2, kept by 4.4).
void addAttractor(Eval& ev, const dvec3& n, const dvec3& v, double invSigma2, bool hessian) {
    const Dist dist = distanceTo(n, v);
    const double t = std::exp(0.5 * dist.d * dist.d * invSigma2);
    const double hp = t * dist.d * invSigma2;
    const double hpp = t * (invSigma2 + dist.d * dist.d * invSigma2 * invSigma2);
    double hpCot = t * invSigma2;  // limit of h'(D) cot D at D -> 0
    if (dist.sinD > 1e-12) {
        hpCot = hp * dist.cosD / dist.sinD;
    } else if (dist.d > kHalfPi) {
        hpCot = 0;  // antipode: no curvature information, never a minimum
    }
    addTerm(ev, dist, t, hp, hpp, hpCot, n, hessian);
}

// w_s exp(-d_xt^2 / 2 sigma1^2) with d_xt = pi/2 - d_gc(n, a): the corrected repeller (spec 4.4).
void addRepeller(Eval& ev, const dvec3& n, const Problem& p, bool hessian) {
    if (p.ws <= 0) {
        return;
    }
    const Dist dist = distanceTo(n, p.a);
    const double y = kHalfPi - dist.d;
    const double t = p.ws * std::exp(-0.5 * y * y * p.inv1);
    const double hp = t * y * p.inv1;
    const double hpp = t * (y * y * p.inv1 * p.inv1 - p.inv1);
    const double hpCot = dist.sinD > 1e-12 ? hp * dist.cosD / dist.sinD : 0.0;
    addTerm(ev, dist, t, hp, hpp, hpCot, n, hessian);
}

Eval evaluate(const dvec3& n, const Problem& p, bool hessian) {
    Eval ev;
    addRepeller(ev, n, p, hessian);
    addAttractor(ev, n, p.vc, p.inv2, hessian);
    addAttractor(ev, n, p.vp, p.inv3, hessian);
    return ev;
}

dvec3 expMap(const dvec3& n, const dvec3& v) {
    const double len = glm::length(v);
    if (len <= 0) {
        return n;
    }
    return glm::normalize(std::cos(len) * n + std::sin(len) * (v / len));
}

// An orthonormal basis (t1, t2) of the tangent plane at unit n.
void tangentBasis(const dvec3& n, dvec3& t1, dvec3& t2) {
    const dvec3 ab = glm::abs(n);
    const dvec3 axis = ab.x <= ab.y && ab.x <= ab.z ? dvec3(1, 0, 0)
                       : ab.y <= ab.z               ? dvec3(0, 1, 0)
                                                    : dvec3(0, 0, 1);
    t1 = glm::normalize(axis - glm::dot(axis, n) * n);
    t2 = glm::cross(n, t1);
}

struct Descent {
    dvec3 n{0.0};
    double e = 0;
    double gradNorm = 0;
    int iterations = 0;
};

// Riemannian descent from one start (spec 4.7.2): a Newton step in the tangent plane where the
// Hessian is positive definite, else the normalized gradient step of length lambda_0; Armijo
// backtracking by halving in both cases.
Descent descend(const dvec3& start, const Problem& p, const PlaneParams& params) {
    Descent out;
    dvec3 n = start;
    Eval ev = evaluate(n, p, params.newton);
    int it = 0;
    for (; it < params.maxIterations; ++it) {
        const double gnorm = glm::length(ev.g);
        if (gnorm < kGradTol) {
            break;
        }
        dvec3 dir = -(kStep0 / gnorm) * ev.g;
        if (params.newton) {
            dvec3 t1, t2;
            tangentBasis(n, t1, t2);
            const double g1 = glm::dot(ev.g, t1), g2 = glm::dot(ev.g, t2);
            const dvec3 ht1 = ev.h * t1, ht2 = ev.h * t2;
            const double h11 = glm::dot(t1, ht1), h22 = glm::dot(t2, ht2);
            const double h12 = 0.5 * (glm::dot(t1, ht2) + glm::dot(t2, ht1));
            const double det = h11 * h22 - h12 * h12;
            if (h11 > 0 && h22 > 0 && det > 1e-12 * (h11 * h11 + h22 * h22)) {
                const double x1 = -(h22 * g1 - h12 * g2) / det;
                const double x2 = -(-h12 * g1 + h11 * g2) / det;
                dir = x1 * t1 + x2 * t2;
                const double len = glm::length(dir);
                if (len > kStep0) {
                    dir *= kStep0 / len;
                }
            }
        }
        double slope = glm::dot(ev.g, dir);
        if (!(slope < 0)) {
            dir = -(kStep0 / gnorm) * ev.g;
            slope = glm::dot(ev.g, dir);
        }
        const double dirLen = glm::length(dir);
        double lambda = 1.0;
        bool accepted = false;
        dvec3 candidate = n;
        while (lambda * dirLen >= kMinStep) {
            candidate = expMap(n, lambda * dir);
            const double e = evaluate(candidate, p, false).e;
            if (e <= ev.e + kArmijo * lambda * slope) {
                accepted = true;
                break;
            }
            lambda *= 0.5;
        }
        if (!accepted) {
            break;
        }
        n = candidate;
        ev = evaluate(n, p, params.newton);
    }
    out.n = n;
    out.e = ev.e;
    out.gradNorm = glm::length(ev.g);
    out.iterations = it;
    return out;
}

// The step in frames of PlaneParams::frameTime (1 when dt is not given).
double frames(const PlaneInput& in, const PlaneParams& params) {
    return in.dt > 0 && params.frameTime > 0 ? in.dt / params.frameTime : 1.0;
}

Problem makeProblem(const PlaneInput& in, const PlaneParams& params) {
    Problem p;
    const dvec3 cr = glm::cross(in.upper, in.lower);
    const double crl = glm::length(cr);
    if (crl > 0) {
        p.a = cr / crl;
        p.ws = straightnessWeight(in.upper, in.lower);
    }
    p.vc = in.vc;
    p.vp = in.vp;
    p.inv1 = 1.0 / (params.sigma1 * params.sigma1);
    p.inv2 = 1.0 / (params.sigma2 * params.sigma2);
    p.inv3 = 1.0 / (params.sigma3 * params.sigma3 * frames(in, params));
    return p;
}

}  // namespace

double straightnessWeight(const dvec3& upper, const dvec3& lower) {
    const double lu = glm::length(upper), ll = glm::length(lower);
    if (!(lu > 0 && ll > 0)) {
        return 0;
    }
    return std::max(0.0, 1.0 - std::abs(glm::dot(upper, lower)) / (lu * ll));
}

double crossTrack(const dvec3& n, const dvec3& upper, const dvec3& lower) {
    const dvec3 cr = glm::cross(upper, lower);
    const double crl = glm::length(cr);
    if (!(crl > 0)) {
        return 0;
    }
    return std::asin(std::clamp(glm::dot(n, cr / crl), -1.0, 1.0));
}

double sphereDistance(const dvec3& a, const dvec3& b) {
    return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

dvec3 slerpToward(const dvec3& from, const dvec3& to, double step) {
    const double d = sphereDistance(from, to);
    if (d <= step) {
        return to;
    }
    dvec3 axis = glm::cross(from, to);
    double al = glm::length(axis);
    if (al < 1e-12) {  // antipodal: any great circle through both
        dvec3 t1, t2;
        tangentBasis(from, t1, t2);
        axis = glm::cross(from, t1);
        al = glm::length(axis);
    }
    axis /= al;
    return glm::normalize(std::cos(step) * from + std::sin(step) * glm::cross(axis, from));
}

PlaneEnergy planeEnergy(const dvec3& n, const PlaneInput& in, const PlaneParams& params) {
    const Eval ev = evaluate(n, makeProblem(in, params), false);
    return {ev.e, ev.g};
}

PlaneSolution solvePlane(const PlaneInput& in, const PlaneParams& params) {
    PlaneSolution out;
    const dvec3 vc = in.vc;
    if (!finite(in.upper) || !finite(in.lower) || !finite(in.vc) || !finite(in.vp)) {
        out.n = finite(vc) ? vc : dvec3(0, 0, 1);
        out.exit = PlaneExit::Straight;
        return out;
    }
    const Problem p = makeProblem(in, params);
    const double lu = glm::length(in.upper), ll = glm::length(in.lower);
    const double crl = glm::length(glm::cross(in.upper, in.lower));

    // Spec 4.6: straight limbs and hinge axes near v_c keep (or relax toward) the character plane.
    PlaneExit exit = PlaneExit::Solved;
    if (!(crl >= 1e-6 * lu * ll && crl > 0) || p.ws < 1e-3) {
        exit = PlaneExit::Straight;
    } else if (std::abs(std::asin(std::clamp(glm::dot(vc, p.a), -1.0, 1.0))) >= params.earlyOut) {
        exit = PlaneExit::FarFromCircle;
    }
    if (exit != PlaneExit::Solved) {
        out.exit = exit;
        const double relax = params.relaxStep * frames(in, params);
        out.n = sphereDistance(in.vp, vc) <= relax ? vc : slerpToward(in.vp, vc, relax);
        const Eval ev = evaluate(out.n, p, false);
        out.energy = ev.e;
        out.gradNorm = glm::length(ev.g);
        return out;
    }

    // Spec 4.7.1: v_p, v_c and v_c moved by +-sigma1/2 along the direction of the hinge axis.
    const dvec3 ta0 = p.a - glm::dot(p.a, vc) * vc;
    const double tal = glm::length(ta0);
    std::array<dvec3, 4> starts{in.vp, vc, vc, vc};
    int startCount = 2;
    if (tal > 1e-12) {
        const dvec3 ta = ta0 / tal;
        const double delta = 0.5 * params.sigma1;
        starts[2] = expMap(vc, delta * ta);
        starts[3] = expMap(vc, -delta * ta);
        startCount = 4;
    }
    Descent best;
    int bestIndex = -1;
    double bestDp = 0;
    int iterations = 0;
    for (int i = 0; i < startCount; ++i) {
        const auto si = static_cast<std::size_t>(i);
        // A start equal to an earlier one would give the same descent.
        bool duplicate = false;
        for (std::size_t j = 0; j < si; ++j) {
            duplicate = duplicate || starts[j] == starts[si];
        }
        if (duplicate) {
            continue;
        }
        const Descent d = descend(starts[si], p, params);
        iterations += d.iterations;
        const double dp = sphereDistance(d.n, in.vp);
        // Spec 4.7.3: lowest energy; ties go to the one nearer v_p, then to list order.
        const bool better = bestIndex < 0 || d.e < best.e - kTieEnergy ||
                            (std::abs(d.e - best.e) <= kTieEnergy && dp < bestDp);
        if (better) {
            best = d;
            bestIndex = i;
            bestDp = dp;
        }
    }
    dvec3 n = best.n;
    if (params.slewLimit > 0 && sphereDistance(n, in.vp) > params.slewLimit) {
        n = slerpToward(in.vp, n, params.slewStep);
    }
    if (glm::dot(n, vc) < 0) {
        n = -n;
    }
    out.optimum = n;
    if (params.turnRate > 0 && in.dt > 0) {
        const dvec3 slow = slerpToward(in.vp, n, params.turnRate * in.dt);
        const double sinCone = std::sin(params.flailCone);
        const auto nearNormal = [&](const dvec3& v, double len) {
            return glm::length(glm::cross(v, slow)) < sinCone * len;  // |sin(v, slow)| < sin cone
        };
        if (slow != n && !nearNormal(in.upper, lu) && !nearNormal(in.lower, ll)) {
            n = slow;
            out.limited = true;
        }
    }
    const Eval ev = evaluate(n, p, false);
    out.n = n;
    out.exit = PlaneExit::Solved;
    out.energy = ev.e;
    out.gradNorm = glm::length(ev.g);
    out.start = bestIndex;
    out.iterations = iterations;
    return out;
}

PlaneBasis planeBasis(const dvec3& vc, const dvec3& s, const dvec3& n) {
    const dvec3 up = glm::cross(vc, s);
    const dvec3 axis = glm::cross(vc, n);
    const double sinPhi = glm::length(axis);
    const double cosPhi = glm::dot(vc, n);
    if (sinPhi < 1e-15) {
        return {s, up};
    }
    const dvec3 k = axis / sinPhi;
    const auto rotate = [&](const dvec3& v) {
        return v * cosPhi + glm::cross(k, v) * sinPhi + k * (glm::dot(k, v) * (1.0 - cosPhi));
    };
    return {rotate(s), rotate(up)};
}

}  // namespace puppet::retarget
