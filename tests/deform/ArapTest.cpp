#include <cmath>
#include <random>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <puppet/deform/Arap.hpp>

#include "GridMesh.hpp"

namespace puppet::deform {
namespace {

using testing::Figure;
using testing::TestMesh;

std::vector<glm::dvec2> run(const ArapData& data, const std::vector<glm::dvec2>& targets,
                            ArapStep step = ArapStep::Full) {
    ArapScratch scratch;
    scratch.reserveFor(data);
    std::vector<glm::dvec2> out(data.vertexCount());
    auto s = solve(data, targets, scratch, out, step);
    EXPECT_TRUE(s) << (s ? "" : s.error().message);
    return out;
}

ArapData build(const TestMesh& m) {
    auto data = precompute(m.rest, m.triangles, m.handles);
    EXPECT_TRUE(data) << (data ? "" : data.error().message);
    return data ? std::move(*data) : ArapData{};
}

std::vector<glm::dvec2> handleTargets(const TestMesh& m, const std::vector<glm::dvec2>& v) {
    std::vector<glm::dvec2> t;
    for (auto h : m.handles) {
        t.push_back(v[h]);
    }
    return t;
}

// --- tiny exact meshes (in the spirit of the predecessor's tests/test_arap.py) ----------------

TEST(ArapTiny, OneTriangleFollowsATranslationOfItsTwoHandles) {
    TestMesh m{{{0, 0}, {1, 1}, {2, 0}}, {{0, 2, 1}}, {0, 2}, 1};
    const auto data = build(m);
    const auto out = run(data, {{5, -3}, {7, -3}});
    EXPECT_NEAR(out[1].x, 6, 1e-12);
    EXPECT_NEAR(out[1].y, -2, 1e-12);
}

TEST(ArapTiny, OneTriangleStretchedStep1ScalesStep2KeepsTheRestShape) {
    // Handles 0 and 2 pulled from 2 apart to 4 apart. Step 1 (similarity) doubles the triangle:
    // vertex 1 at (2, 2). Step 2 fits the unrotated rest triangle and minimises
    // |v1 - (1, 1)|^2 + |(4, 0) - v1 - (1, -1)|^2: vertex 1 at (2, 1).
    TestMesh m{{{0, 0}, {1, 1}, {2, 0}}, {{0, 2, 1}}, {0, 2}, 1};
    const auto data = build(m);
    const auto s1 = run(data, {{0, 0}, {4, 0}}, ArapStep::Similarity);
    EXPECT_NEAR(s1[1].x, 2, 1e-12);
    EXPECT_NEAR(s1[1].y, 2, 1e-12);
    const auto out = run(data, {{0, 0}, {4, 0}});
    EXPECT_NEAR(out[1].x, 2, 1e-12);
    EXPECT_NEAR(out[1].y, 1, 1e-12);
    EXPECT_EQ(out[0], glm::dvec2(0, 0));
    EXPECT_EQ(out[2], glm::dvec2(4, 0));
}

TEST(ArapTiny, SquareRotatedByItsDiagonalHandlesRotatesRigidly) {
    // Unit square, handles on one diagonal rotated by 90 degrees about the origin.
    TestMesh m{{{0, 0}, {1, 0}, {1, 1}, {0, 1}}, {{0, 1, 2}, {0, 2, 3}}, {0, 2}, 1};
    const auto data = build(m);
    const auto out = run(data, {{0, 0}, {-1, 1}});
    EXPECT_NEAR(out[1].x, 0, 1e-12);
    EXPECT_NEAR(out[1].y, 1, 1e-12);
    EXPECT_NEAR(out[3].x, -1, 1e-12);
    EXPECT_NEAR(out[3].y, 0, 1e-12);
}

TEST(ArapTiny, SquareSqueezedKeepsItsSymmetry) {
    // Handles 0 and 2 moved towards each other: the free corners stay mirror images across the
    // diagonal (the problem is symmetric) and no triangle flips.
    TestMesh m{{{0, 0}, {1, 0}, {1, 1}, {0, 1}}, {{0, 1, 2}, {0, 2, 3}}, {0, 2}, 1};
    const auto data = build(m);
    const auto out = run(data, {{0, 0}, {0.6, 0.6}});
    EXPECT_NEAR(out[1].x, out[3].y, 1e-12);
    EXPECT_NEAR(out[1].y, out[3].x, 1e-12);
    EXPECT_GT(out[1].x, out[1].y);
    const auto d = testing::distortion(m, out);
    EXPECT_EQ(d.flipped, 0);
}

// --- rejected inputs ----------------------------------------------------------------------

TEST(ArapPrecompute, RejectsBadMeshesWithAReason) {
    const std::vector<glm::dvec2> v{{0, 0}, {1, 0}, {0, 1}, {5, 5}};
    using Tris = std::vector<std::array<std::uint32_t, 3>>;
    using H = std::vector<std::uint32_t>;
    EXPECT_FALSE(precompute(std::span(v).first(3), Tris{{0, 1, 2}}, H{0}));     // one handle
    EXPECT_FALSE(precompute(std::span(v).first(3), Tris{{0, 1, 7}}, H{0, 1}));  // bad index
    EXPECT_FALSE(precompute(std::span(v).first(3), Tris{{0, 1, 1}}, H{0, 1}));  // repeats
    EXPECT_FALSE(precompute(v, Tris{{0, 1, 2}}, H{0, 1}));                      // unused vertex
    EXPECT_FALSE(precompute(std::span(v).first(3), Tris{{0, 1, 2}}, H{0, 0}));  // same handle
    const std::vector<glm::dvec2> flat{{0, 0}, {1, 0}, {2, 0}};
    auto r = precompute(flat, Tris{{0, 1, 2}}, H{0, 2});  // zero area
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("degenerate"), std::string::npos);
    // Two triangles that share nothing, with both handles in one of them.
    const std::vector<glm::dvec2> two{{0, 0}, {1, 0}, {0, 1}, {3, 0}, {4, 0}, {3, 1}};
    auto p = precompute(two, Tris{{0, 1, 2}, {3, 4, 5}}, H{0, 1});
    ASSERT_FALSE(p);
    EXPECT_NE(p.error().message.find("piece"), std::string::npos);
}

TEST(ArapPrecompute, PiecesTouchingAtOneVertexAreHeldSeparately) {
    // A bow-tie: two triangles sharing vertex 2 only. With both handles in the first, the
    // second still turns and scales about vertex 2; counted as one piece, its singular system
    // could factor with a pivot near 1e-15 and fling it at every solve.
    const std::vector<glm::dvec2> v{{0, 0}, {1, 0}, {0.31, 0.99}, {1.27, 2.09}, {0.24, 1.77}};
    using Tris = std::vector<std::array<std::uint32_t, 3>>;
    using H = std::vector<std::uint32_t>;
    const Tris bowtie{{0, 1, 2}, {2, 3, 4}};
    auto r = precompute(v, bowtie, H{0, 1});
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("holds 0 handle(s)"), std::string::npos) << r.error().message;
    // One handle of its own, with the shared vertex held by the first piece: determined.
    auto held = precompute(v, bowtie, H{0, 1, 4});
    ASSERT_TRUE(held) << held.error().message;
    ArapScratch scratch;
    scratch.reserveFor(*held);
    std::vector<glm::dvec2> out(v.size());
    const std::vector<glm::dvec2> targets{v[0], v[1], v[4]};
    ASSERT_TRUE(solve(*held, targets, scratch, out));
    for (std::size_t i = 0; i < v.size(); ++i) {
        EXPECT_NEAR(out[i].x, v[i].x, 1e-9) << i;  // the rest pose is reproduced
        EXPECT_NEAR(out[i].y, v[i].y, 1e-9) << i;
    }
    // A handle at the shared vertex holds both pieces with one more each.
    EXPECT_TRUE(precompute(v, bowtie, H{0, 2, 3}));
    EXPECT_FALSE(precompute(v, bowtie, H{0, 2}));
}

