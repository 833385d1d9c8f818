#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include <puppet/image/Quality.hpp>

namespace puppet::image {

Sharpness measureSharpness(const cv::Mat3b& page, const cv::Mat1b& ink) {
    Sharpness s;
    if (page.empty() || ink.empty() || cv::countNonZero(ink) == 0) {
        return s;
    }
    cv::Mat1b gray;
    cv::cvtColor(page, gray, cv::COLOR_BGR2GRAY);
    cv::Mat1s gx, gy;
    cv::Sobel(gray, gx, CV_16S, 1, 0, 3);
    cv::Sobel(gray, gy, CV_16S, 0, 1, 3);
    cv::Mat1b near;
    cv::dilate(ink, near, cv::getStructuringElement(cv::MORPH_RECT, {5, 5}));
    std::vector<float> mags;
    int darkHist[256] = {};
    int darkCount = 0;
    for (int y = 0; y < gray.rows; ++y) {
        for (int x = 0; x < gray.cols; ++x) {
            if (!near(y, x)) {
                continue;
            }
            // Sobel sums 8 times the per-pixel difference across 2 px: /8 is grey levels per px.
            mags.push_back(std::hypot(static_cast<float>(gx(y, x)), static_cast<float>(gy(y, x))) /
                           8.f);
            if (ink(y, x)) {
                ++darkHist[gray(y, x)];
                ++darkCount;
            }
        }
    }
    const auto k = static_cast<std::ptrdiff_t>(0.995 * static_cast<double>(mags.size() - 1));
    std::nth_element(mags.begin(), mags.begin() + k, mags.end());
    const double g = mags[static_cast<std::size_t>(k)];
    int dark = 0;
    for (int v = 0, acc = 0; v < 256; ++v) {
        acc += darkHist[v];
        if (acc >= 0.02 * darkCount) {
            dark = v;
            break;
        }
    }
    // The paper is white after normalization.
    s.contrast = 255.0 - dark;
    s.edgeWidthPx = g > 0 ? s.contrast / g : 1e9;
    return s;
}

}  // namespace puppet::image
