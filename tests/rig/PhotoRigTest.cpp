// Issue 5: rigs build for the automatic annotations (drawing understanding) of the photos in the
// shared data, with valid meshes (A7) and no left/right mixing (A2) in either view.

#include <string>

#include <gtest/gtest.h>

#include <puppet/annotation/Understand.hpp>
#include <puppet/image/Read.hpp>
#include <puppet/rig/Build.hpp>
#include <puppet/rig/Views.hpp>
#include <puppet/testing/TestData.hpp>

#include "RigChecks.hpp"

namespace puppet::rig {
namespace {

class Photo : public ::testing::TestWithParam<std::string> {};

TEST_P(Photo, ItsAutomaticAnnotationRigs) {
    PUPPET_REQUIRE_DATA(path, "animated-drawings/" + GetParam());
    auto img = image::readImage(path);
    ASSERT_TRUE(img) << img.error().message;
    auto u = annotation::understand(*img);
    // Every one of these photos has a figure (Understand.RealPhotosHaveAFigure): no figure is a
    // regression, not a reason to skip.
    ASSERT_TRUE(u) << u.error().message;
    const auto& a = u->annotation;
    BuildReport report;
    auto rig = build(a, {}, &report);
    ASSERT_TRUE(rig) << rig.error().message;
    for (const auto& view : rig->views) {
        ASSERT_GE(view.variants.size(), 1u);
        ASSERT_LE(view.variants.size(), 4u);
        for (const auto& var : view.variants) {
            detail_testing::expectValidMesh(*rig, view, var, report);
        }
        for (const auto& p : view.parts) {
            EXPECT_NE(p.effDir, opposite(view.side)) << "part " << p.partId;
        }
        auto v = buildView(a, view.side);
        ASSERT_TRUE(v);
        for (Dir d : v->segmentDir) {
            EXPECT_NE(d, opposite(view.side));
        }
        detail_testing::expectTexturesChangeOnlyWhereRemoved(a, *v, *rig, view);
    }
}

INSTANTIATE_TEST_SUITE_P(AnimatedDrawings, Photo,
                         ::testing::Values("characters/char4/original_img.png",
                                           "characters/char5/image.png",
                                           "characters/char6/image.png", "drawings/garlic.png"),
                         [](const auto& param) {
                             std::string n = param.param;
                             for (char& c : n) {
                                 if (!std::isalnum(static_cast<unsigned char>(c))) {
                                     c = '_';
                                 }
                             }
                             return n;
                         });

}  // namespace
}  // namespace puppet::rig