TEST(ArapSolve, RejectsWrongSizesUnreservedScratchAndNonFiniteTargets) {
    const Figure f = testing::stickFigure();
    const auto data = build(f.mesh);
    std::vector<glm::dvec2> out(data.vertexCount());
    ArapScratch scratch;
    const auto rest = handleTargets(f.mesh, f.mesh.rest);
    EXPECT_FALSE(solve(data, rest, scratch, out));  // not reserved
    scratch.reserveFor(data);
    EXPECT_TRUE(solve(data, rest, scratch, out));
    EXPECT_FALSE(solve(data, std::span(rest).first(3), scratch, out));
    std::vector<glm::dvec2> shortOut(3);
    EXPECT_FALSE(solve(data, rest, scratch, shortOut));
    auto nan = rest;
    nan[2].x = std::nan("");
    EXPECT_FALSE(solve(data, nan, scratch, out));
    EXPECT_FALSE(solve(ArapData{}, rest, scratch, out));
}

// --- spec D1-D4 on a stick figure -----------------------------------------------------------

class ArapFigure : public ::testing::Test {
protected:
    Figure f = testing::stickFigure();
    ArapData data = build(f.mesh);
};

TEST_F(ArapFigure, D1HandlesAreReachedExactly) {
    ASSERT_GT(f.mesh.rest.size(), 300u);
    for (double a : {0.3, 1.0, 2.5}) {
        const auto t = testing::pose(f, a, a, 0.5 * a, 0.3 * a);
        for (auto step : {ArapStep::Similarity, ArapStep::Laplacian, ArapStep::Full}) {
            const auto out = run(data, t, step);
            for (std::size_t h = 0; h < t.size(); ++h) {
                EXPECT_LT(glm::length(out[f.mesh.handles[h]] - t[h]), 1e-9 * f.mesh.height);
            }
        }
    }
}

