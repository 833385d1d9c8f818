#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Skeleton.hpp>

#include "../image/Synthetic.hpp"

namespace puppet::annotation {
namespace {

TEST(Skeleton, ThinningGivesAOnePixelMedialAxis) {
    cv::Mat1b plus(101, 101, std::uint8_t{0});
    cv::rectangle(plus, cv::Rect(40, 5, 21, 91), 255, cv::FILLED);
    cv::rectangle(plus, cv::Rect(5, 40, 91, 21), 255, cv::FILLED);
    const cv::Mat1b t = thin(plus);
    EXPECT_EQ(t(50, 50), 255) << "the centre is on the axis";
    EXPECT_EQ(t(50, 20), 255);
    EXPECT_EQ(t(20, 50), 255);
    EXPECT_EQ(t(45, 20), 0) << "one pixel wide";
    cv::Mat labels;
    EXPECT_EQ(cv::connectedComponents(t, labels, 8), 2) << "one connected axis";
    EXPECT_EQ(cv::countNonZero(t & ~plus), 0);
}

TEST(Skeleton, StickFigureJointsFromItsMaskAlone) {
    cv::Mat3b page = testing::blankPage({700, 900});
    testing::FigureSpec f;
    f.top = {350, 60};
    f.height = 800;
    const auto truth = testing::drawFigure(page, f);
    const auto fit = fitSkeleton(truth.mask);
    ASSERT_TRUE(fit) << fit.error().message;
    EXPECT_FALSE(fit->fallback);
    EXPECT_GE(fit->ends, 5);
    for (int j = 0; j < kJointCount; ++j) {
        const auto& p = fit->joints[static_cast<std::size_t>(j)];
        EXPECT_LT(cv::norm(cv::Point2d(p.x, p.y) - truth.joints[static_cast<std::size_t>(j)]),
                  0.1 * f.height)
            << kJointNames[static_cast<std::size_t>(j)];
    }
}

// A stick figure drawn with an ordinary pen, 1 to 6 px: a ring for the head, one line for the
// body, each arm and each leg. At the skeleton's working scale (192 px tall) a 6 px line is a
// pixel wide and a 2 px one less than half; the threshold or the opening that cleans the outline
// removed them, left the head alone, and every joint, feet too, went into the head.
TEST(Skeleton, PenLineLimbsOfAStickFigureAreFound) {
    for (int pen : {1, 2, 3, 4, 6}) {
        cv::Mat1b m(1000, 700, std::uint8_t{0});
        cv::circle(m, {350, 130}, 80, 255, pen);  // filled by the figure mask's holes
        cv::circle(m, {350, 130}, 80 - pen, 255, cv::FILLED);
        cv::line(m, {350, 210}, {350, 560}, 255, pen);  // body
        cv::line(m, {350, 330}, {100, 330}, 255, pen);  // right arm
        cv::line(m, {350, 330}, {600, 330}, 255, pen);  // left arm
        cv::line(m, {350, 560}, {200, 950}, 255, pen);  // right leg
        cv::line(m, {350, 560}, {500, 950}, 255, pen);  // left leg
        const auto fit = fitSkeleton(m);
        ASSERT_TRUE(fit) << fit.error().message;
        EXPECT_FALSE(fit->fallback) << pen << " px: " << fit->note;
        const auto at = [&](Joint j) {
            const auto& p = fit->joints[static_cast<std::size_t>(index(j))];
            return cv::Point2d(p.x, p.y);
        };
        // Hands at the arms' ends, feet at the legs' ends (the drawing's right is image left).
        EXPECT_LT(cv::norm(at(Joint::RightHand) - cv::Point2d(100, 330)), 60) << pen << " px";
        EXPECT_LT(cv::norm(at(Joint::LeftHand) - cv::Point2d(600, 330)), 60) << pen << " px";
        EXPECT_LT(cv::norm(at(Joint::RightFoot) - cv::Point2d(200, 950)), 60) << pen << " px";
        EXPECT_LT(cv::norm(at(Joint::LeftFoot) - cv::Point2d(500, 950)), 60) << pen << " px";
        EXPECT_LT(at(Joint::Neck).y, at(Joint::Root).y) << pen << " px";
        EXPECT_GT(at(Joint::Root).y, 400) << pen << " px: the hips are below the arms";
    }
}

TEST(Skeleton, ABlobFallsBackToProportionsInsideIt) {
    cv::Mat1b blob(400, 300, std::uint8_t{0});
    cv::ellipse(blob, {150, 200}, {100, 180}, 0, 0, 360, 255, cv::FILLED);
    const auto fit = fitSkeleton(blob);
    ASSERT_TRUE(fit);
    EXPECT_TRUE(fit->fallback);
    EXPECT_LT(fit->confidence, 0.3);
    for (const auto& p : fit->joints) {
        EXPECT_EQ(blob(static_cast<int>(std::lround(p.y)), static_cast<int>(std::lround(p.x))),
                  255);
    }
    EXPECT_LT(fit->joints[static_cast<std::size_t>(index(Joint::Neck))].y,
              fit->joints[static_cast<std::size_t>(index(Joint::Root))].y);
}

TEST(Skeleton, EmptyMaskIsNoFigure) {
    const auto fit = fitSkeleton(cv::Mat1b(10, 10, std::uint8_t{0}));
    ASSERT_FALSE(fit);
    EXPECT_EQ(fit.error().code, Errc::NoFigure);
}

}  // namespace
}  // namespace puppet::annotation
