#pragma once

// Checks shared by the synthetic and the real-character rig tests (spec 6, A7).

#include <cmath>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Annotation.hpp>
#include <puppet/rig/Build.hpp>
#include <puppet/rig/Rig.hpp>
#include <puppet/rig/Views.hpp>

namespace puppet::rig::detail_testing {

inline glm::dvec2 centroid(const cv::Mat1b& m) {
    double sx = 0, sy = 0, n = 0;
    for (int y = 0; y < m.rows; ++y) {
        for (int x = 0; x < m.cols; ++x) {
            if (m(y, x)) {
                sx += x;
                sy += y;
                n += 1;
            }
        }
    }
    return {sx / n, sy / n};
}
inline double centroidX(const cv::Mat1b& m) {
    return centroid(m).x;
}

inline double segmentDistance(glm::dvec2 p, glm::dvec2 a, glm::dvec2 b) {
    const glm::dvec2 ab = b - a;
    const double t = std::clamp(glm::dot(p - a, ab) / std::max(glm::dot(ab, ab), 1e-300), 0.0, 1.0);
    return glm::length(p - (a + t * ab));
}

// Spec A7 for one variant: centroids in the mask; no degenerate or inverted triangles; minimum
// angle >= 20 degrees; Hausdorff distance between the mesh boundary and the mask contour
// <= 1.5 px; handles are vertices (on the view's keypoints for the base variant).
inline bool HasFailure() {
    return ::testing::Test::HasFailure();
}

inline void expectValidMesh(const Rig& rig, const View& view, const Variant& var,
                            const BuildReport& report, double minAngleDeg = 20.0) {
    const Mesh& m = var.mesh;
    const Texture& tex = rig.textures[static_cast<std::size_t>(var.textureFront)];
    cv::Mat1b mask;
    cv::extractChannel(tex.rgba, mask, 3);
    auto toTex = [&](glm::dvec2 c) {
        return glm::dvec2(c.x + view.rootPx.x - tex.origin.x, view.rootPx.y - c.y - tex.origin.y);
    };
    const MeshQuality q = quality(m);
    EXPECT_EQ(q.degenerate, 0);
    EXPECT_EQ(q.inverted, 0);
    EXPECT_GE(q.minAngleDeg, minAngleDeg);
    EXPECT_GT(m.rest.size(), 50u);
    int outside = 0;
    for (const auto& t : m.triangles) {
        const glm::dvec2 c = toTex((m.rest[t[0]] + m.rest[t[1]] + m.rest[t[2]]) / 3.0);
        const int x = static_cast<int>(std::lround(c.x)), y = static_cast<int>(std::lround(c.y));
        if (x < 0 || y < 0 || x >= mask.cols || y >= mask.rows || !mask(y, x)) {
            ++outside;
            ADD_FAILURE() << "centroid (" << c.x << ", " << c.y << ") of triangle ("
                          << toTex(m.rest[t[0]]).x << "," << toTex(m.rest[t[0]]).y << ") ("
                          << toTex(m.rest[t[1]]).x << "," << toTex(m.rest[t[1]]).y << ") ("
                          << toTex(m.rest[t[2]]).x << "," << toTex(m.rest[t[2]]).y << ")";
        }
    }
    EXPECT_EQ(outside, 0) << "triangle centroids outside the mask";
    // Boundary edges: used by exactly one triangle.
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
    for (const auto& t : m.triangles) {
        for (int k = 0; k < 3; ++k) {
            auto a = t[static_cast<std::size_t>(k)], b = t[static_cast<std::size_t>((k + 1) % 3)];
            ++edges[{std::min(a, b), std::max(a, b)}];
        }
    }
    std::vector<std::pair<glm::dvec2, glm::dvec2>> boundary;
    for (const auto& [e, n] : edges) {
        EXPECT_LE(n, 2) << "an edge is shared by more than two triangles";
        if (n == 1) {
            boundary.emplace_back(toTex(m.rest[e.first]), toTex(m.rest[e.second]));
        }
    }
    std::vector<std::vector<cv::Point>> contours;
    std::vector<cv::Vec4i> hier;
    cv::findContours(mask, contours, hier, cv::RETR_CCOMP, cv::CHAIN_APPROX_NONE);
    int outer = -1;
    double best = 0;
    for (std::size_t i = 0; i < contours.size(); ++i) {
        if (hier[i][3] < 0 && cv::contourArea(contours[i]) > best) {
            best = cv::contourArea(contours[i]);
            outer = static_cast<int>(i);
        }
    }
    ASSERT_GE(outer, 0);
    std::vector<glm::dvec2> contour;
    auto addContour = [&](const std::vector<cv::Point>& c) {
        for (const auto& p : c) {
            contour.emplace_back(p.x, p.y);
        }
    };
    addContour(contours[static_cast<std::size_t>(outer)]);
    for (int c = hier[static_cast<std::size_t>(outer)][2]; c >= 0;
         c = hier[static_cast<std::size_t>(c)][0]) {
        if (std::abs(cv::contourArea(contours[static_cast<std::size_t>(c)])) >= 16) {
            addContour(contours[static_cast<std::size_t>(c)]);
        }
    }
    double worstToMesh = 0, worstToMask = 0;
    for (const auto& p : contour) {
        double d = 1e300;
        for (const auto& [a, b] : boundary) {
            d = std::min(d, segmentDistance(p, a, b));
        }
        worstToMesh = std::max(worstToMesh, d);
    }
    for (const auto& [a, b] : boundary) {
        for (double t : {0.0, 0.5}) {
            const glm::dvec2 p = a + t * (b - a);
            double d = 1e300;
            for (const auto& c : contour) {
                d = std::min(d, glm::length(p - c));
            }
            worstToMask = std::max(worstToMask, d);
        }
    }
    EXPECT_LE(worstToMesh, 1.5) << "mask contour far from the mesh boundary";
    EXPECT_LE(worstToMask, 1.5) << "mesh boundary far from the mask contour";
    // Handles.
    ASSERT_EQ(var.handleVertices.size(), var.handleJoint.size());
    EXPECT_GE(var.handleVertices.size(), 2u);
    for (std::size_t k = 0; k < var.handleVertices.size(); ++k) {
        EXPECT_EQ(m.handle[static_cast<std::size_t>(var.handleJoint[k])],
                  static_cast<std::int32_t>(var.handleVertices[k]));
    }
    const bool base = &var == &view.variants[0];
    for (std::size_t j = 0; j < kJointCount; ++j) {
        if (m.handle[j] < 0) {
            continue;
        }
        const glm::dvec2 v = m.rest[static_cast<std::size_t>(m.handle[j])];
        if (base) {
            EXPECT_EQ(v, view.joints[j]) << kJointNames[j];
        } else {
            EXPECT_LT(glm::length(v - view.joints[j]), 0.05 * rig.heightPx) << kJointNames[j];
        }
    }
    EXPECT_EQ(m.handle[0], m.handle[1]) << "root and hip share a vertex";
    for (const auto& uv : m.uv) {
        EXPECT_GE(uv.x, 0.f);
        EXPECT_LE(uv.x, 1.f);
        EXPECT_GE(uv.y, 0.f);
        EXPECT_LE(uv.y, 1.f);
    }
    ASSERT_EQ(m.triBone.size(), m.triangles.size());
    for (auto b : m.triBone) {
        EXPECT_LT(b, kJointCount);
        EXPECT_NE(b, index(Joint::Root));
    }
    if (HasFailure()) {
        for (const auto& n : report.notes) {
            ADD_FAILURE() << "build note: " << n;
        }
    }
}

// Parts that move (translate != None on them or an ancestor part) and static parts that hide on
// the back (on them or an ancestor), by annotation index.
inline void partKinds(const annotation::Annotation& a, std::vector<bool>& moves,
                      std::vector<bool>& hob) {
    moves.assign(a.parts.size(), false);
    hob.assign(a.parts.size(), false);
    for (std::size_t i = 0; i < a.parts.size(); ++i) {
        for (const annotation::Part* p = &a.parts[i]; p;) {
            moves[i] = moves[i] || p->translate != annotation::Translate::None;
            hob[i] = hob[i] || p->hideOnBack;
            const annotation::Part* up = nullptr;
            if (p->parentKind == annotation::ParentKind::Part) {
                for (const auto& q : a.parts) {
                    if (q.id == p->parent) {
                        up = &q;
                    }
                }
            }
            p = up;
        }
    }
}

// Spec A8 for a view's base variant: the front texture changes (is inpainted) on moving parts
// and nowhere else but a 2 px band around them; the back texture also on static hide-on-back
// parts. `v` is the view before inpainting (buildView).
inline void expectTexturesChangeOnlyWhereRemoved(const annotation::Annotation& a,
                                                 const ViewImage& v, const Rig& rig,
                                                 const View& view) {
    std::vector<bool> moves, hobAny;
    partKinds(a, moves, hobAny);
    cv::Mat1b moving(v.mask.size(), std::uint8_t(0)), hob(v.mask.size(), std::uint8_t(0));
    for (std::size_t p = 0; p < a.parts.size(); ++p) {
        if (v.partMask[p].empty()) {
            continue;
        }
        if (moves[p]) {
            moving |= v.partMask[p];
        } else if (hobAny[p]) {
            hob |= v.partMask[p];
        }
    }
    cv::Mat1b movingBand, hobBand;
    cv::dilate(moving, movingBand, cv::getStructuringElement(cv::MORPH_RECT, {5, 5}));
    cv::dilate(hob, hobBand, cv::getStructuringElement(cv::MORPH_RECT, {5, 5}));
    const Variant& var = view.variants[0];
    const Texture& front = rig.textures[static_cast<std::size_t>(var.textureFront)];
    const Texture& back = rig.textures[static_cast<std::size_t>(var.textureBack)];
    EXPECT_EQ(var.textureFront != var.textureBack, cv::countNonZero(hob) > 0);
    int movingPx = 0, movingChanged = 0, hobPx = 0, hobChangedBack = 0, hobChangedFront = 0;
    int wrongFront = 0, wrongBack = 0;
    for (int y = 0; y < front.rgba.rows; ++y) {
        for (int x = 0; x < front.rgba.cols; ++x) {
            const cv::Point l = cv::Point(x, y) + front.origin - v.area.tl();
            const cv::Vec4b f = front.rgba(y, x), b = back.rgba(y, x);
            // The texture's placement covers every variant; the base lies inside the view.
            if (!cv::Rect(0, 0, v.mask.cols, v.mask.rows).contains(l) || !v.mask(l)) {
                EXPECT_EQ(f[3], 0);
                continue;
            }
            const cv::Vec4b orig = v.rgba(l);
            if (moving(l)) {
                ++movingPx;
                movingChanged += f != orig;
            } else if (!movingBand(l)) {
                wrongFront += f != orig;
            }
            if (hob(l)) {
                ++hobPx;
                hobChangedBack += b != orig;
                hobChangedFront += f != orig;
            } else if (!movingBand(l) && !hobBand(l)) {
                wrongBack += b != orig;
            }
        }
    }
    EXPECT_EQ(wrongFront, 0) << "front texture changed outside the moving parts";
    EXPECT_EQ(wrongBack, 0) << "back texture changed outside the removed parts";
    EXPECT_GE(movingChanged, 0.8 * movingPx) << "moving parts were not inpainted";
    EXPECT_GE(hobChangedBack, 0.8 * hobPx) << "hide-on-back parts were not inpainted on the back";
    EXPECT_EQ(hobChangedFront, 0) << "static parts changed on the front";
}

}  // namespace puppet::rig::detail_testing
