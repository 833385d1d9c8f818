// Issue 5 on the real characters (char1-char4 through the importer): rigs build; A2, A5, A7, A8
// hold, as imported (no cues: two shared views) and with orientation cues and parts added on
// the real drawings; the rig's meshes deform with their handles exact (D1, D2).

#include <cmath>
#include <string>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Document.hpp>
#include <puppet/annotation/ImportAd.hpp>
#include <puppet/deform/Arap.hpp>
#include <puppet/rig/Build.hpp>
#include <puppet/rig/Views.hpp>
#include <puppet/testing/TestData.hpp>

#include "RigChecks.hpp"

namespace puppet::rig {
namespace {

class RealCharacter : public ::testing::TestWithParam<std::string> {};

glm::dvec2 joint(const annotation::Annotation& a, Joint j) {
    return a.joints[static_cast<std::size_t>(index(j))];
}

// Cues on a real drawing: the band above the neck/torso midpoint is a left-facing head segment,
// the left foot faces right, a translating hide-on-back disc at the neck keypoint and a static
// hide-on-back, right-facing disc at the torso keypoint (both inside the figure, coloured).
annotation::Annotation withCues(annotation::Annotation a) {
    const int cut =
        static_cast<int>(std::lround(0.5 * (joint(a, Joint::Neck).y + joint(a, Joint::Torso).y)));
    annotation::Segment head, body;
    head.id = 1;
    head.dir = Dir::Left;
    head.mask = a.mask.clone();
    head.mask(cv::Rect(0, cut, a.mask.cols, a.mask.rows - cut)).setTo(0);
    body.id = 2;
    body.mask = a.mask.clone();
    body.mask(cv::Rect(0, 0, a.mask.cols, cut)).setTo(0);
    a.segments = {head, body};
    a.leftFoot.dir = Dir::Right;
    auto disc = [&](Joint j, int r) {
        cv::Mat1b m(a.mask.size(), std::uint8_t(0));
        const glm::dvec2 p = joint(a, j);
        cv::circle(m, cv::Point(static_cast<int>(p.x), static_cast<int>(p.y)), r, cv::Scalar(255),
                   cv::FILLED);
        cv::bitwise_and(m, a.mask, m);
        return m;
    };
    const int r = std::max(3, static_cast<int>(0.02 * a.mask.rows));
    annotation::Part face;
    face.id = 10;
    face.parent = 1;
    face.parentKind = annotation::ParentKind::Segment;
    face.mask = disc(Joint::Neck, r);
    cv::bitwise_and(face.mask, head.mask, face.mask);
    face.translate = annotation::Translate::Smooth;
    face.hideOnBack = true;
    face.enclosed = true;
    annotation::Part badge;
    badge.id = 11;
    badge.parent = 2;
    badge.parentKind = annotation::ParentKind::Segment;
    badge.mask = disc(Joint::Torso, r);
    cv::bitwise_and(badge.mask, body.mask, badge.mask);
    badge.hideOnBack = true;
    badge.dir = Dir::Right;
    a.parts = {face, badge};
    // Coloured in, as a child would: inpainting must visibly change them.
    a.image.setTo(cv::Vec4b(30, 30, 220, 255), face.mask);
    a.image.setTo(cv::Vec4b(20, 210, 230, 255), badge.mask);
    return a;
}

TEST_P(RealCharacter, RigsBuildAsImportedWithTwoSharedViewsAndValidMeshes) {
    PUPPET_REQUIRE_DATA(dir, "animated-drawings/characters/" + GetParam());
    auto a = annotation::importAnimatedDrawings(dir);
    ASSERT_TRUE(a) << a.error().message;
    BuildReport report;
    auto rig = build(*a, {}, &report);
    ASSERT_TRUE(rig) << rig.error().message;
    EXPECT_TRUE(rig->viewsShared);
    EXPECT_GE(rig->background, 0);
    for (const auto& view : rig->views) {
        ASSERT_EQ(view.variants.size(), 1u);
        const auto& var = view.variants[0];
        detail_testing::expectValidMesh(*rig, view, var, report);
        EXPECT_GE(var.mesh.rest.size(), 300u);
        EXPECT_LE(var.mesh.rest.size(), 3000u);
        EXPECT_GE(var.handleVertices.size(), 12u) << "most joints are handles";
    }
}

TEST_P(RealCharacter, RigsWithCuesAndPartsKeepA2A5A7A8) {
    PUPPET_REQUIRE_DATA(dir, "animated-drawings/characters/" + GetParam());
    auto imported = annotation::importAnimatedDrawings(dir);
    ASSERT_TRUE(imported) << imported.error().message;
    const auto a = withCues(*imported);
    ASSERT_TRUE(annotation::validate(a)) << annotation::validate(a).error().message;
    BuildReport report;
    auto rig = build(a, {}, &report);
    ASSERT_TRUE(rig) << rig.error().message;
    EXPECT_FALSE(rig->viewsShared);
    for (int vi = 0; vi < 2; ++vi) {
        const auto& view = rig->views[static_cast<std::size_t>(vi)];
        auto img = buildView(a, view.side);
        ASSERT_TRUE(img);
        const Dir bad = opposite(view.side);
        for (Dir d : img->segmentDir) {
            EXPECT_NE(d, bad);
        }
        for (const auto& p : view.parts) {
            EXPECT_NE(p.effDir, bad);
        }
        ASSERT_EQ(view.variants.size(), 2u);  // one oriented foot
        for (const auto& var : view.variants) {
            detail_testing::expectValidMesh(*rig, view, var, report);
        }
        detail_testing::expectTexturesChangeOnlyWhereRemoved(a, *img, *rig, view);
    }
}

TEST_P(RealCharacter, TheRigsMeshesDeformWithExactHandles) {
    PUPPET_REQUIRE_DATA(dir, "animated-drawings/characters/" + GetParam());
    auto a = annotation::importAnimatedDrawings(dir);
    ASSERT_TRUE(a);
    auto rig = build(*a);
    ASSERT_TRUE(rig);
    const auto& var = rig->views[0].variants[0];
    deform::ArapScratch scratch;
    scratch.reserveFor(var.arap);
    std::vector<glm::dvec2> rest, moved, out(var.mesh.rest.size());
    for (std::size_t h = 0; h < var.handleVertices.size(); ++h) {
        const glm::dvec2 p = var.mesh.rest[var.handleVertices[h]];
        rest.push_back(p);
        const double ang = 0.6 * std::sin(3.0 * static_cast<double>(h));
        moved.emplace_back(std::cos(ang) * p.x - std::sin(ang) * p.y,
                           std::sin(ang) * p.x + std::cos(ang) * p.y);
    }
    ASSERT_TRUE(deform::solve(var.arap, rest, scratch, out));
    double worst = 0;
    for (std::size_t i = 0; i < out.size(); ++i) {
        worst = std::max(worst, glm::length(out[i] - var.mesh.rest[i]));
    }
    EXPECT_LT(worst, 1e-9 * rig->heightPx);  // D2
    ASSERT_TRUE(deform::solve(var.arap, moved, scratch, out));
    for (std::size_t h = 0; h < moved.size(); ++h) {
        EXPECT_LT(glm::length(out[var.handleVertices[h]] - moved[h]), 1e-9 * rig->heightPx);  // D1
    }
    for (const auto& p : out) {
        ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y));
    }
}

INSTANTIATE_TEST_SUITE_P(Chars, RealCharacter,
                         ::testing::Values("char1", "char2", "char3", "char4"),
                         [](const auto& param) { return param.param; });

}  // namespace
}  // namespace puppet::rig
