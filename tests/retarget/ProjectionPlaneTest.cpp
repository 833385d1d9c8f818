// Projection-plane optimization (spec 4; properties P1-P4 of spec 6) on the designed degenerate
// motions M1/M2 of spec 4.9 and on random smooth arm motions.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <puppet/retarget/ProjectionPlane.hpp>

#include "Synthetic.hpp"

namespace puppet::retarget {
namespace {

using glm::dvec3;
constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180;
const dvec3 kVc{0, 0, 1};
const dvec3 kS{1, 0, 0};  // s = r x y for r = -Z

double wrap(double a) {
    while (a > kPi) {
        a -= 2 * kPi;
    }
    while (a <= -kPi) {
        a += 2 * kPi;
    }
    return a;
}

double percentile(std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    const double pos = q * static_cast<double>(v.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(pos));
    const auto hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

struct Limb3 {
    dvec3 upper, lower;
};

// Runs a limb motion through the plane solver (or the single plane v_c) and projects both bones
// as the retargeter does (spec 3.5, 4.8).
struct Track {
    std::vector<double> alpha[2];  // upper, lower 2D angles
    std::vector<dvec3> dir[2];     // 3D bone directions
    std::vector<dvec3> n;
    std::vector<PlaneSolution> solutions;
};

// dt > 0 turns on the planes' turn limit (PlaneParams::turnRate) with frames dt seconds apart.
Track run(const std::vector<Limb3>& motion, bool optimize, const PlaneParams& params = {},
          double dt = 0) {
    Track t;
    dvec3 vp = kVc;
    double prev[2] = {0, 0};
    for (std::size_t i = 0; i < motion.size(); ++i) {
        PlaneSolution sol;
        sol.n = kVc;
        if (optimize) {
            sol = solvePlane(
                {motion[i].upper, motion[i].lower, kVc, i == 0 ? kVc : vp, i == 0 ? 0.0 : dt},
                params);
        }
        vp = sol.n;
        const PlaneBasis b = planeBasis(kVc, kS, sol.n);
        const dvec3 bones[2] = {motion[i].upper, motion[i].lower};
        for (int k = 0; k < 2; ++k) {
            const double px = glm::dot(bones[k], b.e1), py = glm::dot(bones[k], b.e2);
            double a = prev[k];
            if (std::hypot(px, py) >= 1e-3 * glm::length(bones[k])) {
                a = std::atan2(py, px);
            }
            prev[k] = a;
            t.alpha[k].push_back(a);
            t.dir[k].push_back(glm::normalize(bones[k]));
        }
        t.n.push_back(sol.n);
        t.solutions.push_back(sol);
    }
    return t;
}

struct Flail {
    double max = 0, p99 = 0, damp = 0;
};

// Spec 6 "Flailing and dampening" for one bone of a track.
Flail flailing(const Track& t, int bone) {
    std::vector<double> da;
    int moving = 0, damped = 0;
    for (std::size_t i = 1; i < t.alpha[bone].size(); ++i) {
        const double a = std::abs(wrap(t.alpha[bone][i] - t.alpha[bone][i - 1]));
        const double b = sphereDistance(t.dir[bone][i], t.dir[bone][i - 1]);
        da.push_back(a);
        if (b > 1e-4) {
            ++moving;
            damped += a < 0.1 * b ? 1 : 0;
        }
    }
    Flail f;
    for (double a : da) {
        f.max = std::max(f.max, a);
    }
    f.p99 = percentile(da, 0.99);
    f.damp = moving > 0 ? static_cast<double>(damped) / moving : 0;
    return f;
}

// M1 (spec 4.9): upper arm straight down, the forearm curls toward the camera in the view
// plane, phi 0 -> 150 degrees over 300 frames; v_c = +Z.
std::vector<Limb3> motionM1(double yaw = 0) {
    std::vector<Limb3> m;
    const double c = std::cos(yaw), s = std::sin(yaw);
    const auto rot = [&](const dvec3& v) {
        return dvec3(c * v.x + s * v.z, v.y, -s * v.x + c * v.z);
    };
    for (int i = 0; i < 300; ++i) {
        const double phi = 150 * kDeg * i / 299.0;
        m.push_back({rot({0, -1, 0}), rot({0, -std::cos(phi), std::sin(phi)})});
    }
    return m;
}

double bendDegrees(const Limb3& l) {
    return sphereDistance(glm::normalize(l.upper), glm::normalize(l.lower)) / kDeg;
}

TEST(ProjectionPlane, GradientMatchesFiniteDifferences) {
    testing::Random rng(7);
    const PlaneParams params;
    for (int trial = 0; trial < 200; ++trial) {
        const auto randomUnit = [&] {
            const double z = rng.uniform(-1, 1), a = rng.uniform(0, 2 * kPi);
            const double r = std::sqrt(1 - z * z);
            return dvec3(r * std::cos(a), r * std::sin(a), z);
        };
        PlaneInput in{randomUnit(), randomUnit(), kVc, glm::normalize(kVc + 0.3 * randomUnit())};
        dvec3 n = glm::normalize(kVc + 0.8 * randomUnit());
        const PlaneEnergy e = planeEnergy(n, in, params);
        EXPECT_NEAR(glm::dot(e.gradient, n), 0, 1e-12) << "the gradient is tangent";
        dvec3 t1 = glm::normalize(glm::cross(n, dvec3(0.3, 0.5, 0.8)));
        dvec3 t2 = glm::cross(n, t1);
        for (const dvec3& t : {t1, t2}) {
            const double h = 1e-6;
            const double ep = planeEnergy(std::cos(h) * n + std::sin(h) * t, in, params).value;
            const double em = planeEnergy(std::cos(h) * n - std::sin(h) * t, in, params).value;
            EXPECT_NEAR((ep - em) / (2 * h), glm::dot(e.gradient, t),
                        1e-6 * (1 + std::abs(e.value)));
        }
    }
}

TEST(ProjectionPlane, RepellerHasTheCorrectedSign) {
    // On the great circle the repeller is largest; at the hinge axis it has decayed (spec 4.3).
    PlaneInput in{{0, -1, 0}, {0, 0, 1}, kVc, kVc};  // hinge axis -X; v_c on the circle
    PlaneParams params;
    const double onCircle = planeEnergy(kVc, in, params).value;
    in.vc = in.vp = dvec3(-1, 0, 0);
    const double atAxis = planeEnergy(in.vc, in, params).value;
    EXPECT_NEAR(onCircle, 1.0 + 1.0 + 1.0, 1e-12) << "w_s = 1 at a right angle, d = 0";
    EXPECT_NEAR(atAxis, 1.0 + 1.0 + std::exp(-(kPi / 2) * (kPi / 2) / (2 * 0.09)), 1e-12);
}

// P3 on many random limb configurations. Every other trial is a 60 fps step (dt > 0), so the
// turn limit (PlaneParams::turnRate) takes part: where it holds n short of the optimum, n is no
// minimum and only the optimum before the limit is checked for stationarity.
TEST(ProjectionPlane, SolutionsAreUnitFacingTheCameraAndStationaryMinima) {
    testing::Random rng(11);
    const PlaneParams params;
    int solved = 0, limited = 0;
    for (int trial = 0; trial < 2000; ++trial) {
        const auto randomUnit = [&] {
            const double z = rng.uniform(-1, 1), a = rng.uniform(0, 2 * kPi);
            const double r = std::sqrt(1 - z * z);
            return dvec3(r * std::cos(a), r * std::sin(a), z);
        };
        const dvec3 vp = glm::normalize(kVc + rng.uniform(0, 0.8) * randomUnit());
        const PlaneInput in{randomUnit() * rng.uniform(0.2, 0.5),
                            randomUnit() * rng.uniform(0.2, 0.5), kVc, vp,
                            trial % 2 == 1 ? 1.0 / 60 : 0.0};
        const PlaneSolution s = solvePlane(in, params);
        EXPECT_NEAR(glm::length(s.n), 1.0, 1e-12);
        EXPECT_GT(glm::dot(s.n, kVc), 0);
        if (s.exit == PlaneExit::Solved && s.limited) {
            ++limited;
            EXPECT_NE(in.dt, 0.0) << "no turn limit without a step time";
            // Held short: n lies turnRate dt from v_p toward the optimum, which is stationary.
            EXPECT_NEAR(sphereDistance(s.n, vp), params.turnRate * in.dt, 1e-9)
                << "trial " << trial;
            EXPECT_LT(glm::length(planeEnergy(s.optimum, in, params).gradient), 1e-6)
                << "trial " << trial;
        } else if (s.exit == PlaneExit::Solved) {
            ++solved;
            const double e = planeEnergy(s.n, in, params).value;
            EXPECT_LE(e, planeEnergy(kVc, in, params).value + 1e-12);
            EXPECT_LE(e, planeEnergy(vp, in, params).value + 1e-12);
            EXPECT_LT(s.gradNorm, 1e-6) << "trial " << trial;
            // P3 measured here, not taken from the solver's own report: the Riemannian gradient
            // of the cost (spec 4.4) at the returned n.
            EXPECT_LT(glm::length(planeEnergy(s.n, in, params).gradient), 1e-6)
                << "trial " << trial;
        } else {
            EXPECT_EQ(s.start, -1);
        }
    }
    EXPECT_GT(solved, 500) << "the descent ran on a good share of the cases";
    EXPECT_GT(limited, 0) << "the turn limit held some 60 fps steps";
    RecordProperty("turn_limited", limited);
}

TEST(ProjectionPlane, EarlyOutReturnsExactlyTheCharacterNormal) {
    const PlaneParams params;
    // Hinge axis along v_c: the limb bends in the character plane (|d_xt| = 90 degrees).
    PlaneInput in{{0, -1, 0}, {1, -1, 0}, kVc, kVc};
    PlaneSolution s = solvePlane(in, params);
    EXPECT_EQ(s.exit, PlaneExit::FarFromCircle);
    EXPECT_EQ(s.n, kVc);
    // v_p 1 degree away: still snaps to v_c.
    in.vp = glm::normalize(dvec3(std::sin(kDeg), 0, std::cos(kDeg)));
    EXPECT_EQ(solvePlane(in, params).n, kVc);
    // v_p 10 degrees away: relaxes by exactly 2 degrees toward v_c.
    in.vp = dvec3(std::sin(10 * kDeg), 0, std::cos(10 * kDeg));
    s = solvePlane(in, params);
    EXPECT_NEAR(sphereDistance(s.n, kVc), 8 * kDeg, 1e-12);
    EXPECT_NEAR(sphereDistance(s.n, in.vp), 2 * kDeg, 1e-12);
    // A straight limb takes the early-out too.
    in = {{0, -1, 0}, {0, -2, 1e-9}, kVc, kVc};
    s = solvePlane(in, params);
    EXPECT_EQ(s.exit, PlaneExit::Straight);
    EXPECT_EQ(s.n, kVc);
    // Just under the threshold tau the descent runs.
    const double tilt = params.earlyOut - 1e-3;  // hinge axis at 90 - tilt degrees from v_c
    const dvec3 a(-std::cos(tilt), 0, std::sin(tilt));
    const dvec3 u(0, -1, 0);
    in = {u, glm::normalize(glm::cross(a, u) + u), kVc, kVc};
    EXPECT_NEAR(std::abs(crossTrack(kVc, in.upper, in.lower)), tilt, 1e-9);
    EXPECT_EQ(solvePlane(in, params).exit, PlaneExit::Solved);
}

// sigma3 and the relax step are per 1/60 s frame: a step of dt seconds scales them, so two
// steps of 1/120 s relax as far as one of 1/60 s, and the v_p attractor is as stiff per second.
TEST(ProjectionPlane, PerFrameParametersFollowTheStepTime) {
    const PlaneParams params;
    PlaneInput in{{0, -1, 0}, {1, -1, 0}, kVc, dvec3(std::sin(10 * kDeg), 0, std::cos(10 * kDeg))};
    in.dt = 1.0 / 120;
    const dvec3 half = solvePlane(in, params).n;
    EXPECT_NEAR(sphereDistance(half, in.vp), 1 * kDeg, 1e-12);
    in.vp = half;
    EXPECT_NEAR(sphereDistance(solvePlane(in, params).n, kVc), 8 * kDeg, 1e-12);
    in.vp = dvec3(std::sin(10 * kDeg), 0, std::cos(10 * kDeg));
    in.dt = 1.0 / 30;
    EXPECT_NEAR(sphereDistance(solvePlane(in, params).n, kVc), 6 * kDeg, 1e-12);
    // The attractor: at 1/120 s, exp(d^2 / (2 sigma3^2 / 2)) is exp(d^2 / 2 sigma3^2) squared.
    const dvec3 n = glm::normalize(dvec3(0.3, 0.1, 1));
    PlaneInput bent{{0, -1, 0}, {0, -1, 1}, kVc, kVc};  // v_c = v_p: their terms are one function
    const double e60 = planeEnergy(n, bent, params).value;
    bent.dt = 1.0 / 120;
    const double e120 = planeEnergy(n, bent, params).value;
    bent.dt = 0;
    PlaneParams stiff = params;
    stiff.sigma3 = params.sigma3 / std::sqrt(2.0);
    EXPECT_NEAR(e120, planeEnergy(n, bent, stiff).value, 1e-12);
    EXPECT_GT(e120, e60);
}

TEST(ProjectionPlane, NonFiniteInputKeepsTheCharacterPlane) {
    const double nan = std::nan("");
    const PlaneSolution s = solvePlane({{nan, 0, 0}, {0, 1, 0}, kVc, kVc}, {});
    EXPECT_EQ(s.n, kVc);
}

TEST(ProjectionPlane, Deterministic) {
    const auto m = motionM1(0.3);
    const Track a = run(m, true), b = run(m, true);
    for (std::size_t i = 0; i < m.size(); ++i) {
        ASSERT_EQ(a.n[i], b.n[i]) << "frame " << i;
    }
}

// P1 and P4 on M1; the escape condition of spec 4.5.
TEST(ProjectionPlane, M1EscapesAtThePredictedBendAndStopsTheFlip) {
    const auto m = motionM1();
    const Track single = run(m, false), opt = run(m, true);
    const Flail fs = flailing(single, 1), fo = flailing(opt, 1);
    EXPECT_NEAR(fs.max, kPi, 1e-6) << "the forearm flips through the plane normal";
    EXPECT_GT(fs.damp, 0.95);
    EXPECT_LE(fo.max, fs.max / 5) << "P1 F_max";
    EXPECT_LE(fo.damp, 0.5 * fs.damp) << "P1 dampening";
    // P4: n leaves v_c iff w_s > w* = sigma1^2 (1/sigma2^2 + 1/sigma3^2).
    const PlaneParams p;
    const double wStar =
        p.sigma1 * p.sigma1 * (1 / (p.sigma2 * p.sigma2) + 1 / (p.sigma3 * p.sigma3));
    const double predicted = std::acos(1 - wStar) / kDeg;
    EXPECT_NEAR(predicted, 50.8, 0.05);
    int onset = -1;
    for (std::size_t i = 0; i < m.size(); ++i) {
        const double ws = straightnessWeight(m[i].upper, m[i].lower);
        const double dev = sphereDistance(opt.n[i], kVc);
        if (onset < 0 && dev > 1e-3) {
            onset = static_cast<int>(i);
        }
        if (ws > wStar) {
            break;  // past 129 degrees w_s falls again and n returns gradually (v_p holds it)
        }
        EXPECT_LT(dev, 1e-6) << "below the threshold n stays at v_c (frame " << i << ")";
    }
    ASSERT_GE(onset, 0) << "n never escaped";
    EXPECT_NEAR(bendDegrees(m[static_cast<std::size_t>(onset)]), predicted, 2.0);
    double maxDev = 0;
    for (const auto& n : opt.n) {
        maxDev = std::max(maxDev, sphereDistance(n, kVc));
    }
    EXPECT_GT(maxDev, 15 * kDeg);
    EXPECT_LT(maxDev, 60 * kDeg) << "twisted perspective is not abused";
}

TEST(ProjectionPlane, M2FlailsLessThanTheSinglePlane) {
    const auto m = motionM1(10 * kDeg);
    const Flail fs = flailing(run(m, false), 1), fo = flailing(run(m, true), 1);
    EXPECT_LT(fo.p99, fs.p99) << "P1 on M2";
}

TEST(ProjectionPlane, EscapeNeedsBothPlusMinusStarts) {
    // With the descent started only at v_p = v_c (a saddle on M1), n never leaves v_c: the
    // reason for the +-t_a starts (spec 4.7.1). Emulate by checking the saddle's gradient.
    const auto m = motionM1();
    const Limb3& bent = m[250];  // ~125 degrees of bend, w_s > w*
    const PlaneInput in{bent.upper, bent.lower, kVc, kVc};
    EXPECT_LT(glm::length(planeEnergy(kVc, in, {}).gradient), 1e-12);
    const PlaneSolution s = solvePlane(in, {});
    EXPECT_GE(s.start, 2) << "a +-t_a start wins";
    EXPECT_LT(s.energy, planeEnergy(kVc, in, {}).value - 1e-3);
}

// A random smooth arm with a hinge elbow, 20 s at 60 fps: the upper arm wanders over the sphere,
// the hinge axis twists about it and the elbow bends between 0 and 140 degrees.
std::vector<Limb3> randomArmMotion(std::uint64_t seed) {
    testing::Random rng(seed);
    double ph[2][3][3], fr[2][3][3], am[2][3][3];
    for (int b = 0; b < 2; ++b) {
        for (int c = 0; c < 3; ++c) {
            for (int k = 0; k < 3; ++k) {
                ph[b][c][k] = rng.uniform(0, 2 * kPi);
                fr[b][c][k] = rng.uniform(0.05, 0.6);  // rad/s of the fundamental
                am[b][c][k] = rng.uniform(0.2, 1.0) / (k + 1);
            }
        }
    }
    const auto wave = [&](int b, int c, double t) {
        double v = 0;
        for (int k = 0; k < 3; ++k) {
            v += am[b][c][k] * std::sin(fr[b][c][k] * t * (k + 1) + ph[b][c][k]);
        }
        return v;
    };
    std::vector<Limb3> m;
    for (int i = 0; i < 1200; ++i) {
        const double t = i / 60.0;
        const dvec3 up = glm::normalize(dvec3(wave(0, 0, t), wave(0, 1, t) - 0.5, wave(0, 2, t)));
        const dvec3 ref = std::abs(up.y) < 0.9 ? dvec3(0, 1, 0) : dvec3(1, 0, 0);
        const dvec3 h0 = glm::normalize(glm::cross(up, ref));
        const double twist = 1.5 * wave(1, 0, t);
        const dvec3 hinge = std::cos(twist) * h0 + std::sin(twist) * glm::cross(up, h0);
        const double bend = 70 * kDeg * (1 + std::clamp(wave(1, 1, t), -1.0, 1.0));
        const dvec3 fore = std::cos(bend) * up + std::sin(bend) * glm::cross(hinge, up);
        m.push_back({0.3 * up, 0.28 * fore});
    }
    return m;
}

// P2: on generic smooth motion the p99 of the per-frame 2D angle change is lower with the plane
// optimization (F_max is reported, not asserted: spec 4.9).
TEST(ProjectionPlane, RandomSmoothArmMotionsFlailLessAtP99) {
    std::vector<double> pooled[2];  // optimized, single plane: both bones, all motions
    double meanP99[2] = {0, 0};
    for (int motion = 0; motion < 12; ++motion) {
        const auto m = randomArmMotion(1000 + static_cast<std::uint64_t>(motion));
        const Track tracks[2] = {run(m, true), run(m, false)};
        for (int k = 0; k < 2; ++k) {
            std::vector<double> mine;
            for (int b = 0; b < 2; ++b) {
                for (std::size_t i = 1; i < tracks[k].alpha[b].size(); ++i) {
                    mine.push_back(
                        std::abs(wrap(tracks[k].alpha[b][i] - tracks[k].alpha[b][i - 1])));
                }
            }
            meanP99[k] += percentile(mine, 0.99) / 12;
            pooled[k].insert(pooled[k].end(), mine.begin(), mine.end());
        }
        RecordProperty(
            "motion" + std::to_string(motion) + "_fmax_opt_single",
            std::to_string(std::max(flailing(tracks[0], 0).max, flailing(tracks[0], 1).max)) + " " +
                std::to_string(std::max(flailing(tracks[1], 0).max, flailing(tracks[1], 1).max)));
    }
    const double p99Opt = percentile(pooled[0], 0.99), p99Single = percentile(pooled[1], 0.99);
    RecordProperty("p99_opt", std::to_string(p99Opt));
    RecordProperty("p99_single", std::to_string(p99Single));
    EXPECT_LT(p99Opt, p99Single);
    EXPECT_LT(meanP99[0], 0.9 * meanP99[1]) << "mean per-motion p99";
}

// The turn limit: an escape that needs no haste is spread over frames at turnRate, and the
// optimum it heads for is the unlimited one.
TEST(ProjectionPlane, TurnLimitSpreadsAnEscapeAtTheRate) {
    const auto m = motionM1();
    const Limb3& bent = m[250];  // 125 degrees of bend, the forearm 35 degrees from v_c
    const PlaneParams params;
    const double dt = 1.0 / 60, step = params.turnRate * dt;
    // Held still, the unlimited planes settle where n is the optimum for v_p = n.
    dvec3 settled = kVc;
    for (int i = 0; i < 300; ++i) {
        settled = solvePlane({bent.upper, bent.lower, kVc, settled}, params).n;
    }
    ASSERT_GT(sphereDistance(settled, kVc), 10 * step) << "the escape is many steps long";
    dvec3 vp = kVc;
    int limitedFrames = 0;
    for (int frame = 0; frame < 300; ++frame) {
        const PlaneSolution s = solvePlane({bent.upper, bent.lower, kVc, vp, dt}, params);
        EXPECT_NEAR(glm::length(s.n), 1, 1e-12);
        EXPECT_GT(glm::dot(s.n, kVc), 0);
        if (s.limited) {
            EXPECT_NEAR(sphereDistance(s.n, vp), step, 1e-12) << "frame " << frame;
            EXPECT_GT(sphereDistance(s.optimum, vp), step);
            ++limitedFrames;
        } else {
            EXPECT_LT(sphereDistance(s.n, s.optimum), 1e-12);
        }
        vp = s.n;
    }
    EXPECT_LT(sphereDistance(vp, settled), 1e-6) << "the same place, reached later";
    EXPECT_GE(limitedFrames, static_cast<int>(sphereDistance(kVc, settled) / step) - 1);
    // dt = 0 (and turnRate = 0) are the unlimited solver.
    const PlaneSolution free = solvePlane({bent.upper, bent.lower, kVc, kVc}, params);
    const PlaneSolution zero = solvePlane({bent.upper, bent.lower, kVc, kVc, 0}, params);
    EXPECT_EQ(zero.n, free.n);
    EXPECT_FALSE(zero.limited);
    PlaneParams off;
    off.turnRate = 0;
    EXPECT_EQ(solvePlane({bent.upper, bent.lower, kVc, kVc, dt}, off).n, free.n);
}

TEST(ProjectionPlane, TurnLimitLetsGoWhenABonePointsAlongTheNormal) {
    // The M1 forearm at 75 degrees of bend points 15 degrees from v_c, inside the default
    // 20-degree cone: n goes to the optimum at once. With a 10-degree cone it is limited.
    const auto m = motionM1();
    const Limb3& bent = m[150];
    PlaneParams params;
    const double dt = 1.0 / 60;
    const PlaneSolution free = solvePlane({bent.upper, bent.lower, kVc, kVc}, params);
    ASSERT_GT(sphereDistance(free.n, kVc), 10 * kDeg) << "the bend escapes";
    const PlaneSolution wide = solvePlane({bent.upper, bent.lower, kVc, kVc, dt}, params);
    EXPECT_FALSE(wide.limited);
    EXPECT_EQ(wide.n, free.n);
    params.flailCone = 10 * kDeg;
    const PlaneSolution narrow = solvePlane({bent.upper, bent.lower, kVc, kVc, dt}, params);
    EXPECT_TRUE(narrow.limited);
    EXPECT_NEAR(sphereDistance(narrow.n, kVc), params.turnRate * dt, 1e-12);
}

// With the turn limit at 60 fps the random arms keep the optimization's p99 gain (and more: a
// fast-turning plane shows as motion of its own), and M1 still stops its flip.
TEST(ProjectionPlane, TurnLimitKeepsTheGains) {
    const double dt = 1.0 / 60;
    std::vector<double> pooled[3];  // limited, unlimited, single
    for (int motion = 0; motion < 12; ++motion) {
        const auto m = randomArmMotion(1000 + static_cast<std::uint64_t>(motion));
        const Track tracks[3] = {run(m, true, {}, dt), run(m, true), run(m, false)};
        for (int k = 0; k < 3; ++k) {
            for (int b = 0; b < 2; ++b) {
                for (std::size_t i = 1; i < tracks[k].alpha[b].size(); ++i) {
                    pooled[k].push_back(
                        std::abs(wrap(tracks[k].alpha[b][i] - tracks[k].alpha[b][i - 1])));
                }
            }
        }
    }
    const double limited = percentile(pooled[0], 0.99), unlimited = percentile(pooled[1], 0.99),
                 single = percentile(pooled[2], 0.99);
    RecordProperty("p99_limited_unlimited_single", std::to_string(limited) + " " +
                                                       std::to_string(unlimited) + " " +
                                                       std::to_string(single));
    EXPECT_LT(limited, unlimited);
    EXPECT_LT(limited, 0.9 * single);

    const auto m1 = motionM1();
    const Flail fs = flailing(run(m1, false), 1), fo = flailing(run(m1, true, {}, dt), 1);
    EXPECT_LE(fo.max, fs.max / 5) << "P1 F_max with the turn limit";
    EXPECT_LE(fo.damp, 0.5 * fs.damp) << "P1 dampening with the turn limit";
}

TEST(ProjectionPlane, BasisIsTheMinimalRotation) {
    const dvec3 n = glm::normalize(dvec3(0.3, 0.2, 1));
    const PlaneBasis b = planeBasis(kVc, kS, n);
    EXPECT_NEAR(glm::dot(b.e1, n), 0, 1e-15);
    EXPECT_NEAR(glm::dot(b.e2, n), 0, 1e-15);
    EXPECT_NEAR(glm::dot(b.e1, b.e2), 0, 1e-15);
    EXPECT_NEAR(glm::dot(glm::cross(b.e1, b.e2), n), 1, 1e-15) << "right-handed like (s, y, v_c)";
    // The rotation axis v_c x n is left fixed.
    const dvec3 k = glm::normalize(glm::cross(kVc, n));
    EXPECT_NEAR(glm::dot(k, kS), glm::dot(k, b.e1), 1e-15);
    EXPECT_NEAR(glm::dot(k, dvec3(0, 1, 0)), glm::dot(k, b.e2), 1e-15);
    const PlaneBasis same = planeBasis(kVc, kS, kVc);
    EXPECT_EQ(same.e1, kS);
    EXPECT_EQ(same.e2, dvec3(0, 1, 0));
}

}  // namespace
}  // namespace puppet::retarget
