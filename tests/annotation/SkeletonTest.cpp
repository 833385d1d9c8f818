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
