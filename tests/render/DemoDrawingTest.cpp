// The demo drawing tool: deterministic, one big figure with a face on a paper page, and a photo
// in which the page lies on a darker table.

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "Drawing.hpp"

namespace puppet::demo {
namespace {

// Pixels clearly darker or more colourful than the paper.
cv::Mat1b ink(const cv::Mat3b& page) {
    cv::Mat1b out(page.size(), 0);
    const cv::Vec3b paper = page(5, 5);
    for (int y = 0; y < page.rows; ++y) {
        for (int x = 0; x < page.cols; ++x) {
            const cv::Vec3b c = page(y, x);
            const int d =
                std::abs(c[0] - paper[0]) + std::abs(c[1] - paper[1]) + std::abs(c[2] - paper[2]);
            out(y, x) = d > 60 ? 255 : 0;
        }
    }
    return out;
}

class DemoDrawing : public ::testing::Test {
protected:
    static void SetUpTestSuite() { page_ = new cv::Mat3b(drawPage(566, 7)); }
    static void TearDownTestSuite() { delete page_; }
    static cv::Mat3b* page_;
};
cv::Mat3b* DemoDrawing::page_ = nullptr;

TEST_F(DemoDrawing, IsTheSameDrawingEveryTimeAndAnotherWithAnotherSeed) {
    const cv::Mat3b again = drawPage(566, 7);
    EXPECT_EQ(cv::norm(*page_, again, cv::NORM_INF), 0.0);
    const cv::Mat3b other = drawPage(566, 8);
    EXPECT_GT(cv::norm(*page_, other, cv::NORM_L1) / static_cast<double>(page_->total()), 1.0);
}

TEST_F(DemoDrawing, HasOneBigFigureInTheMiddleOfAPage) {
    const cv::Mat3b& page = *page_;
    EXPECT_EQ(page.cols, 566);
    EXPECT_NEAR(static_cast<double>(page.rows) / page.cols, 1.414, 0.01) << "A4 proportions";
    cv::Mat1b m = ink(page), closed;
    cv::morphologyEx(m, closed, cv::MORPH_CLOSE,
                     cv::getStructuringElement(cv::MORPH_ELLIPSE, {9, 9}));
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(closed, labels, stats, centroids, 8);
    ASSERT_GE(n, 3) << "the figure and at least one other mark (the sun)";
    int biggest = 1, first = 0, second = 0;
    for (int i = 1; i < n; ++i) {
        const int area = stats.at<int>(i, cv::CC_STAT_AREA);
        if (area > first) {
            second = first;
            first = area;
            biggest = i;
        } else if (area > second) {
            second = area;
        }
    }
    EXPECT_GT(first, 8 * second) << "the figure is by far the largest mark";
    const cv::Rect box(
        stats.at<int>(biggest, cv::CC_STAT_LEFT), stats.at<int>(biggest, cv::CC_STAT_TOP),
        stats.at<int>(biggest, cv::CC_STAT_WIDTH), stats.at<int>(biggest, cv::CC_STAT_HEIGHT));
    EXPECT_GT(box.height, page.rows / 2) << "a tall figure";
    EXPECT_NEAR(box.x + box.width / 2.0, page.cols / 2.0, page.cols * 0.05) << "centred";
    EXPECT_GT(box.width, box.height / 3) << "arms out to the sides";
}

TEST_F(DemoDrawing, HasAFaceWithDarkPupilsAndARedMouth) {
    const cv::Mat3b& page = *page_;
    const double s = 566 / 1131.0;
    for (int side : {-1, 1}) {
        const cv::Vec3b pupil =
            page(static_cast<int>(427 * s), static_cast<int>((566 + side * 56 - side * 3) * s));
        EXPECT_LT(pupil[0] + pupil[1] + pupil[2], 3 * 90) << "dark pupil, side " << side;
    }
    const cv::Vec3b mouth = page(static_cast<int>(530 * s), static_cast<int>(566 * s));
    EXPECT_GT(mouth[2], mouth[1] + 60) << "the smile is red";
    const cv::Vec3b cheekSkin = page(static_cast<int>(440 * s), static_cast<int>(566 * s - 40));
    EXPECT_GT(cheekSkin[2], cheekSkin[0]) << "warm skin between the eyes and the mouth";
}

TEST_F(DemoDrawing, PhotoShowsThePageOnADarkerTable) {
    const cv::Mat3b photo = photograph(*page_, {640, 480}, 7);
    ASSERT_EQ(photo.size(), cv::Size(640, 480));
    auto lum = [&](int x, int y) {
        const cv::Vec3b c = photo(y, x);
        return (c[0] + c[1] + c[2]) / 3;
    };
    EXPECT_GT(lum(320, 60), 170) << "paper near the top of the page";
    EXPECT_LT(lum(10, 10), 120) << "table in the corner";
    EXPECT_GT(photo(10, 10)[2], photo(10, 10)[0]) << "the table is wood-brown";
    EXPECT_LT(lum(630, 470), 120);
}

}  // namespace
}  // namespace puppet::demo
