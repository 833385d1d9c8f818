#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <puppet/triangulate/Triangulate.hpp>

namespace puppet::triangulate {
namespace {

double cross2(glm::dvec2 a, glm::dvec2 b) {
    return a.x * b.y - a.y * b.x;
}

double minAngleDeg(const Mesh& m) {
    double worst = 180;
    for (const auto& t : m.triangles) {
        for (int k = 0; k < 3; ++k) {
            const glm::dvec2 a = m.vertices[t[static_cast<std::size_t>(k)]];
            const glm::dvec2 b = m.vertices[t[static_cast<std::size_t>((k + 1) % 3)]];
            const glm::dvec2 c = m.vertices[t[static_cast<std::size_t>((k + 2) % 3)]];
            const double ang = std::acos(
                std::clamp(glm::dot(glm::normalize(b - a), glm::normalize(c - a)), -1.0, 1.0));
            worst = std::min(worst, ang * 180 / std::numbers::pi);
        }
    }
    return worst;
}

double area(const Mesh& m) {
    double s = 0;
    for (const auto& t : m.triangles) {
        s += 0.5 * cross2(m.vertices[t[1]] - m.vertices[t[0]], m.vertices[t[2]] - m.vertices[t[0]]);
    }
    return s;
}

Polygon squareWithHole() {
    Polygon p;
    p.outer = {{0, 0}, {100, 0}, {100, 100}, {0, 100}};
    p.holes.push_back({{40, 40}, {40, 60}, {60, 60}, {60, 40}});  // clockwise on purpose
    return p;
}

TEST(Triangulate, CoversExactlyTheDomainWithCounterClockwiseQualityTriangles) {
    Options o;
    o.maxEdge = 10;
    auto m = triangulate(squareWithHole(), {}, o);
    ASSERT_TRUE(m) << m.error().message;
    EXPECT_NEAR(area(*m), 100 * 100 - 20 * 20, 1e-6);
    for (const auto& t : m->triangles) {
        const glm::dvec2 a = m->vertices[t[0]], b = m->vertices[t[1]], c = m->vertices[t[2]];
        EXPECT_GT(cross2(b - a, c - a), 0);
        const glm::dvec2 g = (a + b + c) / 3.0;
        EXPECT_FALSE(g.x > 40 && g.x < 60 && g.y > 40 && g.y < 60) << "triangle in the hole";
        for (auto e : {b - a, c - b, a - c}) {
            EXPECT_LE(glm::length(e), 10 + 1e-9);
        }
    }
    EXPECT_GE(minAngleDeg(*m), 20.7 - 1e-6);
}

TEST(Triangulate, RequiredPointsBecomeVerticesOrAreReportedOutside) {
    const std::vector<glm::dvec2> pts{{10, 10}, {50, 50}, {150, 5},
                                      {10, 10}, {0, 50},  {33.3, 71.7}};
    Options o;
    o.maxEdge = 20;
    auto m = triangulate(squareWithHole(), pts, o);
    ASSERT_TRUE(m) << m.error().message;
    ASSERT_EQ(m->pointVertex.size(), pts.size());
    EXPECT_EQ(m->pointVertex[1], -1);  // in the hole
    EXPECT_EQ(m->pointVertex[2], -1);  // outside
    EXPECT_EQ(m->pointVertex[0], m->pointVertex[3]);
    for (std::size_t i : {0u, 4u, 5u}) {
        ASSERT_GE(m->pointVertex[i], 0);
        EXPECT_EQ(m->vertices[static_cast<std::size_t>(m->pointVertex[i])], pts[i]);
    }
}

TEST(Triangulate, WithoutRefinementKeepsOnlyTheRingVertices) {
    Options o;
    o.minAngleDeg = 0;
    auto m = triangulate(squareWithHole(), {}, o);
    ASSERT_TRUE(m);
    EXPECT_EQ(m->vertices.size(), 8u);
    EXPECT_EQ(m->triangles.size(), 8u);
}

TEST(Triangulate, RejectsBadInputWithoutThrowing) {
    Polygon p;
    p.outer = {{0, 0}, {1, 0}};
    EXPECT_FALSE(triangulate(p, {}, {}));
    p.outer = {{0, 0}, {1, 0}, {std::nan(""), 1}};
    EXPECT_FALSE(triangulate(p, {}, {}));
    Options o;
    o.minAngleDeg = 40;
    EXPECT_FALSE(triangulate(squareWithHole(), {}, o));
    o.minAngleDeg = 20;
    o.maxEdge = 0.5;
    o.maxVertices = 1000;
    auto big = triangulate(squareWithHole(), {}, o);
    ASSERT_FALSE(big);
    EXPECT_EQ(big.error().code, Errc::TooLarge);
}

TEST(Triangulate, IsSimpleDetectsSelfIntersection) {
    const std::vector<glm::dvec2> square{{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    const std::vector<glm::dvec2> bowtie{{0, 0}, {1, 1}, {1, 0}, {0, 1}};
    EXPECT_TRUE(isSimple(square));
    EXPECT_FALSE(isSimple(bowtie));
}

}  // namespace
}  // namespace puppet::triangulate