TEST_F(ArapFigure, D2RestTargetsReproduceTheRestMesh) {
    const auto t = handleTargets(f.mesh, f.mesh.rest);
    for (auto step : {ArapStep::Similarity, ArapStep::Laplacian, ArapStep::Full}) {
        const auto out = run(data, t, step);
        double worst = 0;
        for (std::size_t i = 0; i < out.size(); ++i) {
            worst = std::max(worst, glm::length(out[i] - f.mesh.rest[i]));
        }
        EXPECT_LT(worst, 1e-9 * f.mesh.height);
    }
}

TEST_F(ArapFigure, D3RigidMotionsOfTheTargetsMoveEveryVertexRigidly) {
    const auto posed = testing::pose(f, 0.8, 1.1, 0.4, 0.2);
    const auto base = run(data, posed);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> ang(-3.1, 3.1), off(-500, 500);
    for (int k = 0; k < 5; ++k) {
        const double a = ang(rng);
        const glm::dvec2 t(off(rng), off(rng));
        auto moved = posed;
        for (auto& p : moved) {
            p = testing::rotateAbout(p, {0, 0}, a) + t;
        }
        const auto out = run(data, moved);
        double worst = 0;
        for (std::size_t i = 0; i < out.size(); ++i) {
            const glm::dvec2 expect = testing::rotateAbout(base[i], {0, 0}, a) + t;
            worst = std::max(worst, glm::length(out[i] - expect));
        }
        EXPECT_LT(worst, 1e-9 * f.mesh.height) << "rotation " << a;
    }
}

// E2 of spec 2.9 for the fitted rotations of a step-1 result, and its gradient.
struct E2 {
    std::vector<double> c, s;  // per-triangle rotation
    const TestMesh* m;
    double energy(const std::vector<glm::dvec2>& v) const {
        double e = 0;
        for (std::size_t t = 0; t < m->triangles.size(); ++t) {
            const auto& tri = m->triangles[t];
            for (int k = 0; k < 3; ++k) {
                const auto i = tri[static_cast<std::size_t>(k)];
                const auto j = tri[static_cast<std::size_t>((k + 1) % 3)];
                const glm::dvec2 r = m->rest[j] - m->rest[i];
                const glm::dvec2 fr(c[t] * r.x - s[t] * r.y, s[t] * r.x + c[t] * r.y);
                const glm::dvec2 d = v[j] - v[i] - fr;
                e += glm::dot(d, d);
            }
        }
        return e;
    }
};

E2 fitRotations(const TestMesh& m, const std::vector<glm::dvec2>& step1) {
    E2 e;
    e.m = &m;
    for (const auto& tri : m.triangles) {
        glm::dvec2 cp(0), cq(0);
        for (auto v : tri) {
            cp += m.rest[v] / 3.0;
            cq += step1[v] / 3.0;
        }
        double num = 0, den = 0;
        for (auto v : tri) {
            const glm::dvec2 p = m.rest[v] - cp, q = step1[v] - cq;
            num += p.x * q.y - p.y * q.x;
            den += glm::dot(p, q);
        }
        const double a = std::atan2(num, den);
        e.c.push_back(std::cos(a));
        e.s.push_back(std::sin(a));
    }
    return e;
}

