// Spec 6, A1-A8, on synthetic figures; the rig build's bad inputs; limb identity; cheap views.

#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Document.hpp>
#include <puppet/rig/Build.hpp>
#include <puppet/rig/Views.hpp>

#include "RigChecks.hpp"
#include "SyntheticFigure.hpp"

namespace puppet::rig {
namespace {

using testing::figure;
using testing::Options;

int segIndex(const annotation::Annotation& a, int id) {
    for (std::size_t i = 0; i < a.segments.size(); ++i) {
        if (a.segments[i].id == id) {
            return static_cast<int>(i);
        }
    }
    return -1;
}
int partIndex(const annotation::Annotation& a, int id) {
    for (std::size_t i = 0; i < a.parts.size(); ++i) {
        if (a.parts[i].id == id) {
            return static_cast<int>(i);
        }
    }
    return -1;
}

class Synthetic : public ::testing::Test {
protected:
    void SetUp() override {
        ASSERT_TRUE(annotation::validate(a)) << annotation::validate(a).error().message;
        auto l = buildView(a, Dir::Left);
        auto r = buildView(a, Dir::Right);
        ASSERT_TRUE(l && r);
        left = std::move(*l);
        right = std::move(*r);
        auto built = build(a, {}, &report);
        ASSERT_TRUE(built) << built.error().message;
        rig = std::move(*built);
    }
    annotation::Annotation a = figure();
    ViewImage left, right;
    Rig rig;
    BuildReport report;
};

// --- A1: the hierarchy ------------------------------------------------------------------------

TEST_F(Synthetic, A1SegmentsPartitionTheFigureAndBadTreesAreRefused) {
    cv::Mat1b uni(a.mask.size(), std::uint8_t(0));
    cv::Mat1b overlap;
    for (const auto& s : a.segments) {
        cv::bitwise_and(uni, s.mask, overlap);
        EXPECT_EQ(cv::countNonZero(overlap), 0) << "segment " << s.id << " overlaps another";
        uni |= s.mask;
    }
    cv::Mat1b diff;
    cv::bitwise_xor(uni, a.mask, diff);
    EXPECT_EQ(cv::countNonZero(diff), 0);
    // Every view labels each figure pixel with exactly one (deepest) segment.
    for (const ViewImage* v : {&left, &right}) {
        for (int y = 0; y < v->mask.rows; ++y) {
            for (int x = 0; x < v->mask.cols; ++x) {
                ASSERT_EQ(v->mask(y, x) != 0, v->segment(y, x) >= 0) << x << "," << y;
            }
        }
    }
    auto bad = a;
    bad.parts[static_cast<std::size_t>(partIndex(bad, testing::kEyeLId))].parent =
        testing::kMouthId;
    bad.parts[static_cast<std::size_t>(partIndex(bad, testing::kEyeRId))].parent =
        testing::kMouthId;
    auto r = build(bad);  // the mask-less eyes group has no child left
    ASSERT_FALSE(r);
    auto cyc = a;
    cyc.segments[0].parent = testing::kBodyId;
    cyc.segments[1].parent = testing::kHeadId;
    EXPECT_FALSE(build(cyc));
    EXPECT_FALSE(buildView(cyc, Dir::Left));
}

// --- A2: no mixing ----------------------------------------------------------------------------

TEST_F(Synthetic, A2NoViewMixesLeftAndRightCues) {
    for (Dir d : left.segmentDir) {
        EXPECT_NE(d, Dir::Right);
    }
    for (Dir d : left.partDir) {
        EXPECT_NE(d, Dir::Right);
    }
    for (Dir d : right.segmentDir) {
        EXPECT_NE(d, Dir::Left);
    }
    for (Dir d : right.partDir) {
        EXPECT_NE(d, Dir::Left);
    }
    for (const auto& p : rig.views[0].parts) {
        EXPECT_NE(p.effDir, Dir::Right) << "part " << p.partId;
    }
    for (const auto& p : rig.views[1].parts) {
        EXPECT_NE(p.effDir, Dir::Left) << "part " << p.partId;
    }
    // The head (left) is mirrored in the right view only; the arrow (right) in the left only.
    const auto head = static_cast<std::size_t>(segIndex(a, testing::kHeadId));
    const auto arrow = static_cast<std::size_t>(partIndex(a, testing::kArrowId));
    const auto nose = static_cast<std::size_t>(partIndex(a, testing::kNoseId));
    EXPECT_FALSE(left.segmentMirrored[head]);
    EXPECT_TRUE(right.segmentMirrored[head]);
    EXPECT_TRUE(right.partMirrored[nose]);  // with its segment
    EXPECT_EQ(right.partDir[nose], Dir::Right);
    EXPECT_TRUE(left.partMirrored[arrow]);
    EXPECT_FALSE(right.partMirrored[arrow]);
    EXPECT_EQ(left.partDir[arrow], Dir::Left);
    EXPECT_FALSE(rig.viewsShared);
}

TEST(RigViews, NestedSegmentsOfOppositeDirectionsAreMirroredTopDown) {
    Options o;
    o.nestedHair = true;
    o.parts = false;
    const auto a = figure(o);
    ASSERT_TRUE(annotation::validate(a)) << annotation::validate(a).error().message;
    auto l = buildView(a, Dir::Left);
    auto r = buildView(a, Dir::Right);
    ASSERT_TRUE(l && r);
    const auto head = static_cast<std::size_t>(segIndex(a, testing::kHeadId));
    const auto hair = static_cast<std::size_t>(segIndex(a, testing::kHairId));
    const auto face = static_cast<std::size_t>(segIndex(a, testing::kFaceId));
    // Left view: the head faces left already; the right-facing hair is mirrored on its own.
    EXPECT_FALSE(l->segmentMirrored[head]);
    EXPECT_TRUE(l->segmentMirrored[hair]);
    EXPECT_EQ(l->segmentDir[hair], Dir::Left);
    // Right view: the head is mirrored with the hair, which then faces left and is mirrored
    // again about its own junction.
    EXPECT_TRUE(r->segmentMirrored[head]);
    EXPECT_TRUE(r->segmentMirrored[face]);
    EXPECT_FALSE(r->segmentMirrored[hair]);
    EXPECT_EQ(r->segmentDir[hair], Dir::Right);
    for (const ViewImage* v : {&*l, &*r}) {
        for (Dir d : v->segmentDir) {
            EXPECT_NE(d, opposite(v->side));
        }
    }
    // The tuft (left of centre in the drawing) moved right of centre in the left view.
    auto tuftX = [](const ViewImage& v, std::size_t seg) {
        double sx = 0, n = 0;
        for (int y = 0; y < v.segment.rows; ++y) {
            for (int x = 0; x < v.segment.cols; ++x) {
                if (v.segment(y, x) == static_cast<short>(seg)) {
                    sx += x + v.area.x;
                    n += 1;
                }
            }
        }
        return sx / n;
    };
    const double drawn = detail_testing::centroidX(a.segments[hair].mask);
    EXPECT_GT(tuftX(*l, hair), drawn + 10);
    auto rig = build(a);
    ASSERT_TRUE(rig) << rig.error().message;
    EXPECT_TRUE(rig->segmentWithin(testing::kHairId, testing::kHeadId));
    EXPECT_FALSE(rig->segmentWithin(testing::kHeadId, testing::kHairId));
    EXPECT_FALSE(rig->segmentWithin(testing::kBodyId, testing::kHeadId));
    for (const auto& view : rig->views) {
        for (const auto& var : view.variants) {
            detail_testing::expectValidMesh(*rig, view, var, {});
        }
    }
}

// Nested mirrors about far axes would carry a segment ever farther off the page (each level by
// about a page width), and the view's images with it: refused, naming the segment, before any
// image is grown (a 63-deep chain on a 400 px drawing took 54 s and 520 MB).
TEST(RigViews, ASegmentMirroredFarOffTheDrawingIsRefused) {
    Options o;
    o.nestedHair = true;
    o.parts = false;
    auto a = figure(o);
    const auto head = static_cast<std::size_t>(segIndex(a, testing::kHeadId));
    const auto hair = static_cast<std::size_t>(segIndex(a, testing::kHairId));
    a.segments[head].mirrorAxisX = 0.0;
    a.segments[hair].mirrorAxisX = static_cast<double>(a.image.cols - 1);
    ASSERT_TRUE(annotation::validate(a)) << annotation::validate(a).error().message;
    // The left view mirrors only the hair, about the page's right edge: still near the page.
    EXPECT_TRUE(buildView(a, Dir::Left));
    // The right view mirrors the head about x = 0, then the hair about that edge's image.
    const auto r = buildView(a, Dir::Right);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, Errc::InvalidArgument);
    EXPECT_NE(r.error().message.find("segment " + std::to_string(testing::kHairId)),
              std::string::npos)
        << r.error().message;
    EXPECT_NE(r.error().message.find("its mirror axis is far from it"), std::string::npos)
        << r.error().message;
    EXPECT_FALSE(build(a));
}

// --- A3: mirroring is an involution -----------------------------------------------------------

// The annotation a view stands for: its pixels, masks and effective directions in the view's
// frame (drawing px shifted by the view's area).
annotation::Annotation asAnnotation(const annotation::Annotation& src, const ViewImage& v) {
    annotation::Annotation b = src;
    b.image = v.rgba.clone();
    b.mask = v.mask.clone();
    for (auto& j : b.joints) {
        j = glm::dvec2(0);
    }
    for (std::size_t j = 0; j < v.joints.size(); ++j) {
        b.joints[j] = v.joints[j] - glm::dvec2(v.area.x, v.area.y);
    }
    for (std::size_t s = 0; s < b.segments.size(); ++s) {
        b.segments[s].mask = cv::Mat1b(v.mask.size(), std::uint8_t(0));
        b.segments[s].mask.setTo(255, v.segment == static_cast<short>(s));
        b.segments[s].dir = v.segmentDir[s];
    }
    for (std::size_t p = 0; p < b.parts.size(); ++p) {
        if (!v.partMask[p].empty()) {
            b.parts[p].mask = v.partMask[p].clone();
        }
        b.parts[p].dir = v.partDir[p];
    }
    return b;
}

TEST_F(Synthetic, A3MirroringTwiceGivesBackThePixelsAndKeypoints) {
    // The right view mirrored the head; as a drawing of its own, its left view mirrors it back.
    Options o;
    o.parts = false;  // part mirroring inpaints its footprint: segments only here
    const auto plain = figure(o);
    auto r = buildView(plain, Dir::Right);
    auto l = buildView(plain, Dir::Left);
    ASSERT_TRUE(r && l);
    const auto again = asAnnotation(plain, *r);
    auto back = buildView(again, Dir::Left);
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_TRUE(back->segmentMirrored[0]);
    // Compare in drawing px: `back` is in the frame of r's area.
    const cv::Point shift = r->area.tl();
    int compared = 0;
    for (int y = 0; y < back->mask.rows; ++y) {
        for (int x = 0; x < back->mask.cols; ++x) {
            const cv::Point d = cv::Point(x, y) + back->area.tl() + shift;
            const cv::Point inL = d - l->area.tl();
            const bool inside = cv::Rect(0, 0, l->mask.cols, l->mask.rows).contains(inL);
            const std::uint8_t m = inside ? l->mask(inL) : 0;
            ASSERT_EQ(back->mask(y, x), m) << "mask at " << d;
            if (m) {
                ASSERT_EQ(back->rgba(y, x), l->rgba(inL)) << "pixel at " << d;
                ++compared;
            }
        }
    }
    EXPECT_EQ(compared, cv::countNonZero(l->mask));
    for (std::size_t j = 0; j < kJointCount; ++j) {
        const glm::dvec2 p = back->joints[j] + glm::dvec2(shift.x, shift.y);
        EXPECT_EQ(p, l->joints[j]) << kJointNames[j];
    }
}

TEST_F(Synthetic, A3UnmirroredRegionsAreIdenticalInBothViewsAndTheirKeypointsUnchanged) {
    const auto arrow = static_cast<std::size_t>(partIndex(a, testing::kArrowId));
    // The body (dir None, no mirrored ancestor) minus the arrow, which faces right, and the
    // 2 px band plus inpainting reach around its footprints.
    cv::Mat1b arrowAny = left.partMask[arrow].clone();
    const cv::Mat1b arrowOrig = a.parts[arrow].mask;
    cv::Mat1b arrowOrigLocal(left.mask.size(), std::uint8_t(0));
    const cv::Rect page(0, 0, a.mask.cols, a.mask.rows);
    arrowOrig(left.area & page).copyTo(arrowOrigLocal((left.area & page) - left.area.tl()));
    arrowAny |= arrowOrigLocal;
    cv::dilate(arrowAny, arrowAny, cv::getStructuringElement(cv::MORPH_RECT, {17, 17}));
    const auto body = static_cast<short>(segIndex(a, testing::kBodyId));
    int same = 0;
    for (int y = 0; y < left.mask.rows; ++y) {
        for (int x = 0; x < left.mask.cols; ++x) {
            if (left.segment(y, x) != body || arrowAny(y, x)) {
                continue;
            }
            const cv::Point d = cv::Point(x, y) + left.area.tl() - right.area.tl();
            ASSERT_TRUE(cv::Rect(0, 0, right.mask.cols, right.mask.rows).contains(d));
            ASSERT_EQ(right.segment(d), body);
            ASSERT_EQ(left.rgba(y, x), right.rgba(d));
            ++same;
        }
    }
    EXPECT_GT(same, 20000);
    for (std::size_t j = 0; j < kJointCount; ++j) {
        if (static_cast<Joint>(j) == Joint::Neck) {
            EXPECT_NE(right.joints[j], a.joints[j]);  // in the mirrored head
            EXPECT_TRUE(right.jointMirrored[j]);
            continue;
        }
        EXPECT_EQ(left.joints[j], a.joints[j]) << kJointNames[j];
        EXPECT_EQ(right.joints[j], a.joints[j]) << kJointNames[j];
    }
}

// --- A4: the junction maps onto itself ----------------------------------------------------------

TEST_F(Synthetic, A4TheHeadJunctionIsPreservedRowByRow) {
    auto junction = [](const ViewImage& v, short seg, short other) {
        std::map<int, std::pair<int, int>> rows;  // drawing y -> x range (drawing px)
        for (int y = 1; y + 1 < v.mask.rows; ++y) {
            for (int x = 1; x + 1 < v.mask.cols; ++x) {
                if (v.segment(y, x) != seg) {
                    continue;
                }
                const bool touches = v.segment(y - 1, x) == other || v.segment(y + 1, x) == other ||
                                     v.segment(y, x - 1) == other || v.segment(y, x + 1) == other;
                if (touches) {
                    const int dx = x + v.area.x, dy = y + v.area.y;
                    auto [it, added] = rows.try_emplace(dy, dx, dx);
                    it->second.first = std::min(it->second.first, dx);
                    it->second.second = std::max(it->second.second, dx);
                }
            }
        }
        return rows;
    };
    const auto head = static_cast<short>(segIndex(a, testing::kHeadId));
    const auto body = static_cast<short>(segIndex(a, testing::kBodyId));
    const auto before = junction(left, head, body), after = junction(right, head, body);
    ASSERT_FALSE(before.empty());
    ASSERT_EQ(before.size(), after.size());
    for (const auto& [y, range] : before) {
        ASSERT_TRUE(after.count(y));
        EXPECT_LE(std::abs(after.at(y).first - range.first), 1) << "row " << y;
        EXPECT_LE(std::abs(after.at(y).second - range.second), 1) << "row " << y;
    }
    // The head really moved: the nose is on the other side of the face.
    const auto nose = static_cast<std::size_t>(partIndex(a, testing::kNoseId));
    EXPECT_LT(detail_testing::centroidX(left.partMask[nose]) + left.area.x, 200);
    EXPECT_GT(detail_testing::centroidX(right.partMask[nose]) + right.area.x, 200);
}

// --- A5: foot variants ------------------------------------------------------------------------

TEST_F(Synthetic, A5OneOrientedFootGivesTwoVariantsThatDifferOnlyBelowTheCut) {
    for (const auto& view : rig.views) {
        ASSERT_EQ(view.variants.size(), 2u);
        // The left foot (anatomical) is drawing-right on this front-facing figure.
        EXPECT_EQ(view.variants[0].feet.dr, Dir::Right);
        EXPECT_EQ(view.variants[1].feet.dr, Dir::Left);
        EXPECT_EQ(view.variants[0].feet.dl, Dir::None);
        EXPECT_EQ(view.variantFor(Dir::Left, Dir::Left), 1);
        EXPECT_EQ(view.variantFor(Dir::Right, Dir::Right), 0);
        const auto& t0 = rig.textures[static_cast<std::size_t>(view.variants[0].textureFront)];
        const auto& t1 = rig.textures[static_cast<std::size_t>(view.variants[1].textureFront)];
        ASSERT_EQ(t0.rgba.size(), t1.rgba.size());
        ASSERT_EQ(t0.origin, t1.origin);
        // The cut: perpendicular to the shin (knee (240, 400) -> ankle (240, 462)) at y = 431;
        // the reflected toe stays right of x = 185, the other (round) foot left of it.
        int footBase = 0, footVariant = 0;
        for (int y = 0; y < t0.rgba.rows; ++y) {
            for (int x = 0; x < t0.rgba.cols; ++x) {
                const int dx = x + t0.origin.x, dy = y + t0.origin.y;
                const bool a0 = t0.rgba(y, x)[3] != 0, a1 = t1.rgba(y, x)[3] != 0;
                if (dy < 431) {
                    ASSERT_EQ(t0.rgba(y, x), t1.rgba(y, x))
                        << "knee side differs at " << dx << "," << dy;
                } else if (dx < 185) {
                    ASSERT_EQ(t0.rgba(y, x), t1.rgba(y, x))
                        << "other foot differs at " << dx << "," << dy;
                } else {
                    footBase += a0;
                    footVariant += a1;
                }
            }
        }
        EXPECT_GT(footBase, 2000);
        EXPECT_LE(std::abs(footBase - footVariant), 0.01 * footBase + 8)
            << footBase << " vs " << footVariant;
        // The pointed toe moved from the drawing right to the left of the shin.
        int rightOfShin0 = 0, rightOfShin1 = 0;
        for (int y = 0; y < t0.rgba.rows; ++y) {
            for (int x = 0; x < t0.rgba.cols; ++x) {
                if (x + t0.origin.x > 262 && y + t0.origin.y > 431) {  // shin: 222 to 258
                    rightOfShin0 += t0.rgba(y, x)[3] != 0;
                    rightOfShin1 += t1.rgba(y, x)[3] != 0;
                }
            }
        }
        EXPECT_GT(rightOfShin0, 300);
        EXPECT_EQ(rightOfShin1, 0);
        // Textured meshes per view <= 8.
        std::set<int> tex;
        for (const auto& v : view.variants) {
            tex.insert(v.textureFront);
            tex.insert(v.textureBack);
        }
        EXPECT_LE(tex.size(), 8u);
    }
}

TEST(RigVariants, CountIsTwoToTheNumberOfOrientedFeet) {
    for (Dir l : {Dir::None, Dir::Left}) {
        for (Dir r : {Dir::None, Dir::Right}) {
            Options o;
            o.leftFoot = l;
            o.rightFoot = r;
            o.parts = false;
            auto rig = build(figure(o));
            ASSERT_TRUE(rig) << rig.error().message;
            const std::size_t want = (l != Dir::None ? 2u : 1u) * (r != Dir::None ? 2u : 1u);
            for (const auto& v : rig->views) {
                EXPECT_EQ(v.variants.size(), want);
                std::set<std::pair<int, int>> keys;
                for (const auto& var : v.variants) {
                    keys.insert({static_cast<int>(var.feet.dl), static_cast<int>(var.feet.dr)});
                }
                EXPECT_EQ(keys.size(), want) << "variants repeat a foot combination";
            }
        }
    }
}

// --- A6: anchors ------------------------------------------------------------------------------

TEST_F(Synthetic, A6AnchorsAreExact) {
    for (int vi = 0; vi < 2; ++vi) {
        const ViewImage& v = vi == 0 ? left : right;
        const View& view = rig.views[static_cast<std::size_t>(vi)];
        for (const auto& L : view.parts) {
            const auto p = static_cast<std::size_t>(partIndex(a, L.partId));
            glm::dvec2 want;
            if (v.partMask[p].empty()) {
                glm::dvec2 sum(0);
                int n = 0;
                for (std::size_t q = 0; q < a.parts.size(); ++q) {
                    if (a.parts[q].parent == L.partId &&
                        a.parts[q].parentKind == annotation::ParentKind::Part) {
                        sum += detail_testing::centroid(v.partMask[q]);
                        ++n;
                    }
                }
                ASSERT_GT(n, 0);
                want = sum / static_cast<double>(n);
            } else {
                const cv::Rect b = cv::boundingRect(v.partMask[p]);
                const double midY = b.y + (b.height - 1) / 2.0;
                want = L.effDir == Dir::None   ? detail_testing::centroid(v.partMask[p])
                       : L.effDir == Dir::Left ? glm::dvec2(b.x + b.width - 1, midY)
                                               : glm::dvec2(b.x, midY);
            }
            want += glm::dvec2(v.area.x, v.area.y);
            const glm::dvec2 c(want.x - view.rootPx.x, view.rootPx.y - want.y);
            EXPECT_NEAR(L.anchor.x, c.x, 1e-9) << "part " << L.partId;
            EXPECT_NEAR(L.anchor.y, c.y, 1e-9) << "part " << L.partId;
        }
    }
    // The left view's nose is left-facing: its anchor is on the right side of its box.
    const auto& noseL =
        *std::find_if(rig.views[0].parts.begin(), rig.views[0].parts.end(),
                      [](const PartLayer& p) { return p.partId == testing::kNoseId; });
    EXPECT_EQ(noseL.effDir, Dir::Left);
    EXPECT_NEAR(noseL.anchor.x + rig.views[0].rootPx.x, 178, 1e-9);
}

TEST_F(Synthetic, PartLayersKeepTheirHierarchyTexturesAndKeyviews) {
    for (const auto& view : rig.views) {
        ASSERT_EQ(view.parts.size(), a.parts.size());
        std::map<int, int> layerOf;
        for (std::size_t i = 0; i < view.parts.size(); ++i) {
            const auto& L = view.parts[i];
            layerOf[L.partId] = static_cast<int>(i);
            EXPECT_LT(L.parentLayer, static_cast<int>(i));  // parents first
            const auto& part = a.parts[static_cast<std::size_t>(partIndex(a, L.partId))];
            EXPECT_EQ(L.texture >= 0, !part.mask.empty());
            if (L.texture >= 0) {
                EXPECT_EQ(rig.textures[static_cast<std::size_t>(L.texture)].rgba.size(),
                          L.box.size());
                EXPECT_EQ(rig.textures[static_cast<std::size_t>(L.texture)].origin, L.box.tl());
            }
            if (part.translate == annotation::Translate::None) {
                EXPECT_EQ(L.keyLeft, glm::dmat3(1.0));
            } else {
                // Default keyviews: a shift by 0.35 x half the masked ancestor's width.
                EXPECT_LT(L.keyLeft[2][0], 0);
                EXPECT_GT(L.keyRight[2][0], 0);
                EXPECT_NEAR(L.keyLeft[2][0], -L.keyRight[2][0], 1e-12);
            }
        }
        const auto& eyeL = view.parts[static_cast<std::size_t>(layerOf[testing::kEyeLId])];
        EXPECT_EQ(eyeL.parentLayer, layerOf[testing::kEyesId]);
        EXPECT_TRUE(eyeL.drawn);  // moves with its translating group
        EXPECT_EQ(eyeL.maskedAncestor, -1);
        EXPECT_EQ(eyeL.enclosingSegment, testing::kHeadId);
        EXPECT_EQ(eyeL.attachSegment, testing::kHeadId);
        EXPECT_FALSE(view.parts[static_cast<std::size_t>(layerOf[testing::kNoseId])].drawn);
        EXPECT_FALSE(view.parts[static_cast<std::size_t>(layerOf[testing::kEyesId])].drawn);
        EXPECT_TRUE(view.parts[static_cast<std::size_t>(layerOf[testing::kMouthId])].drawn);
    }
}

TEST(RigKeyviews, AMirroredPartSwapsAndConjugatesEvenWhenOnlyOneTransformIsGiven) {
    // The arrow faces right, so the left view mirrors it (spec 2.8: (F T_R F, F T_L F)). Only
    // its left keyview is given, a shift of +10 px; the right one is the default +delta.
    auto a = figure();
    auto& arrow = a.parts[static_cast<std::size_t>(partIndex(a, testing::kArrowId))];
    arrow.translate = annotation::Translate::Smooth;
    arrow.transformLeft = glm::dmat3(1.0);
    (*arrow.transformLeft)[2][0] = 10.0;
    arrow.transformRight.reset();
    auto built = build(a, {});
    ASSERT_TRUE(built) << built.error().message;
    const auto layer = [&](int view) {
        const auto& parts = built->views[static_cast<std::size_t>(view)].parts;
        return *std::find_if(parts.begin(), parts.end(),
                             [](const PartLayer& p) { return p.partId == testing::kArrowId; });
    };
    const PartLayer inLeft = layer(0), inRight = layer(1);
    ASSERT_TRUE(inLeft.mirrored);
    ASSERT_FALSE(inRight.mirrored);
    // Unmirrored: the given left keyview as drawn, the default right one.
    EXPECT_NEAR(inRight.keyLeft[2][0], 10.0, 1e-12);
    const double delta = inRight.keyRight[2][0];
    EXPECT_GT(delta, 0);
    // Mirrored: the default right keyview becomes the left one, the given left one the right
    // one with its shift negated.
    EXPECT_NEAR(inLeft.keyLeft[2][0], -delta, 1e-9 * delta + 1e-9);
    EXPECT_NEAR(inLeft.keyRight[2][0], -10.0, 1e-12);
}

// --- A7: meshes -------------------------------------------------------------------------------

TEST_F(Synthetic, A7MeshesAreValidQualityMeshesOfTheirMasks) {
    for (const auto& view : rig.views) {
        for (const auto& var : view.variants) {
            detail_testing::expectValidMesh(rig, view, var, report);
        }
    }
}

// --- A8: textures -----------------------------------------------------------------------------

TEST_F(Synthetic, A8TexturesChangeOnlyWhereTheirPartsWereRemoved) {
    for (int vi = 0; vi < 2; ++vi) {
        const View& view = rig.views[static_cast<std::size_t>(vi)];
        // The buttons hide on the back: the back texture differs from the front.
        EXPECT_NE(view.variants[0].textureFront, view.variants[0].textureBack);
        detail_testing::expectTexturesChangeOnlyWhereRemoved(a, vi == 0 ? left : right, rig, view);
    }
}

// --- drawing-side limbs (spec 2.3) and cheap identical views ------------------------------------

TEST_F(Synthetic, LimbsAreNamedByDrawingSide) {
    for (const auto& view : rig.views) {
        // Front-facing: the anatomical right arm is on the drawing left.
        EXPECT_EQ(view.limbs[static_cast<std::size_t>(Limb::LeftArm)][0], Joint::RightShoulder);
        EXPECT_EQ(view.limbs[static_cast<std::size_t>(Limb::RightArm)][2], Joint::LeftHand);
        EXPECT_EQ(view.limbs[static_cast<std::size_t>(Limb::LeftLeg)][1], Joint::RightKnee);
        EXPECT_EQ(view.limbs[static_cast<std::size_t>(Limb::RightLeg)][0], Joint::LeftHip);
        const auto& j = view.joints;
        EXPECT_LT(j[static_cast<std::size_t>(index(Joint::RightShoulder))].x,
                  j[static_cast<std::size_t>(index(Joint::LeftShoulder))].x);
        EXPECT_EQ(j[static_cast<std::size_t>(index(Joint::Root))], glm::dvec2(0, 0));
    }
}

TEST(RigViews, AFigureWithoutCuesGetsTwoIdenticalViewsSharingEverything) {
    Options o;
    o.headCue = false;
    o.parts = false;
    auto rig = build(figure(o));
    ASSERT_TRUE(rig) << rig.error().message;
    EXPECT_TRUE(rig->viewsShared);
    EXPECT_EQ(rig->views[0].side, Dir::Left);
    EXPECT_EQ(rig->views[1].side, Dir::Right);
    ASSERT_EQ(rig->views[0].variants.size(), rig->views[1].variants.size());
    for (std::size_t k = 0; k < rig->views[0].variants.size(); ++k) {
        const auto& a0 = rig->views[0].variants[k];
        const auto& a1 = rig->views[1].variants[k];
        EXPECT_EQ(a0.textureFront, a1.textureFront);
        EXPECT_EQ(a0.textureBack, a1.textureBack);
        EXPECT_EQ(&a0.arap.factors(), &a1.arap.factors());
        EXPECT_EQ(a0.mesh.rest, a1.mesh.rest);
    }
    // Front, back, and two foot variants' front only (no part to remove): 2 textures + background.
    EXPECT_EQ(rig->textures.size(), 3u);
}

// A figure a few pixels tall (a dot of a drawing, or one drawn far from the camera) gets a mesh
// of a few dozen vertices, not one with edges a fraction of a pixel long (995 vertices at 8 px,
// three times the mesh of a 600 px figure, each one costing ARAP time every frame).
TEST(RigBuild, ATinyFigureGetsNoSubPixelMesh) {
    annotation::Annotation a;
    const cv::Size size(40, 40);
    a.image = cv::Mat4b(size, cv::Vec4b(250, 250, 250, 255));
    a.mask = cv::Mat1b::zeros(size);
    cv::ellipse(a.mask, {20, 20}, {6, 10}, 0, 0, 360, 255, cv::FILLED);  // 13 x 21 px
    a.image.setTo(cv::Vec4b(40, 40, 160, 255), a.mask);
    for (int j = 0; j < kJointCount; ++j) {  // a column of joints down the middle, head first
        a.joints[static_cast<std::size_t>(j)] = glm::dvec2(18 + (j % 3) * 2, 12 + j);
    }
    ASSERT_TRUE(annotation::validate(a)) << annotation::validate(a).error().message;
    BuildOptions o;
    o.background = false;
    const auto rig = build(a, o);
    ASSERT_TRUE(rig) << rig.error().message;
    const auto& mesh = rig->views[0].variants[0].mesh;
    EXPECT_LT(mesh.rest.size(), 120u) << "a 21 px figure";
    EXPECT_GE(mesh.rest.size(), 16u) << "every joint is still a vertex";
}

// The story-mode page is drawn stretched over the drawing's own footprint: a big page is stored
// at most 2048 px on its long side, its aspect kept (an 8192 px page alone filled a rig file's
// texture budget and no rig could be saved).
TEST(RigBuild, ABigPagesBackgroundIsStoredAtScreenSize) {
    annotation::Annotation a;
    const cv::Size size(2600, 3400);
    a.image = cv::Mat4b(size, cv::Vec4b(240, 245, 250, 255));
    cv::rectangle(a.image, cv::Rect(0, 3000, 2600, 400), cv::Scalar(90, 140, 60, 255), cv::FILLED);
    a.mask = cv::Mat1b::zeros(size);
    cv::ellipse(a.mask, {1300, 1700}, {200, 500}, 0, 0, 360, 255, cv::FILLED);
    a.image.setTo(cv::Vec4b(40, 40, 160, 255), a.mask);
    for (int j = 0; j < kJointCount; ++j) {
        a.joints[static_cast<std::size_t>(j)] = glm::dvec2(1250 + (j % 3) * 50, 1300 + 50 * j);
    }
    ASSERT_TRUE(annotation::validate(a)) << annotation::validate(a).error().message;
    const auto rig = build(a);
    ASSERT_TRUE(rig) << rig.error().message;
    ASSERT_GE(rig->background, 0);
    const cv::Mat4b& page = rig->textures[static_cast<std::size_t>(rig->background)].rgba;
    EXPECT_EQ(std::max(page.cols, page.rows), 2048);
    EXPECT_NEAR(static_cast<double>(page.cols) / page.rows, 2600.0 / 3400.0, 1e-3);
    EXPECT_EQ(rig->imageSize, size) << "the page keeps the drawing's size";
    // The figure is inpainted out: where it stood, no figure colour is left.
    const cv::Vec4b mid = page(page.rows / 2, page.cols / 2);
    EXPECT_GT(mid[0], 150) << "paper, not the figure's red: " << mid;
}

TEST(RigBuild, RefusesBadDocumentsWithAReason) {
    auto a = figure();
    a.mask = cv::Mat1b();
    EXPECT_FALSE(build(a));
    auto b = figure();
    b.joints[0] = glm::dvec2(std::nan(""), 0);
    EXPECT_FALSE(build(b));
    auto c = figure();
    c.segments[0].mask(cv::Rect(150, 60, 40, 40)).setTo(0);  // no longer a partition
    auto r = build(c);
    ASSERT_FALSE(r);
    EXPECT_FALSE(r.error().message.empty());
    EXPECT_FALSE(buildView(figure(), Dir::None));
}

TEST(RigBuild, JointsJustOutsideTheMaskSnapOntoItAndFarOnesAreNotHandles) {
    Options o;
    o.parts = false;
    auto a = figure(o);
    testing::setJ(a, Joint::LeftHand, 350, 228);  // the arm ends near x = 343: outside
    auto rig = build(a);
    ASSERT_TRUE(rig) << rig.error().message;
    const auto& view = rig->views[0];
    const auto& m = view.variants[0].mesh;
    const auto j = static_cast<std::size_t>(index(Joint::LeftHand));
    ASSERT_GE(m.handle[j], 0);
    EXPECT_EQ(m.rest[static_cast<std::size_t>(m.handle[j])], view.joints[j]);
    EXPECT_LT(glm::length(view.joints[j] - glm::dvec2(150, 92)), 10);
    EXPECT_GT(glm::length(view.joints[j] - glm::dvec2(150, 92)), 3);  // it moved
}

}  // namespace
}  // namespace puppet::rig
