// The rig builder's texture fills (core/rig/src/Internal.hpp): inpainting of removed parts and
// the colour of pixels added to thin parts of a mask take the figure's colours only.

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "Internal.hpp"

namespace puppet::rig::detail {
namespace {

// A figure (alpha 255, one colour) on the left, outside it black (alpha 0) as where a view
// grew past the page.
cv::Mat4b halfFigure(cv::Vec4b colour) {
    cv::Mat4b rgba(40, 40, cv::Vec4b(0, 0, 0, 0));
    rgba(cv::Rect(0, 0, 20, 40)).setTo(colour);
    return rgba;
}

TEST(TextureFill, AHoleAtTheFiguresEdgeTakesTheFiguresColourNotTheOutside) {
    const cv::Vec4b skin(230, 180, 120, 255);
    cv::Mat4b rgba = halfFigure(skin);
    cv::Mat1b hole(rgba.size(), std::uint8_t{0});
    hole(cv::Rect(14, 15, 6, 10)).setTo(255);  // an eye removed, touching the figure's edge
    inpaintRgb(rgba, hole, 5);
    for (int y = 15; y < 25; ++y) {
        for (int x = 14; x < 20; ++x) {
            const cv::Vec4b c = rgba(y, x);
            for (int ch = 0; ch < 3; ++ch) {
                EXPECT_NEAR(c[ch], skin[ch], 6) << "at (" << x << ", " << y << ")";
            }
        }
    }
    EXPECT_EQ(rgba(20, 30), cv::Vec4b(0, 0, 0, 0)) << "outside the hole nothing changes";
}

TEST(TextureFill, PixelsAddedInARowTakeTheirNeighboursColour) {
    // A one-pixel-thin run thickened: a row of added pixels, only the first next to the figure.
    const cv::Vec4b foot(60, 120, 200, 255);
    cv::Mat4b front = halfFigure(foot), back = halfFigure(foot);
    cv::Mat1b mask(front.size(), std::uint8_t{0});
    mask(cv::Rect(0, 0, 20, 40)).setTo(255);
    std::vector<cv::Point> added;
    for (int x = 20; x < 26; ++x) {
        added.emplace_back(x, 10);
        mask(10, x) = 255;
    }
    cv::Mat1s segment(front.size(), std::int16_t{-1});
    segment(cv::Rect(0, 0, 20, 40)).setTo(3);
    cv::Mat4b* const images[] = {&front, &back};
    fillAddedPixels(mask, added, images, segment);
    for (const cv::Point& p : added) {
        EXPECT_EQ(front(p), foot) << p;
        EXPECT_EQ(back(p), foot) << p;
        EXPECT_EQ(segment(p), 3) << p;
    }
}

}  // namespace
}  // namespace puppet::rig::detail
