#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include <puppet/image/MaskOps.hpp>

namespace puppet::image {

cv::Mat1b binarize(const cv::Mat& m, int threshold) {
    cv::Mat gray;
    if (m.channels() == 1) {
        gray = m;
    } else {
        cv::cvtColor(m, gray, m.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
    }
    if (gray.depth() != CV_8U) {
        gray.convertTo(gray, CV_8U);
    }
    cv::Mat1b out;
    cv::threshold(gray, out, threshold, 255, cv::THRESH_BINARY);
    return out;
}

Status checkPaperFits(const cv::Mat1b& paper, cv::Size page) {
    if (paper.empty() || paper.size() == page) {
        return {};
    }
    const auto sizeText = [](cv::Size s) {
        return std::to_string(s.width) + "x" + std::to_string(s.height);
    };
    if (page.width <= 0 || page.height <= 0) {
        return fail(Errc::InvalidArgument,
                    "a paper mask (" + sizeText(paper.size()) + ") for an empty page");
    }
    // The mask's shorter side as the page's proportions give it from its longer side: within
    // the rounding at the mask's resolution (a pixel, and as much again for the analysis copy's
    // rounding per axis) and at the page's (a pixel there).
    const bool wide = page.width >= page.height;
    const double k = (wide ? paper.cols : paper.rows) /
                     static_cast<double>(wide ? page.width : page.height);  // mask px per page px
    const double shortSide = k * (wide ? page.height : page.width);
    if (std::abs((wide ? paper.rows : paper.cols) - shortSide) > 2.0 + k) {
        return fail(Errc::InvalidArgument, "the paper mask (" + sizeText(paper.size()) +
                                               ") does not have the page's proportions (" +
                                               sizeText(page) + ")");
    }
    return {};
}

Result<cv::Mat1b> paperForPage(const cv::Mat1b& paper, cv::Size page) {
    if (auto st = checkPaperFits(paper, page); !st) {
        return tl::unexpected(st.error());
    }
    if (paper.empty() || paper.size() == page) {
        return paper;
    }
    cv::Mat1b out;
    cv::resize(paper, out, page, 0, 0, cv::INTER_NEAREST);
    return out;
}

cv::Mat1b largestComponent(const cv::Mat1b& m, int* pieces) {
    if (m.empty()) {
        if (pieces) {
            *pieces = 0;
        }
        return {};
    }
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(m, labels, stats, centroids, 8, CV_32S);
    if (pieces) {
        *pieces = n - 1;
    }
    cv::Mat1b out(m.size(), std::uint8_t{0});
    if (n <= 1) {
        return out;
    }
    int best = 1;
    for (int i = 2; i < n; ++i) {
        if (stats.at<int>(i, cv::CC_STAT_AREA) > stats.at<int>(best, cv::CC_STAT_AREA)) {
            best = i;
        }
    }
    out.setTo(255, labels == best);
    return out;
}

cv::Mat1b fillHoles(const cv::Mat1b& m, double maxArea) {
    if (m.empty()) {
        return {};
    }
    // Background components that do not touch the border are holes.
    cv::Mat1b bg;
    cv::bitwise_not(m, bg);
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(bg, labels, stats, centroids, 4, CV_32S);
    std::vector<std::uint8_t> fill(static_cast<std::size_t>(n), 0);
    for (int i = 1; i < n; ++i) {
        const int x = stats.at<int>(i, cv::CC_STAT_LEFT), y = stats.at<int>(i, cv::CC_STAT_TOP);
        const int w = stats.at<int>(i, cv::CC_STAT_WIDTH), h = stats.at<int>(i, cv::CC_STAT_HEIGHT);
        const bool border = x == 0 || y == 0 || x + w == m.cols || y + h == m.rows;
        const double area = stats.at<int>(i, cv::CC_STAT_AREA);
        fill[static_cast<std::size_t>(i)] = !border && (maxArea < 0 || area <= maxArea) ? 1 : 0;
    }
    cv::Mat1b out = m.clone();
    for (int y = 0; y < m.rows; ++y) {
        const int* lab = labels.ptr<int>(y);
        auto* o = out.ptr<std::uint8_t>(y);
        for (int x = 0; x < m.cols; ++x) {
            if (fill[static_cast<std::size_t>(lab[x])]) {
                o[x] = 255;
            }
        }
    }
    return out;
}

double iou(const cv::Mat1b& a, const cv::Mat1b& b) {
    if (a.size() != b.size()) {
        return 0.0;
    }
    cv::Mat1b i, u;
    cv::bitwise_and(a, b, i);
    cv::bitwise_or(a, b, u);
    const int nu = cv::countNonZero(u);
    return nu == 0 ? 0.0 : static_cast<double>(cv::countNonZero(i)) / nu;
}

}  // namespace puppet::image
