#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <puppet/image/Figure.hpp>
#include <puppet/image/MaskOps.hpp>
#include <puppet/image/Quality.hpp>

#include "Synthetic.hpp"

namespace puppet::image {
namespace {

using testing::blankPage;
using testing::drawFigure;
using testing::FigureSpec;
using testing::ip;

cv::Mat3b pageWith(const FigureSpec& f, testing::FigureTruth* truth = nullptr) {
    cv::Mat3b page = blankPage({800, 1000});
    const auto t = drawFigure(page, f);
    if (truth) {
        *truth = t;
    }
    return page;
}

FigureSpec standard() {
    FigureSpec f;
    f.top = {400, 120};
    f.height = 760;
    return f;
}

TEST(Figure, OutlineFigureIsFilled) {
    testing::FigureTruth t;
    const cv::Mat3b page = pageWith(standard(), &t);
    const auto fig = segmentFigure(page);
    ASSERT_TRUE(fig) << fig.error().message;
    EXPECT_GT(iou(fig->mask, t.mask), 0.85);
    EXPECT_EQ(
        fig->mask(ip(t.joints[static_cast<std::size_t>(index(Joint::Torso))]) + cv::Point(0, 60)),
        255)
        << "the inside of the body is part of the figure";
}

TEST(Figure, PencilCrayonMarkerAndColouredIn) {
    struct Style {
        const char* name;
        cv::Scalar ink;
        int stroke;
        bool filled;
    };
    for (const Style& s :
         {Style{"pencil", {150, 150, 150}, 2, false}, Style{"marker", {160, 40, 20}, 8, false},
          Style{"crayon", {40, 120, 230}, 4, false}, Style{"coloured-in", {30, 30, 30}, 4, true}}) {
        FigureSpec f = standard();
        f.ink = s.ink;
        f.stroke = s.stroke;
        f.filled = s.filled;
        testing::FigureTruth t;
        cv::Mat3b page = pageWith(f, &t);
        if (std::string(s.name) == "crayon") {
            // Crayon: the stroke is broken up by the paper's grain.
            std::mt19937 rng(3);
            std::bernoulli_distribution skip(0.3);
            for (int y = 0; y < page.rows; ++y) {
                for (int x = 0; x < page.cols; ++x) {
                    if (t.mask(y, x) && skip(rng)) {
                        page(y, x) = cv::Vec3b(236, 240, 242);
                    }
                }
            }
        }
        const auto fig = segmentFigure(page);
        ASSERT_TRUE(fig) << s.name << ": " << fig.error().message;
        EXPECT_GT(iou(fig->mask, t.mask), 0.85) << s.name;
    }
}

TEST(Figure, SmallGapsInTheOutlineStillFill) {
    testing::FigureTruth t;
    cv::Mat3b page = pageWith(standard(), &t);
    // Break the body's outline on its left side (4 px).
    const cv::Point2d torso = t.joints[static_cast<std::size_t>(index(Joint::Torso))];
    cv::rectangle(page,
                  cv::Rect(static_cast<int>(torso.x) - 110, static_cast<int>(torso.y) + 130, 30, 4),
                  cv::Scalar(236, 240, 242), cv::FILLED);
    const auto fig = segmentFigure(page);
    ASSERT_TRUE(fig) << fig.error().message;
    EXPECT_EQ(fig->mask(static_cast<int>(torso.y) + 140, static_cast<int>(torso.x)), 255);
    EXPECT_GT(iou(fig->mask, t.mask), 0.85);
}

TEST(Figure, TheFigureIsChosenAmongOtherMarks) {
    testing::FigureTruth t;
    FigureSpec f = standard();
    f.top = {430, 140};
    f.height = 700;
    cv::Mat3b page = pageWith(f, &t);
    // A sun in the corner, dots, a ruled line across the page, a mark cut by the page's edge.
    cv::circle(page, {90, 90}, 40, cv::Scalar(30, 160, 230), 4);
    for (int i = 0; i < 8; ++i) {
        cv::circle(page, {60 + 80 * i, 960}, 5, cv::Scalar(40, 40, 40), cv::FILLED);
    }
    cv::line(page, {0, 40}, {799, 40}, cv::Scalar(180, 120, 90), 2);
    cv::rectangle(page, cv::Rect(760, 400, 60, 120), cv::Scalar(40, 40, 40), 5);
    const auto fig = segmentFigure(page);
    ASSERT_TRUE(fig) << fig.error().message;
    EXPECT_GT(iou(fig->mask, t.mask), 0.85);
    EXPECT_GE(fig->marks, 3);
    EXPECT_EQ(fig->mask(90, 90 + 40), 0) << "the sun is not the figure";
    EXPECT_FALSE(fig->secondFigure) << "small marks beside the figure are not a second one";
    EXPECT_FALSE(fig->leavesPaper);
}

TEST(Figure, TwoFiguresAreNoticed) {
    // Two children on one sheet: the larger is taken, and the second is said.
    cv::Mat3b page = blankPage({1000, 800});
    FigureSpec a;
    a.top = {280, 120};
    a.height = 600;
    FigureSpec b = a;
    b.top = {720, 160};
    b.height = 540;
    testing::FigureTruth ta;
    ta = drawFigure(page, a);
    (void)drawFigure(page, b);
    const auto fig = segmentFigure(page);
    ASSERT_TRUE(fig) << fig.error().message;
    EXPECT_TRUE(fig->secondFigure);
    EXPECT_GT(iou(fig->mask, ta.mask), 0.8) << "the larger one (drawn smaller than the others)";
}

TEST(Figure, AFigureRunningOffThePaperIsNoticed) {
    // The paper ends at y = 700 (a sheet seen whole, its lower edge in the photo): the legs run
    // over it.
    FigureSpec f = standard();
    cv::Mat3b page = pageWith(f);
    cv::Mat1b paper(page.size(), std::uint8_t{0});
    paper(cv::Rect(20, 20, page.cols - 40, 680)).setTo(255);
    const auto cut = segmentFigure(page, paper);
    ASSERT_TRUE(cut) << cut.error().message;
    EXPECT_TRUE(cut->leavesPaper);
    paper.setTo(0);
    paper(cv::Rect(20, 20, page.cols - 40, page.rows - 40)).setTo(255);
    const auto whole = segmentFigure(page, paper);
    ASSERT_TRUE(whole) << whole.error().message;
    EXPECT_FALSE(whole->leavesPaper);
}

TEST(Figure, ALineIsNotAFigure) {
    for (const int thick : {2, 12}) {
        cv::Mat3b page = blankPage({800, 1000});
        cv::line(page, {60, 500}, {740, 500}, cv::Scalar(40, 40, 40), thick);
        const auto fig = segmentFigure(page);
        ASSERT_FALSE(fig) << thick;
        EXPECT_EQ(fig.error().code, Errc::NoFigure);
        EXPECT_NE(fig.error().message.find("line"), std::string::npos) << fig.error().message;
    }
}

TEST(Figure, SpeckleIsRefused) {
    // A dim blank page's sensor noise or a speckled paper: dark specks everywhere, which the
    // closing would join into one page-wide mark.
    for (const double density : {0.02, 0.05}) {
        cv::Mat3b page = blankPage({800, 1000});
        std::mt19937 rng(7);
        std::bernoulli_distribution dark(density);
        for (int y = 0; y < page.rows; ++y) {
            for (int x = 0; x < page.cols; ++x) {
                if (dark(rng)) {
                    page(y, x) = cv::Vec3b(70, 70, 70);
                }
            }
        }
        const auto fig = segmentFigure(page);
        ASSERT_FALSE(fig) << density;
        EXPECT_EQ(fig.error().code, Errc::NoFigure);
        EXPECT_NE(fig.error().message.find("speckle"), std::string::npos) << fig.error().message;
    }
}

TEST(Figure, BlankPageIsRefused) {
    cv::Mat3b page = blankPage({800, 1000});
    std::mt19937 rng(1);
    std::uniform_int_distribution<int> d(0, 7);
    for (int y = 0; y < page.rows; ++y) {
        for (int x = 0; x < page.cols; ++x) {
            page(y, x) = cv::Vec3b(static_cast<std::uint8_t>(235 + d(rng)),
                                   static_cast<std::uint8_t>(235 + d(rng)),
                                   static_cast<std::uint8_t>(235 + d(rng)));
        }
    }
    const auto fig = segmentFigure(page);
    ASSERT_FALSE(fig);
    EXPECT_EQ(fig.error().code, Errc::NoFigure);
    EXPECT_NE(fig.error().message.find("blank"), std::string::npos) << fig.error().message;
}

TEST(Figure, NoiseIsRefused) {
    cv::Mat3b page(900, 1200);
    cv::randu(page, cv::Scalar::all(0), cv::Scalar::all(256));
    const auto fig = segmentFigure(page);
    ASSERT_FALSE(fig);
    EXPECT_EQ(fig.error().code, Errc::NoFigure);
    EXPECT_NE(fig.error().message.find("noise"), std::string::npos) << fig.error().message;
}

TEST(Figure, ScribbleIsRefused) {
    for (unsigned seed : {1u, 2u, 3u}) {
        const auto fig = segmentFigure(testing::scribble({800, 1000}, seed));
        ASSERT_FALSE(fig) << "seed " << seed << ": " << fig->loops << " loops";
        EXPECT_EQ(fig.error().code, Errc::NoFigure);
        EXPECT_NE(fig.error().message.find("scribble"), std::string::npos) << fig.error().message;
    }
}

TEST(Figure, TinyMarksAreRefused) {
    cv::Mat3b page = blankPage({800, 1000});
    cv::circle(page, {400, 500}, 20, cv::Scalar(40, 40, 40), 3);
    const auto fig = segmentFigure(page);
    ASSERT_FALSE(fig);
    EXPECT_NE(fig.error().message.find("too small"), std::string::npos) << fig.error().message;
}

TEST(Figure, AStrongGrainOnAnOutlinedSheetIsATexturedSurface) {
    // A photo under heavy sensor noise (sigma 40 grey levels at twice the working scale, 20
    // after it is shrunk): the marks join into one mark over the whole sheet. An outlined
    // sheet's paper leaves out its rim, so that mark never reached the frame's edges and was
    // taken as the figure.
    cv::Mat3b photo = blankPage({1600, 2000});
    FigureSpec f = standard();
    f.top *= 2;
    f.height *= 2;
    f.stroke *= 2;
    drawFigure(photo, f);
    cv::Mat noise(photo.size(), CV_16SC3), noisy;
    cv::randn(noise, cv::Scalar::all(0), cv::Scalar::all(40));
    photo.convertTo(noisy, CV_16SC3);
    noisy += noise;
    noisy.convertTo(photo, CV_8UC3);
    cv::Mat3b page;
    cv::resize(photo, page, {800, 1000}, 0, 0, cv::INTER_AREA);
    cv::Mat1b paper(page.size(), std::uint8_t{0});
    const int rim = 10;  // 1% of the longer side, as findPage leaves out
    paper(cv::Rect(rim, rim, page.cols - 2 * rim, page.rows - 2 * rim)).setTo(255);
    const auto fig = segmentFigure(page, paper);
    ASSERT_FALSE(fig) << "box " << fig->box << ", " << fig->marks << " marks";
    EXPECT_EQ(fig.error().code, Errc::NoFigure);
    EXPECT_NE(fig.error().message.find("textured surface"), std::string::npos)
        << fig.error().message;
}

TEST(Figure, AFigureFillingMostOfAnOutlinedSheetIsStillAFigure) {
    // The guard above is about the whole sheet: a large coloured-in figure is not refused.
    cv::Mat3b page = blankPage({800, 1000});
    FigureSpec f = standard();
    f.top = {400, 30};
    f.height = 940;
    f.filled = true;
    testing::FigureTruth t = drawFigure(page, f);
    cv::Mat1b paper(page.size(), std::uint8_t{0});
    paper(cv::Rect(10, 10, page.cols - 20, page.rows - 20)).setTo(255);
    const auto fig = segmentFigure(page, paper);
    ASSERT_TRUE(fig) << fig.error().message;
    EXPECT_GT(iou(fig->mask, t.mask), 0.85);
}

TEST(Figure, APaperMaskAtTheAnalysisResolutionIsFittedToThePage) {
    // Page::paper has the page's proportions at a lower resolution: `ink &= paper` threw.
    testing::FigureTruth t;
    const cv::Mat3b page = pageWith(standard(), &t);
    cv::Mat1b full(page.size(), std::uint8_t{0});
    full(cv::Rect(16, 16, page.cols - 32, page.rows - 32)).setTo(255);
    cv::Mat1b small;
    cv::resize(full, small, {400, 500}, 0, 0, cv::INTER_NEAREST);
    const auto a = segmentFigure(page, full);
    const auto b = segmentFigure(page, small);
    ASSERT_TRUE(a) << a.error().message;
    ASSERT_TRUE(b) << b.error().message;
    EXPECT_EQ(b->mask.size(), page.size());
    EXPECT_GT(iou(a->mask, b->mask), 0.99);
}

TEST(Figure, APaperMaskOfOtherProportionsIsRefused) {
    const cv::Mat3b page = pageWith(standard());
    for (const cv::Size wrong : {cv::Size(1000, 800), cv::Size(400, 400), cv::Size(20, 40)}) {
        const auto fig = segmentFigure(page, cv::Mat1b(wrong, std::uint8_t{255}));
        ASSERT_FALSE(fig) << wrong;
        EXPECT_EQ(fig.error().code, Errc::InvalidArgument) << wrong;
        EXPECT_NE(fig.error().message.find("proportions"), std::string::npos)
            << fig.error().message;
    }
}

TEST(MaskOps, PaperForPage) {
    const cv::Mat1b paper(362, 512, std::uint8_t{255});
    // The analysis copy of a 1000 x 707 page, and the same mask for its 1414 px copy.
    for (const cv::Size page : {cv::Size(1000, 707), cv::Size(1414, 1000), cv::Size(512, 362)}) {
        const auto fitted = paperForPage(paper, page);
        ASSERT_TRUE(fitted) << page << ": " << fitted.error().message;
        EXPECT_EQ(fitted->size(), page);
    }
    // A page a row taller or shorter is rounding; 10% is another page.
    EXPECT_TRUE(checkPaperFits(paper, {1000, 708}));
    EXPECT_TRUE(checkPaperFits(paper, {1000, 706}));
    EXPECT_FALSE(checkPaperFits(paper, {1000, 780}));
    EXPECT_FALSE(checkPaperFits(paper, {707, 1000})) << "turned";
    EXPECT_FALSE(checkPaperFits(paper, {0, 0}));
    const auto none = paperForPage({}, {1000, 707});
    ASSERT_TRUE(none);
    EXPECT_TRUE(none->empty()) << "no mask stays no mask";
    const auto wrong = paperForPage(paper, {700, 700});
    ASSERT_FALSE(wrong);
    EXPECT_EQ(wrong.error().code, Errc::InvalidArgument);
}

TEST(Quality, BlurIsMeasured) {
    const cv::Mat3b page = pageWith(standard());
    const auto fig = segmentFigure(page);
    ASSERT_TRUE(fig);
    const Sharpness sharp = measureSharpness(page, fig->ink);
    cv::Mat3b blurred;
    cv::GaussianBlur(page, blurred, {0, 0}, 6.0);
    const auto fb = segmentFigure(blurred);
    ASSERT_TRUE(fb) << fb.error().message;
    const Sharpness soft = measureSharpness(blurred, fb->ink);
    EXPECT_LT(sharp.edgeWidthPx, kSoftEdgeWidth);
    EXPECT_GT(soft.edgeWidthPx, kBlurredEdgeWidth);
}

}  // namespace
}  // namespace puppet::image