TEST_F(ArapFigure, D4TheResultIsStationaryForE2AndPerturbationsNeverLowerIt) {
    const auto t = testing::pose(f, 1.2, 0.9, 0.6, 0.4);
    const auto step1 = run(data, t, ArapStep::Similarity);
    const auto out = run(data, t);
    const E2 e2 = fitRotations(f.mesh, step1);
    // Normal-equation residual: dE2/dv at every free vertex.
    std::vector<glm::dvec2> grad(out.size(), glm::dvec2(0));
    for (std::size_t ti = 0; ti < f.mesh.triangles.size(); ++ti) {
        const auto& tri = f.mesh.triangles[ti];
        for (int k = 0; k < 3; ++k) {
            const auto i = tri[static_cast<std::size_t>(k)];
            const auto j = tri[static_cast<std::size_t>((k + 1) % 3)];
            const glm::dvec2 r = f.mesh.rest[j] - f.mesh.rest[i];
            const glm::dvec2 fr(e2.c[ti] * r.x - e2.s[ti] * r.y, e2.s[ti] * r.x + e2.c[ti] * r.y);
            const glm::dvec2 d = out[j] - out[i] - fr;
            grad[j] += 2.0 * d;
            grad[i] -= 2.0 * d;
        }
    }
    std::vector<bool> isHandle(out.size(), false);
    for (auto h : f.mesh.handles) {
        isHandle[h] = true;
    }
    double worst = 0;
    for (std::size_t i = 0; i < out.size(); ++i) {
        if (!isHandle[i]) {
            worst = std::max(worst, glm::length(grad[i]));
        }
    }
    EXPECT_LT(worst, 1e-9);
    const double e0 = e2.energy(out);
    std::mt19937 rng(3);
    std::normal_distribution<double> n(0, 1);
    for (double scale : {1e-4, 1e-2, 1.0}) {
        for (int k = 0; k < 20; ++k) {
            auto v = out;
            for (std::size_t i = 0; i < v.size(); ++i) {
                if (!isHandle[i]) {
                    v[i] += scale * glm::dvec2(n(rng), n(rng));
                }
            }
            EXPECT_GE(e2.energy(v), e0 * (1 - 1e-12));
        }
    }
}

TEST_F(ArapFigure, CopiesShareTheFactorsAndGiveTheSameResult) {
    const ArapData copy = data;  // NOLINT: the copy is the point
    EXPECT_EQ(&copy.factors(), &data.factors());
    const auto t = testing::pose(f, 0.5, 0.5, 0.5, 0.5);
    EXPECT_EQ(run(copy, t), run(data, t));
}

TEST_F(ArapFigure, OneScratchServesSeveralMeshesAfterReservingForTheLargest) {
    TestMesh tri{{{0, 0}, {1, 1}, {2, 0}}, {{0, 2, 1}}, {0, 2}, 1};
    const auto small = build(tri);
    ArapScratch scratch;
    scratch.reserveFor(data);
    scratch.reserveFor(small);
    std::vector<glm::dvec2> out(3);
    ASSERT_TRUE(solve(small, std::vector<glm::dvec2>{{0, 0}, {4, 0}}, scratch, out));
    EXPECT_NEAR(out[1].y, 1, 1e-12);
    std::vector<glm::dvec2> big(data.vertexCount());
    const auto t = testing::pose(f, 0.5, 0.5, 0.5, 0.5);
    ASSERT_TRUE(solve(data, t, scratch, big));
    EXPECT_EQ(big, run(data, t));
}

// --- spec D5, asserted on the stick figure (the benchmark reports char1) ---------------------

TEST_F(ArapFigure, D5TwoStepIsMoreRigidThanStep1AloneWhichBeatsTheNaiveLaplacian) {
    double e[3] = {0, 0, 0};
    int flips[3] = {0, 0, 0};
    // The spec's pose set: every bone rotated by >= 30 degrees (upper arm 52-126, forearm
    // 41-101, leg 31-76, head 34).
    for (double a : {0.9, 1.3, 1.8, 2.2}) {
        const auto t = testing::pose(f, a, 0.8 * a, 0.6 * a, 0.6);
        const ArapStep steps[3] = {ArapStep::Full, ArapStep::Similarity, ArapStep::Laplacian};
        for (int k = 0; k < 3; ++k) {
            const auto d = testing::distortion(f.mesh, run(data, t, steps[k]));
            e[k] += d.rigidEnergy;
            flips[k] += d.flipped;
            // The flip order below compares something only if the naive baseline does flip:
            // unrotated rest edges fold the inside of every bent joint (4 to 75 triangles here).
            if (steps[k] == ArapStep::Laplacian) {
                EXPECT_GT(d.flipped, 0) << "the naive Laplacian flips nothing at a = " << a;
            }
        }
    }
    RecordProperty("flips_two_step", flips[0]);
    RecordProperty("flips_step1", flips[1]);
    RecordProperty("flips_naive", flips[2]);
    EXPECT_LT(e[0], e[1]);
    EXPECT_LT(e[1], e[2]);
    EXPECT_LE(flips[0], flips[1]);
    EXPECT_LE(flips[1], flips[2]);
    EXPECT_LT(flips[1], flips[2]) << "step 1's similarity fit unfolds the naive baseline's flips";
}

}  // namespace
}  // namespace puppet::deform
