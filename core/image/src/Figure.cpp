#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/imgproc.hpp>

#include <puppet/image/Figure.hpp>
#include <puppet/image/MaskOps.hpp>

namespace puppet::image {
namespace {

// A mark 20 times longer than wide.
bool lineShaped(int w, int h) {
    return std::min(w, h) < 0.05 * std::max(w, h);
}

// Closed loops of ink inside the figure that are small against it: a figure drawn by a child
// has a few (eyes, buttons, the gaps between fingers), a scribble has dozens.
int countSmallLoops(const cv::Mat1b& ink, const cv::Mat1b& figure, cv::Rect box) {
    const cv::Mat1b inkBox = eval(ink(box) & figure(box));
    cv::Mat1b bg;
    cv::bitwise_not(inkBox, bg);
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(bg, labels, stats, centroids, 4, CV_32S);
    const double boxArea = static_cast<double>(box.area());
    int loops = 0;
    for (int i = 1; i < n; ++i) {
        const int x = stats.at<int>(i, cv::CC_STAT_LEFT), y = stats.at<int>(i, cv::CC_STAT_TOP);
        const int w = stats.at<int>(i, cv::CC_STAT_WIDTH), h = stats.at<int>(i, cv::CC_STAT_HEIGHT);
        if (x == 0 || y == 0 || x + w == box.width || y + h == box.height) {
            continue;
        }
        const double a = stats.at<int>(i, cv::CC_STAT_AREA);
        // Between a pencil's speckle and a body part's inside.
        if (a >= std::max(12.0, 2e-4 * boxArea) && a <= 0.02 * boxArea) {
            ++loops;
        }
    }
    return loops;
}

}  // namespace

Result<Figure> segmentFigure(const cv::Mat3b& page, const cv::Mat1b& pagePaper,
                             const FigureOptions& o) {
    if (page.empty()) {
        return fail(Errc::NoFigure, "the page is empty");
    }
    auto fitted = paperForPage(pagePaper, page.size());
    if (!fitted) {
        return tl::unexpected(fitted.error());
    }
    const cv::Mat1b paper = std::move(*fitted);
    const cv::Size size = page.size();
    const int side = std::max(size.width, size.height);

    // Ink: darker than its neighbourhood in the darkest channel (colour and pencil alike).
    cv::Mat1b darkest(size);
    for (int y = 0; y < size.height; ++y) {
        const auto* p = page.ptr<cv::Vec3b>(y);
        auto* d = darkest.ptr<std::uint8_t>(y);
        for (int x = 0; x < size.width; ++x) {
            d[x] = std::min({p[x][0], p[x][1], p[x][2]});
        }
    }
    int block = std::min(o.adaptiveBlock, (std::min(size.width, size.height) - 1) | 1);
    block = std::max(3, block | 1);
    cv::Mat1b ink;
    cv::adaptiveThreshold(darkest, ink, 255, cv::ADAPTIVE_THRESH_MEAN_C, cv::THRESH_BINARY_INV,
                          block, o.adaptiveC);
    cv::Mat1b valid;
    if (!paper.empty()) {
        valid = paper;
        ink &= paper;
    }
    const int paperPixels =
        valid.empty() ? static_cast<int>(page.total()) : cv::countNonZero(valid);
    Figure fig;
    fig.ink = ink;
    fig.inkFraction = paperPixels ? cv::countNonZero(ink) / static_cast<double>(paperPixels) : 0.0;
    if (paperPixels == 0) {
        return fail(Errc::NoFigure, "no paper is visible");
    }
    if (fig.inkFraction > o.maxInkFraction) {
        return fail(Errc::NoFigure,
                    "this looks like noise or a texture, not a drawing: " +
                        std::to_string(static_cast<int>(std::lround(fig.inkFraction * 100))) +
                        "% of the paper is marked");
    }

    // Sensor noise on a blank or dim page, dithering, a speckled paper: ink made of specks, which
    // the closing below would join into one page-wide "figure". Strokes are long pieces.
    {
        cv::Mat pieceLabels, pieces, pieceCentres;
        const int m =
            cv::connectedComponentsWithStats(ink, pieceLabels, pieces, pieceCentres, 8, CV_32S);
        double specks = 0, total = 0;
        for (int i = 1; i < m; ++i) {
            const int area = pieces.at<int>(i, cv::CC_STAT_AREA);
            total += area;
            specks += area <= o.speckAreaPx ? area : 0;
        }
        if (total > 0 && specks > o.maxSpeckFraction * total) {
            return fail(Errc::NoFigure,
                        "this looks like speckle or noise, not a drawing: " +
                            std::to_string(static_cast<int>(std::lround(100 * specks / total))) +
                            "% of the marks are specks (more light, a smoother paper)");
        }
    }

    cv::Mat1b marks;
    const cv::Mat k3 = cv::getStructuringElement(cv::MORPH_RECT, {3, 3});
    cv::morphologyEx(ink, marks, cv::MORPH_CLOSE, k3, {-1, -1}, o.closeIterations);
    cv::dilate(marks, marks, k3, {-1, -1}, o.dilateIterations);

    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(marks, labels, stats, centroids, 8, CV_32S);
    const double minArea = 1e-4 * static_cast<double>(page.total());
    const cv::Point2d centre(size.width / 2.0, size.height / 2.0);
    const double halfDiag = std::hypot(size.width, size.height) / 2.0;
    cv::Mat1b validInner;
    if (!valid.empty()) {
        cv::erode(valid, validInner, k3, {-1, -1}, 3);
    }
    int best = -1;
    double bestScore = 0.0, secondScore = 0.0;
    bool bestOffPaper = false;
    for (int i = 1; i < n; ++i) {
        const double area = stats.at<int>(i, cv::CC_STAT_AREA);
        if (area < minArea) {
            continue;
        }
        ++fig.marks;
        const int x = stats.at<int>(i, cv::CC_STAT_LEFT), y = stats.at<int>(i, cv::CC_STAT_TOP);
        const int w = stats.at<int>(i, cv::CC_STAT_WIDTH), h = stats.at<int>(i, cv::CC_STAT_HEIGHT);
        const cv::Point2d c(x + w / 2.0, y + h / 2.0);
        double score = std::sqrt(static_cast<double>(w) * h) * std::sqrt(area);
        score *= 1.0 - 0.5 * std::hypot(c.x - centre.x, c.y - centre.y) / halfDiag;
        // A line (the page's edge, a ruled line, a table edge) is not a figure.
        if (lineShaped(w, h)) {
            score *= 0.1;
        }
        // A sheet's edge (or a frame drawn around the page): large, thin, and its ink lies along
        // its own bounding box.
        const int d = std::max(4, static_cast<int>(0.05 * std::min(w, h)));
        if (w > 0.4 * size.width && h > 0.4 * size.height && w > 2 * d && h > 2 * d &&
            area < 0.2 * static_cast<double>(w) * h) {
            const cv::Rect r(x, y, w, h);
            cv::Mat1b inner(r.size(), std::uint8_t{255});
            inner(cv::Rect(d, d, w - 2 * d, h - 2 * d)).setTo(0);
            const int rimInk = cv::countNonZero(eval((labels(r) == i) & inner));
            if (rimInk > 0.6 * area) {
                continue;
            }
        }
        // Cut by the frame or leaving the paper: most likely the table, a hand or the edge.
        const bool atFrame =
            x <= 1 || y <= 1 || x + w >= size.width - 1 || y + h >= size.height - 1;
        bool offPaper = false;
        if (!validInner.empty()) {
            const cv::Rect r(x, y, w, h);
            const cv::Mat1b outside = eval((labels(r) == i) & ~validInner(r));
            offPaper = cv::countNonZero(outside) > 0;
        }
        const bool border = atFrame || offPaper;
        if (border) {
            score *= 0.35;
        }
        if (score > bestScore) {
            secondScore = bestScore;
            bestScore = score;
            best = i;
            bestOffPaper = offPaper;
        } else if (score > secondScore) {
            secondScore = score;
        }
    }
    if (best < 0) {
        return fail(Errc::NoFigure, "the page is blank: no drawing was found on it");
    }
    // Only lines on the page: the best of them is still one.
    if (lineShaped(stats.at<int>(best, cv::CC_STAT_WIDTH),
                   stats.at<int>(best, cv::CC_STAT_HEIGHT))) {
        return fail(Errc::NoFigure, "this looks like a line, not a figure");
    }
    // Another mark nearly as big and as central: two figures, or a figure in pieces.
    fig.secondFigure = secondScore >= o.secondFigureScore * bestScore;
    fig.leavesPaper = bestOffPaper;
    const cv::Mat1b comp = eval(labels == best);

    // Fill the inside: the holes of the figure, plus those that close when small gaps in its
    // outline are bridged (a child's outline often does not quite meet itself).
    cv::Mat1b mask = fillHoles(comp);
    const int r = std::max(1, static_cast<int>(std::lround(o.gapRadiusFraction * side)));
    if (r >= 2) {
        cv::Mat1b closed;
        cv::morphologyEx(comp, closed, cv::MORPH_CLOSE,
                         cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1}));
        const cv::Mat1b closedFilled = fillHoles(closed);
        // The bridged insides, and the bridges themselves where they border an inside.
        const cv::Mat1b insides = eval(closedFilled & ~closed);
        cv::Mat1b grown;
        cv::dilate(insides, grown, k3, {-1, -1}, r + 1);
        mask |= insides | (closed & grown);
        mask = largestComponent(mask);
    }
    fig.mask = mask;
    fig.box = cv::boundingRect(mask);
    {
        cv::Mat1b near;
        const int nearPx = std::max(3, side / 50);
        cv::dilate(mask, near,
                   cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * nearPx + 1, 2 * nearPx + 1}));
        const cv::Mat1b around = valid.empty() ? eval(~near) : eval(valid & ~near);
        const int aroundPixels = cv::countNonZero(around);
        fig.inkAround =
            aroundPixels ? cv::countNonZero(eval(ink & around)) / static_cast<double>(aroundPixels)
                         : 0.0;
        // The edges of the paper it reaches: the paper's box, which an outlined or template
        // sheet's rim keeps inside the frame (ink is only found on the paper, so against the
        // frame a page-wide mark never reached an edge there).
        const cv::Rect& b = fig.box;
        const cv::Rect pb = valid.empty() ? cv::Rect({0, 0}, size) : cv::boundingRect(valid);
        const int reach = 1 + side / 100;
        const int edges = (b.x <= pb.x + reach) + (b.y <= pb.y + reach) +
                          (b.x + b.width >= pb.x + pb.width - reach) +
                          (b.y + b.height >= pb.y + pb.height - reach);
        const double cover = cv::countNonZero(valid.empty() ? mask : eval(mask & valid)) /
                             static_cast<double>(paperPixels);
        if (edges >= 3 && cover > o.maxPaperCover) {
            return fail(Errc::NoFigure,
                        "this looks like a textured surface, not a drawing on a page: one mark "
                        "covers " +
                            std::to_string(static_cast<int>(std::lround(cover * 100))) +
                            "% of the paper and reaches " + std::to_string(edges) +
                            " of its edges");
        }
        if (fig.inkAround > o.maxInkAround) {
            return fail(Errc::NoFigure,
                        "this looks like a textured surface, not a drawing on a page: " +
                            std::to_string(static_cast<int>(std::lround(fig.inkAround * 100))) +
                            "% of the paper around the marks is marked too");
        }
    }
    if (std::max(fig.box.width, fig.box.height) < o.minFigureFraction * side) {
        return fail(Errc::NoFigure,
                    "only small marks were found: the drawing is too small or too faint (draw "
                    "bigger, with a darker pen)");
    }
    fig.loops = countSmallLoops(ink, mask, fig.box);
    if (fig.loops > o.maxScribbleLoops) {
        return fail(Errc::NoFigure, "this looks like a scribble, not a figure: its lines cross " +
                                        std::string("each other too often (") +
                                        std::to_string(fig.loops) + " small loops)");
    }
    return fig;
}

}  // namespace puppet::image
