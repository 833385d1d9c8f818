#include <array>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <puppet/image/Colour.hpp>
#include <puppet/image/Lighting.hpp>
#include <puppet/image/MaskOps.hpp>
#include <puppet/image/Page.hpp>
#include <puppet/image/Template.hpp>

#include "Synthetic.hpp"

namespace puppet::image {
namespace {

using testing::blankPage;
using testing::drawFigure;
using testing::FigureSpec;
using testing::PhotoSpec;
using testing::renderPhoto;

struct PhotoCase {
    const char* name;
    PhotoSpec spec;
};
void PrintTo(const PhotoCase& c, std::ostream* os) {
    *os << c.name;
}

PhotoSpec rotated(double deg, bool hand, bool shadow) {
    PhotoSpec s;
    const cv::Point2f c(800, 600);
    const double a = deg * CV_PI / 180.0;
    // A 600 x 820 sheet, a little keystoned (the top is narrower: perspective).
    const std::array<cv::Point2f, 4> local = {cv::Point2f(-270, -410), cv::Point2f(270, -410),
                                              cv::Point2f(300, 410), cv::Point2f(-300, 410)};
    for (std::size_t i = 0; i < 4; ++i) {
        const auto& p = local[i];
        s.corners[i] = c + cv::Point2f(static_cast<float>(p.x * std::cos(a) - p.y * std::sin(a)),
                                       static_cast<float>(p.x * std::sin(a) + p.y * std::cos(a)));
    }
    s.hand = hand;
    s.shadow = shadow;
    return s;
}

class PageOnTable : public ::testing::TestWithParam<PhotoCase> {};

TEST_P(PageOnTable, IsFoundAndRectified) {
    cv::Mat3b page = blankPage({1200, 1640});
    FigureSpec f;
    f.top = {600, 300};
    f.height = 1000;
    drawFigure(page, f);
    const PhotoSpec& spec = GetParam().spec;
    const cv::Mat3b photo = renderPhoto(page, spec);
    const auto found = findPage(photo);
    ASSERT_TRUE(found) << found.error().message;
    ASSERT_EQ(found->kind, PageKind::Outline);
    EXPECT_FALSE(found->cutOff);
    // The corners in the photo's order TL, TR, BR, BL whatever the rotation: compare as a set.
    double worst = 0;
    for (const auto& t : spec.corners) {
        double best = 1e9;
        for (const auto& c : found->corners) {
            best = std::min(best, std::hypot(c.x - t.x, c.y - t.y));
        }
        worst = std::max(worst, best);
    }
    EXPECT_LT(worst, 12.0) << "corners within 12 px (1% of the photo)";
    // The sheet's proportions survive the rectification (600 x 820 in the photo, about).
    const double aspect = static_cast<double>(std::min(found->size.width, found->size.height)) /
                          std::max(found->size.width, found->size.height);
    EXPECT_NEAR(aspect, 1200.0 / 1640.0, 0.04);
    const cv::Mat3b rect = rectify(photo, *found, 0.5);
    EXPECT_EQ(rect.cols, static_cast<int>(std::lround(found->size.width * 0.5)));
    // No wood left in the rectified page: its border is paper-coloured (less chroma than wood).
    cv::Mat3b lab;
    cv::cvtColor(rect, lab, cv::COLOR_BGR2Lab);
    const cv::Scalar edge = cv::mean(lab(cv::Rect(rect.cols / 2, 5, 10, 10)));
    EXPECT_LT(std::hypot(edge[1] - 128, edge[2] - 128), 15.0);
}

INSTANTIATE_TEST_SUITE_P(
    Page, PageOnTable,
    ::testing::Values(PhotoCase{"Keystoned", rotated(0, false, true)},
                      PhotoCase{"Rotated30", rotated(30, false, true)},
                      PhotoCase{"Rotated90", rotated(90, false, false)},
                      PhotoCase{"UpsideDownWithHand", rotated(180, true, true)},
                      PhotoCase{"RotatedBackWithHand", rotated(-20, true, true)}),
    [](const auto& i) { return std::string(i.param.name); });

TEST(Page, APageThatFillsTheFrameIsUsedAsItIs) {
    cv::Mat3b page = blankPage({800, 1000});
    drawFigure(page, FigureSpec{{400, 150}, 700});
    const auto found = findPage(page);
    ASSERT_TRUE(found) << found.error().message;
    EXPECT_EQ(found->kind, PageKind::Cropped);
    EXPECT_EQ(found->size, page.size());
    EXPECT_EQ(cv::countNonZero(found->paper), static_cast<int>(found->paper.total()));
}

TEST(Page, APageRunningOutOfTheFrameIsReportedCutOff) {
    cv::Mat3b page = blankPage({1200, 1640});
    drawFigure(page, FigureSpec{{600, 300}, 1000});
    PhotoSpec s;
    s.corners = {cv::Point2f(300, -200), cv::Point2f(1300, -150), cv::Point2f(1350, 1050),
                 cv::Point2f(250, 1000)};
    const auto found = findPage(renderPhoto(page, s));
    ASSERT_TRUE(found) << found.error().message;
    EXPECT_TRUE(found->cutOff);
    EXPECT_EQ(found->kind, PageKind::Cropped);
}

TEST(Page, NoPaperIsNoPage) {
    cv::Mat3b wood = renderPhoto(blankPage({10, 10}), [] {
        PhotoSpec s;
        s.corners = {cv::Point2f(-50, -50), cv::Point2f(-40, -50), cv::Point2f(-40, -40),
                     cv::Point2f(-50, -40)};
        return s;
    }());
    const auto found = findPage(wood);
    ASSERT_FALSE(found);
    EXPECT_EQ(found.error().code, Errc::BadImage);
    EXPECT_NE(found.error().message.find("no page"), std::string::npos) << found.error().message;
}

TEST(Page, TooDarkIsSaid) {
    cv::Mat3b page = blankPage({800, 600}, {18, 18, 18});
    const auto found = findPage(page);
    ASSERT_FALSE(found);
    EXPECT_NE(found.error().message.find("too dark"), std::string::npos) << found.error().message;
}

TEST(Page, PaperOnAWhiteSurroundIsFoundByItsEdges) {
    cv::Mat3b photo(1200, 1600, cv::Vec3b(255, 255, 255));
    cv::Mat3b page = blankPage({700, 500}, {215, 228, 232});
    drawFigure(page, FigureSpec{{250, 80}, 380});
    page.copyTo(photo(cv::Rect(450, 250, 700, 500)));
    const auto found = findPage(photo);
    ASSERT_TRUE(found) << found.error().message;
    EXPECT_EQ(found->kind, PageKind::Outline);
    EXPECT_NEAR(found->corners[0].x, 450, 6);
    EXPECT_NEAR(found->corners[0].y, 250, 6);
    EXPECT_NEAR(found->corners[2].x, 1150, 6);
    EXPECT_NEAR(found->corners[2].y, 750, 6);
}

class TemplateSheet : public ::testing::TestWithParam<TemplateLayout> {};
}  // namespace
void PrintTo(const TemplateLayout& l, std::ostream* os) {
    *os << l.pageWidthMm << " x " << l.pageHeightMm << " mm, markers " << l.ids[0] << "-"
        << l.ids[3];
}
namespace {

// The template sheet at 100 px per inch-ish (A4: 827 x 1169 px) with the standard figure on it,
// photographed (1600 x 1250, no shadow) with its corners at `corners`; the sheet in `sheet`,
// the sheet-to-photo homography in `truth`.
cv::Mat3b photoOfTemplate(const TemplateLayout& layout, const std::array<cv::Point2f, 4>& corners,
                          cv::Mat1b* sheet = nullptr, cv::Matx33d* truth = nullptr) {
    const cv::Mat1b paper = renderTemplate(layout, 100.0);
    if (sheet != nullptr) {
        *sheet = paper;
    }
    cv::Mat3b page;
    cv::cvtColor(paper, page, cv::COLOR_GRAY2BGR);
    drawFigure(page, FigureSpec{{413, 250}, 700});
    PhotoSpec s;
    s.corners = corners;
    s.size = {1600, 1250};
    s.shadow = false;
    return renderPhoto(page, s, truth);
}

TEST_P(TemplateSheet, MarkersGiveExactRegistration) {
    if (!haveTemplateSupport()) {
        GTEST_SKIP() << "built without OpenCV aruco";
    }
    const TemplateLayout layout = GetParam();
    cv::Mat1b sheet;
    cv::Matx33d truth;
    const cv::Mat3b photo = photoOfTemplate(layout,
                                            {cv::Point2f(450, 100), cv::Point2f(1200, 160),
                                             cv::Point2f(1260, 1150), cv::Point2f(380, 1120)},
                                            &sheet, &truth);
    ASSERT_FALSE(sheet.empty());
    const auto found = findPage(photo);
    ASSERT_TRUE(found) << found.error().message;
    ASSERT_EQ(found->kind, PageKind::Template);
    // The sheet's own proportions (Letter was rectified as A4, 10% squashed), and its corners
    // (mm -> photo px) agree with the truth within a pixel or two.
    EXPECT_NEAR(found->size.width / static_cast<double>(found->size.height),
                layout.pageWidthMm / layout.pageHeightMm, 0.005);
    const double pxPerMm = sheet.cols / layout.pageWidthMm;
    const double kPage = found->size.width / layout.pageWidthMm;
    const double w = layout.pageWidthMm, h = layout.pageHeightMm;
    for (const cv::Point2d mm :
         {cv::Point2d(0, 0), cv::Point2d(w, 0), cv::Point2d(w, h), cv::Point2d(w / 2, h / 2)}) {
        const cv::Vec3d a = truth * cv::Vec3d(mm.x * pxPerMm, mm.y * pxPerMm, 1.0);
        const cv::Vec3d b = found->pageToImage * cv::Vec3d(mm.x * kPage, mm.y * kPage, 1.0);
        EXPECT_LT(std::hypot(a[0] / a[2] - b[0] / b[2], a[1] / a[2] - b[1] / b[2]), 2.0)
            << "at " << mm;
    }
    // The markers are not paper (they would read as ink).
    cv::Mat1b paper;
    cv::resize(found->paper, paper, found->size, 0, 0, cv::INTER_NEAREST);
    const auto c = layout.markerCornersMm(0);
    EXPECT_EQ(
        paper(static_cast<int>((c[0].y + 10) * kPage), static_cast<int>((c[0].x + 10) * kPage)), 0);
    EXPECT_EQ(paper(paper.rows / 2, paper.cols / 2), 255);
    // The paper mask is at the analysis resolution, as for an outlined sheet (it was the page's
    // full size, which the markers' size alone decides).
    EXPECT_LE(std::max(found->paper.cols, found->paper.rows), PageOptions{}.analysisSide);
    EXPECT_TRUE(checkPaperFits(found->paper, found->size)) << found->paper.size();
}

TEST(Page, ATemplateCutByTheFrameIsPaperOnlyWhereThePhotoSawIt) {
    // Beyond the photo's edge the rectified page repeats that edge: a stroke crossing it became
    // a streak out to the sheet's side, read as ink.
    if (!haveTemplateSupport()) {
        GTEST_SKIP() << "built without OpenCV aruco";
    }
    // The bottom right runs out of the photo.
    const cv::Mat3b photo =
        photoOfTemplate(TemplateLayout{}, {cv::Point2f(450, 100), cv::Point2f(1200, 160),
                                           cv::Point2f(1780, 1150), cv::Point2f(380, 1120)});
    const auto found = findPage(photo);
    ASSERT_TRUE(found) << found.error().message;
    ASSERT_EQ(found->kind, PageKind::Template);
    EXPECT_TRUE(found->cutOff);
    cv::Mat1b paper;
    cv::resize(found->paper, paper, found->size, 0, 0, cv::INTER_NEAREST);
    int seenOutside = 0, paperOutside = 0, paperInside = 0;
    for (int y = 0; y < paper.rows; y += 7) {
        for (int x = 0; x < paper.cols; x += 7) {
            const cv::Vec3d q = found->pageToImage * cv::Vec3d(x, y, 1.0);
            const double u = q[0] / q[2], v = q[1] / q[2];
            const bool inPhoto = u >= 0 && v >= 0 && u < photo.cols && v < photo.rows;
            if (!inPhoto) {
                ++seenOutside;
                paperOutside += paper(y, x) != 0;
            } else if (u > 20 && v > 20 && u < photo.cols - 20 && v < photo.rows - 20) {
                paperInside += paper(y, x) != 0;
            }
        }
    }
    ASSERT_GT(seenOutside, 100) << "the test's sheet must run out of the photo";
    EXPECT_EQ(paperOutside, 0) << "paper where the photo saw nothing";
    EXPECT_GT(paperInside, 1000);
}

// A4 markers 0, 1 and 3 (TL, TR, BL) of `side` px, their corners `gap` px apart, on white.
cv::Mat3b markersOnly(int side, int gap, cv::Size size) {
    cv::Mat1b photo(size, std::uint8_t{255});
    const TemplateLayout layout;
    const std::array<cv::Point, 3> at = {cv::Point(40, 40), cv::Point(40 + side + gap, 40),
                                         cv::Point(40, 40 + side + gap)};
    const std::array<int, 3> which = {0, 1, 3};
    for (std::size_t i = 0; i < 3; ++i) {
        const cv::Mat1b cells = markerCells(layout.ids[static_cast<std::size_t>(which[i])]);
        cv::Mat1b big;
        cv::resize(cells, big, {side, side}, 0, 0, cv::INTER_NEAREST);
        cv::bitwise_not(big, photo(cv::Rect(at[i], cv::Size(side, side))));
    }
    cv::Mat3b out;
    cv::cvtColor(photo, out, cv::COLOR_GRAY2BGR);
    drawFigure(out, FigureSpec{{size.width * 0.75, size.height * 0.55}, size.height * 0.4});
    return out;
}

TEST(Page, MarkersTooBigForTheirSpacingAreNotATemplate) {
    // Three markers of 480 px, 100 px apart: their size says 24 px per mm, a 5040 x 7128 page
    // (and its paper mask) from a 1200 px photo; their spacing says under 4 px per mm. A
    // 7900 px photo made it 1.4 gigapixels, 3 GB and 44 s.
    if (!haveTemplateSupport()) {
        GTEST_SKIP() << "built without OpenCV aruco";
    }
    const cv::Mat3b photo = markersOnly(480, 100, {1200, 1200});
    const auto t = findTemplate(photo);
    EXPECT_FALSE(t) << "registered as a " << t->size << " page";
    const auto page = findPage(photo);
    if (page) {
        EXPECT_NE(page->kind, PageKind::Template);
        EXPECT_LE(std::max(page->size.width, page->size.height),
                  std::hypot(photo.cols, photo.rows));
    }
}

TEST(Page, AStronglyTiltedTemplateIsStillRegistered) {
    // The spacing check follows the perspective: the sheet's far end looks half as wide as its
    // near end.
    if (!haveTemplateSupport()) {
        GTEST_SKIP() << "built without OpenCV aruco";
    }
    const TemplateLayout layout;
    cv::Mat1b sheet;
    cv::Matx33d truth;
    const cv::Mat3b photo = photoOfTemplate(layout,
                                            {cv::Point2f(560, 120), cv::Point2f(1040, 120),
                                             cv::Point2f(1400, 1180), cv::Point2f(200, 1180)},
                                            &sheet, &truth);
    const auto found = findTemplate(photo);
    ASSERT_TRUE(found);
    EXPECT_EQ(found->kind, PageKind::Template);
    const double kPage = found->size.width / layout.pageWidthMm;
    const double pxPerMm = sheet.cols / layout.pageWidthMm;
    for (const cv::Point2d mm : {cv::Point2d(0, 0), cv::Point2d(layout.pageWidthMm, 0),
                                 cv::Point2d(layout.pageWidthMm / 2, layout.pageHeightMm / 2)}) {
        const cv::Vec3d a = truth * cv::Vec3d(mm.x * pxPerMm, mm.y * pxPerMm, 1.0);
        const cv::Vec3d b = found->pageToImage * cv::Vec3d(mm.x * kPage, mm.y * kPage, 1.0);
        EXPECT_LT(std::hypot(a[0] / a[2] - b[0] / b[2], a[1] / a[2] - b[1] / b[2]), 3.0)
            << "at " << mm;
    }
    EXPECT_LE(std::max(found->size.width, found->size.height), std::hypot(photo.cols, photo.rows));
}

INSTANTIATE_TEST_SUITE_P(Page, TemplateSheet, ::testing::Values(a4Layout(), letterLayout()),
                         [](const ::testing::TestParamInfo<TemplateLayout>& sheet) {
                             return std::string(sheet.param.ids[0] == 0 ? "A4" : "Letter");
                         });

TEST(Lighting, UnevenLightAndShadowsBecomeWhitePaper) {
    cv::Mat3b page = blankPage({900, 1200});
    drawFigure(page, FigureSpec{{450, 200}, 800});
    PhotoSpec s;
    s.corners = {cv::Point2f(0, 0), cv::Point2f(900, 0), cv::Point2f(900, 1200),
                 cv::Point2f(0, 1200)};
    s.size = {900, 1200};
    s.lightGradient = 0.5;
    const cv::Mat3b lit = renderPhoto(page, s);
    const cv::Mat3b norm = normalizeLighting(lit);
    cv::Mat1b g0, g1;
    cv::cvtColor(lit, g0, cv::COLOR_BGR2GRAY);
    cv::cvtColor(norm, g1, cv::COLOR_BGR2GRAY);
    // Paper samples in the four corners: spread out before, all near white after.
    std::vector<double> before, after;
    for (const cv::Point p : {cv::Point(40, 40), cv::Point(860, 40), cv::Point(40, 1160),
                              cv::Point(860, 1160), cv::Point(700, 950)}) {
        before.push_back(cv::mean(g0(cv::Rect(p.x - 10, p.y - 10, 20, 20)))[0]);
        after.push_back(cv::mean(g1(cv::Rect(p.x - 10, p.y - 10, 20, 20)))[0]);
    }
    const auto spread = [](const std::vector<double>& v) {
        return *std::max_element(v.begin(), v.end()) - *std::min_element(v.begin(), v.end());
    };
    EXPECT_GT(spread(before), 60.0);
    EXPECT_LT(spread(after), 15.0);
    EXPECT_GT(*std::min_element(after.begin(), after.end()), 235.0);
    // Ink stays dark: the head outline at the top of the head.
    EXPECT_LT(g1(200, 450), 140);
}

TEST(Lighting, APaperMaskOfTheSheetsProportionsIsFittedToThePage) {
    // A 200 x 200 page: table (dark) on the left half, paper on the right; the paper mask is
    // 20 x 20. The table becomes white; the paper is normalized. The mask's rows were read as if
    // they were 200 px long (past its end from row 2 on).
    cv::Mat3b page(200, 200, cv::Vec3b(40, 60, 90));
    page(cv::Rect(100, 0, 100, 200)).setTo(cv::Vec3b(180, 180, 180));
    page(cv::Rect(140, 90, 20, 20)).setTo(cv::Vec3b(40, 40, 40));  // ink on the paper
    cv::Mat1b paper(20, 20, std::uint8_t{0});
    paper(cv::Rect(10, 0, 10, 20)).setTo(255);
    PaperLight light;
    const cv::Mat3b out = normalizeLighting(page, paper, &light);
    ASSERT_EQ(out.size(), page.size());
    EXPECT_EQ(light.field.size(), page.size());
    for (const cv::Point p :
         {cv::Point(50, 0), cv::Point(50, 10), cv::Point(10, 150), cv::Point(99, 199)}) {
        EXPECT_EQ(out(p), cv::Vec3b(255, 255, 255)) << "table at " << p;
    }
    EXPECT_GT(out(20, 120)[0], 240) << "paper";
    EXPECT_LT(out(100, 150)[0], 100) << "ink";
}

TEST(Lighting, APaperMaskOfOtherProportionsGivesNothing) {
    const cv::Mat3b page(200, 200, cv::Vec3b(180, 180, 180));
    for (const cv::Size wrong : {cv::Size(20, 40), cv::Size(200, 100), cv::Size(1, 200)}) {
        PaperLight light;
        light.paperLuma = 1.0;
        EXPECT_TRUE(normalizeLighting(page, cv::Mat1b(wrong, std::uint8_t{255}), &light).empty())
            << wrong;
        EXPECT_TRUE(light.field.empty()) << wrong;
        EXPECT_EQ(light.paperLuma, 0.0) << wrong;
        EXPECT_TRUE(estimatePaperLight(page, cv::Mat1b(wrong, std::uint8_t{255})).field.empty())
            << wrong;
    }
    EXPECT_TRUE(normalizeLighting(cv::Mat3b(), cv::Mat1b(20, 20, std::uint8_t{255})).empty());
}

}  // namespace
}  // namespace puppet::image

namespace puppet::image {
namespace {

TEST(Colour, LabMatchesOpenCv) {
    cv::Mat3b img(64, 64);
    cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(256));
    cv::Mat3b ours = bgrToLab(img), theirs;
    cv::cvtColor(img, theirs, cv::COLOR_BGR2Lab);
    cv::Mat diff;
    cv::absdiff(ours, theirs, diff);
    double worst = 0;
    cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
    EXPECT_LE(worst, 2.0);
}

}  // namespace
}  // namespace puppet::image
