#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include <puppet/image/Colour.hpp>
#include <puppet/image/Lighting.hpp>
#include <puppet/image/MaskOps.hpp>

namespace puppet::image {
namespace {

constexpr int kFieldSide = 96;  // px: the light field is estimated at this size (longer side)

double percentile(const cv::Mat1b& m, const cv::Mat1b& where, double q) {
    int hist[256] = {};
    int n = 0;
    for (int y = 0; y < m.rows; ++y) {
        for (int x = 0; x < m.cols; ++x) {
            if (where.empty() || where(y, x)) {
                ++hist[m(y, x)];
                ++n;
            }
        }
    }
    if (n == 0) {
        return 0.0;
    }
    const double target = q * n;
    int acc = 0;
    for (int v = 0; v < 256; ++v) {
        acc += hist[v];
        if (acc >= target) {
            return v;
        }
    }
    return 255.0;
}

}  // namespace

PaperLight estimatePaperLight(const cv::Mat3b& page, const cv::Mat1b& paper) {
    PaperLight out;
    if (page.empty() || !checkPaperFits(paper, page.size())) {
        return out;
    }
    const double k = std::max(page.cols, page.rows) / static_cast<double>(kFieldSide);
    const cv::Size small(std::max(1, static_cast<int>(std::lround(page.cols / k))),
                         std::max(1, static_cast<int>(std::lround(page.rows / k))));
    cv::Mat3b s;
    cv::resize(page, s, small, 0, 0, cv::INTER_AREA);
    cv::Mat1b sp;
    if (!paper.empty()) {
        cv::resize(paper, sp, small, 0, 0, cv::INTER_AREA);
        cv::threshold(sp, sp, 250, 255, cv::THRESH_BINARY);
    }
    // Ink is averaged into dark cells at this size; the paper candidates are colourless cells
    // close to the local maximum over 15 cells (a sixth of the page: strokes and small filled
    // areas fall below it, a shadow or a light gradient hardly changes over it), and not dark
    // overall.
    const cv::Mat3b lab = bgrToLab(s);
    cv::Mat1b luma(small);
    cv::Mat1b colourless(small);
    for (int y = 0; y < s.rows; ++y) {
        for (int x = 0; x < s.cols; ++x) {
            const auto& l = lab(y, x);
            luma(y, x) = l[0];
            const double a = l[1] - 128.0, b = l[2] - 128.0;
            colourless(y, x) = std::sqrt(a * a + b * b) < 22.0 ? 255 : 0;
        }
    }
    const double p95 = percentile(luma, sp, 0.95);
    out.paperLuma = p95;
    cv::Mat1b localMax;
    cv::dilate(luma, localMax, cv::getStructuringElement(cv::MORPH_RECT, {15, 15}));
    cv::Mat1f w(small, 0.f);
    for (int y = 0; y < s.rows; ++y) {
        for (int x = 0; x < s.cols; ++x) {
            const bool cand = (sp.empty() || sp(y, x)) && colourless(y, x) &&
                              luma(y, x) >= 0.25 * p95 && luma(y, x) >= 0.85 * localMax(y, x);
            w(y, x) = cand ? 1.f : 0.f;
        }
    }
    // Normalized convolution: the weighted mean colour of paper cells around each cell, with a
    // wide fallback where the paper is hidden by large coloured-in areas.
    cv::Mat3f sf;
    s.convertTo(sf, CV_32F);
    cv::Mat3f num;
    cv::Mat1f den;
    std::vector<cv::Mat1f> ch(3);
    cv::split(sf, ch);
    for (auto& c : ch) {
        c = c.mul(w);
    }
    cv::merge(ch, num);
    cv::Mat3f numWide;
    cv::Mat1f denWide;
    cv::GaussianBlur(num, numWide, {0, 0}, 12.0, 12.0, cv::BORDER_REFLECT);
    cv::GaussianBlur(w, denWide, {0, 0}, 12.0, 12.0, cv::BORDER_REFLECT);
    cv::GaussianBlur(num, num, {0, 0}, 3.0, 3.0, cv::BORDER_REFLECT);
    cv::GaussianBlur(w, den, {0, 0}, 3.0, 3.0, cv::BORDER_REFLECT);
    // The global paper colour when no paper cell is seen at all (a page full of colour).
    cv::Scalar global = cv::mean(sf, w > 0.5f);
    if (cv::countNonZero(w) == 0) {
        global = cv::Scalar(p95, p95, p95);
    }
    cv::Mat3f field(small);
    for (int y = 0; y < s.rows; ++y) {
        for (int x = 0; x < s.cols; ++x) {
            const float d = den(y, x), dw = denWide(y, x);
            cv::Vec3f v;
            if (d > 0.05f) {
                v = num(y, x) / d;
            } else if (dw > 0.01f) {
                v = numWide(y, x) / dw;
            } else {
                v = cv::Vec3f(static_cast<float>(global[0]), static_cast<float>(global[1]),
                              static_cast<float>(global[2]));
            }
            for (int c = 0; c < 3; ++c) {
                v[c] = std::max(v[c], 8.f);
            }
            field(y, x) = v;
        }
    }
    cv::GaussianBlur(field, field, {0, 0}, 1.5, 1.5, cv::BORDER_REFLECT);
    cv::resize(field, out.field, page.size(), 0, 0, cv::INTER_LINEAR);
    return out;
}

cv::Mat3b normalizeLighting(const cv::Mat3b& page, const cv::Mat1b& pagePaper, PaperLight* light) {
    const auto fitted = paperForPage(pagePaper, page.size());
    if (page.empty() || !fitted) {
        if (light) {
            *light = {};
        }
        return {};
    }
    const cv::Mat1b& paper = *fitted;
    PaperLight l = estimatePaperLight(page, paper);
    cv::Mat3b out(page.size());
    for (int y = 0; y < page.rows; ++y) {
        const auto* p = page.ptr<cv::Vec3b>(y);
        const auto* f = l.field.ptr<cv::Vec3f>(y);
        const auto* m = paper.empty() ? nullptr : paper.ptr<std::uint8_t>(y);
        auto* o = out.ptr<cv::Vec3b>(y);
        for (int x = 0; x < page.cols; ++x) {
            if (m && !m[x]) {
                o[x] = cv::Vec3b(255, 255, 255);
                continue;
            }
            for (int c = 0; c < 3; ++c) {
                o[x][c] = cv::saturate_cast<std::uint8_t>(255.f * p[x][c] / f[x][c]);
            }
        }
    }
    if (light) {
        *light = std::move(l);
    }
    return out;
}

}  // namespace puppet::image
