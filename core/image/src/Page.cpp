#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include <opencv2/imgproc.hpp>

#include <puppet/image/Colour.hpp>
#include <puppet/image/MaskOps.hpp>
#include <puppet/image/Page.hpp>
#include <puppet/image/Template.hpp>

namespace puppet::image {
namespace {

double dist(cv::Point2d a, cv::Point2d b) {
    return std::hypot(a.x - b.x, a.y - b.y);
}

// TL, TR, BR, BL from any four points of a convex quadrilateral.
std::array<cv::Point2d, 4> orderCorners(const std::vector<cv::Point2d>& q) {
    std::array<cv::Point2d, 4> c{};
    auto sum = [](cv::Point2d p) {
        return p.x + p.y;
    };
    auto diff = [](cv::Point2d p) {
        return p.x - p.y;
    };
    c[0] = *std::min_element(q.begin(), q.end(), [&](auto a, auto b) { return sum(a) < sum(b); });
    c[2] = *std::max_element(q.begin(), q.end(), [&](auto a, auto b) { return sum(a) < sum(b); });
    c[1] = *std::max_element(q.begin(), q.end(), [&](auto a, auto b) { return diff(a) < diff(b); });
    c[3] = *std::min_element(q.begin(), q.end(), [&](auto a, auto b) { return diff(a) < diff(b); });
    return c;
}

// Refines each side of the quad with a line fitted to the contour points near it, and returns
// the intersections of adjacent lines (sub-pixel corners even when the hull rounds them).
std::vector<cv::Point2d> refineQuad(const std::vector<cv::Point2d>& quad,
                                    const std::vector<cv::Point>& contour) {
    std::array<cv::Vec4f, 4> lines{};
    for (int s = 0; s < 4; ++s) {
        const cv::Point2d a = quad[static_cast<std::size_t>(s)];
        const cv::Point2d b = quad[static_cast<std::size_t>((s + 1) % 4)];
        const double len = dist(a, b);
        const cv::Point2d d = (b - a) / std::max(len, 1e-9);
        std::vector<cv::Point2f> near;
        for (const auto& p : contour) {
            const cv::Point2d v = cv::Point2d(p) - a;
            const double t = v.dot(d);
            const double off = std::abs(v.x * d.y - v.y * d.x);
            // The middle 80% of the side, within 2% of its length: the corners stay out.
            if (t > 0.1 * len && t < 0.9 * len && off < 0.02 * len + 1.5) {
                near.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
            }
        }
        if (near.size() < 8) {
            lines[static_cast<std::size_t>(s)] =
                cv::Vec4f(static_cast<float>(d.x), static_cast<float>(d.y), static_cast<float>(a.x),
                          static_cast<float>(a.y));
        } else {
            cv::fitLine(near, lines[static_cast<std::size_t>(s)], cv::DIST_HUBER, 0, 0.01, 0.01);
        }
    }
    std::vector<cv::Point2d> out;
    for (int s = 0; s < 4; ++s) {
        const auto& l1 = lines[static_cast<std::size_t>((s + 3) % 4)];
        const auto& l2 = lines[static_cast<std::size_t>(s)];
        // p1 + t d1 = p2 + u d2
        const double det = l1[0] * (-l2[1]) - l1[1] * (-l2[0]);
        if (std::abs(det) < 1e-9) {
            out.push_back(quad[static_cast<std::size_t>(s)]);
            continue;
        }
        const double rx = l2[2] - l1[2], ry = l2[3] - l1[3];
        const double t = (rx * (-l2[1]) - ry * (-l2[0])) / det;
        const cv::Point2d p(l1[2] + t * l1[0], l1[3] + t * l1[1]);
        // A refined corner far from the rough one means the fit failed: keep the rough one.
        out.push_back(dist(p, quad[static_cast<std::size_t>(s)]) <
                              0.05 * cv::arcLength(contour, true)
                          ? p
                          : quad[static_cast<std::size_t>(s)]);
    }
    return out;
}

double interiorAngleDeg(cv::Point2d prev, cv::Point2d p, cv::Point2d next) {
    const cv::Point2d a = prev - p, b = next - p;
    const double c = a.dot(b) / std::max(1e-9, std::hypot(a.x, a.y) * std::hypot(b.x, b.y));
    return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / CV_PI;
}

Page pageFromQuad(const std::array<cv::Point2d, 4>& c, PageKind kind) {
    Page page;
    page.kind = kind;
    page.corners = c;
    const double w = std::max(dist(c[0], c[1]), dist(c[3], c[2]));
    const double h = std::max(dist(c[0], c[3]), dist(c[1], c[2]));
    page.size = cv::Size(std::max(1, static_cast<int>(std::lround(w))),
                         std::max(1, static_cast<int>(std::lround(h))));
    const std::vector<cv::Point2f> src = {
        {0.f, 0.f},
        {static_cast<float>(page.size.width), 0.f},
        {static_cast<float>(page.size.width), static_cast<float>(page.size.height)},
        {0.f, static_cast<float>(page.size.height)}};
    std::vector<cv::Point2f> dst;
    for (const auto& p : c) {
        dst.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
    }
    page.pageToImage = cv::Matx33d(cv::getPerspectiveTransform(src, dst));
    return page;
}

// A convex, roughly rectangular quadrilateral fitted to a paper region's outline (analysis px),
// or nothing when the region is not four-sided.
std::optional<std::array<cv::Point2d, 4>> quadOf(const std::vector<cv::Point>& contour,
                                                 const cv::Mat1b& region, cv::Size frame) {
    std::vector<cv::Point> hull;
    cv::convexHull(contour, hull);
    const double perim = cv::arcLength(hull, true);
    std::vector<cv::Point> approx;
    for (double eps = 0.01; eps <= 0.1; eps += 0.01) {
        cv::approxPolyDP(hull, approx, eps * perim, true);
        if (approx.size() <= 4) {
            break;
        }
    }
    if (approx.size() != 4 || !cv::isContourConvex(approx)) {
        return std::nullopt;
    }
    const auto c =
        orderCorners(refineQuad(std::vector<cv::Point2d>(approx.begin(), approx.end()), contour));
    for (std::size_t i = 0; i < 4; ++i) {
        const double ang = interiorAngleDeg(c[(i + 3) % 4], c[i], c[(i + 1) % 4]);
        if (ang < 45.0 || ang > 135.0) {
            return std::nullopt;
        }
    }
    std::vector<cv::Point2f> qf;
    for (const auto& p : c) {
        qf.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
    }
    const double quadArea = cv::contourArea(qf);
    if (quadArea < 0.15 * frame.area()) {
        return std::nullopt;
    }
    if (!region.empty()) {
        const double fill = cv::countNonZero(region) / std::max(1.0, quadArea);
        if (fill < 0.85 || fill > 1.1) {
            return std::nullopt;
        }
    }
    return c;
}

// The mean Lab colour of `lab` where `m` is set.
cv::Scalar meanWhere(const cv::Mat3b& lab, const cv::Mat1b& m) {
    return cv::countNonZero(m) ? cv::mean(lab, m) : cv::Scalar::all(-1000);
}

// The largest convex quadrilateral among the edges (analysis px) that looks like a sheet: away
// from the frame's edge, straight-edged, paper inside, and its inside differs from its outside
// (a box drawn on the sheet does not). `p95`: the frame's 95th percentile of L.
std::optional<std::array<cv::Point2d, 4>> edgeQuad(const cv::Mat3b& lab, cv::Size frame, int p95) {
    cv::Mat1b l;
    cv::extractChannel(lab, l, 0);
    cv::GaussianBlur(l, l, {5, 5}, 0);
    cv::Mat1b edges;
    cv::Canny(l, edges, 10, 30);
    cv::dilate(edges, edges, cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
    std::vector<std::vector<cv::Point>> cs;
    cv::findContours(edges, cs, cv::RETR_LIST, cv::CHAIN_APPROX_SIMPLE);
    const int side = std::max(frame.width, frame.height);
    const int margin = std::max(2, side / 100);
    std::optional<std::array<cv::Point2d, 4>> best;
    double bestArea = 0.0;
    for (const auto& c : cs) {
        if (cv::contourArea(c) < 0.15 * frame.area()) {
            continue;
        }
        auto q = quadOf(c, {}, frame);
        if (!q) {
            continue;
        }
        bool inside = true;
        for (const auto& p : *q) {
            inside = inside && p.x > margin && p.y > margin && p.x < frame.width - 1 - margin &&
                     p.y < frame.height - 1 - margin;
        }
        if (!inside) {
            continue;
        }
        std::vector<cv::Point> poly;
        for (const auto& p : *q) {
            poly.emplace_back(static_cast<int>(std::lround(p.x)),
                              static_cast<int>(std::lround(p.y)));
        }
        const double area = cv::contourArea(poly);
        if (area <= bestArea) {
            continue;
        }
        // Rings 2%..5% of the frame inside and outside the outline, from distance transforms
        // (linear time, unlike wide morphology).
        cv::Mat1b m(frame, std::uint8_t{0});
        cv::fillConvexPoly(m, poly, 255);
        cv::Mat1b notM;
        cv::bitwise_not(m, notM);
        cv::Mat1f dIn, dOut;
        cv::distanceTransform(m, dIn, cv::DIST_L2, 3);
        cv::distanceTransform(notM, dOut, cv::DIST_L2, 3);
        const float d1 = static_cast<float>(std::max(2, side / 50));
        const float d2 = static_cast<float>(std::max(4, side / 20));
        const cv::Mat1b ringIn = eval((dIn >= d1) & (dIn <= d2));
        const cv::Mat1b ringOut = eval((dOut >= d1) & (dOut <= d2));
        const cv::Scalar a = meanWhere(lab, ringIn);
        const cv::Scalar b = meanWhere(lab, ringOut);
        const double dl = std::abs(a[0] - b[0]);
        const double dc = std::hypot(a[1] - b[1], a[2] - b[2]);
        if (b[0] < -999 || (dl < 8.0 && dc < 8.0)) {
            continue;
        }
        // Its inside is paper: bright against the frame's brightest and colourless (a dark box
        // drawn or lying on the sheet is not a sheet).
        if (a[0] < 0.6 * p95 || std::hypot(a[1] - 128.0, a[2] - 128.0) > 20.0) {
            continue;
        }
        // A sheet's edges are straight edges along their whole length; the hull of a drawn
        // figure crosses empty paper.
        cv::Mat1b near;
        cv::dilate(edges, near, cv::getStructuringElement(cv::MORPH_RECT, {5, 5}));
        bool straight = true;
        for (std::size_t e = 0; e < 4 && straight; ++e) {
            const cv::Point2d p0 = (*q)[e], p1 = (*q)[(e + 1) % 4];
            const int steps = std::max(8, static_cast<int>(cv::norm(p1 - p0) / 2.0));
            int on = 0;
            for (int i = 0; i <= steps; ++i) {
                const cv::Point2d pt = p0 + (p1 - p0) * (static_cast<double>(i) / steps);
                const cv::Point ip(static_cast<int>(std::lround(pt.x)),
                                   static_cast<int>(std::lround(pt.y)));
                on += near(std::clamp(ip.y, 0, near.rows - 1), std::clamp(ip.x, 0, near.cols - 1))
                          ? 1
                          : 0;
            }
            straight = on >= 0.7 * (steps + 1);
        }
        if (!straight) {
            continue;
        }
        best = q;
        bestArea = area;
    }
    return best;
}

}  // namespace

cv::Matx33d rectifiedToImage(const Page& page, double scale, cv::Rect roi) {
    const cv::Matx33d s(1.0 / scale, 0, roi.x / scale, 0, 1.0 / scale, roi.y / scale, 0, 0, 1);
    return page.pageToImage * s;
}

cv::Mat3b rectify(const cv::Mat3b& image, const Page& page, double scale, cv::Rect roi) {
    const cv::Size full(static_cast<int>(std::lround(page.size.width * scale)),
                        static_cast<int>(std::lround(page.size.height * scale)));
    if (roi.area() == 0) {
        roi = cv::Rect({0, 0}, full);
    }
    // Downsample the source with area averaging to about twice the output's resolution first:
    // bilinear warping alone would skip thin lines when shrinking more than 2x. The source's
    // px per page px at the page's centre (the homography's local scale) tells how much.
    double mag = 1.0;
    {
        const cv::Matx33d& h = page.pageToImage;
        const cv::Point2d c(page.size.width / 2.0, page.size.height / 2.0);
        const auto map = [&](cv::Point2d p) {
            const cv::Vec3d v = h * cv::Vec3d(p.x, p.y, 1.0);
            return cv::Point2d(v[0] / v[2], v[1] / v[2]);
        };
        const cv::Point2d o = map(c), dx = map(c + cv::Point2d(1, 0)) - o,
                          dy = map(c + cv::Point2d(0, 1)) - o;
        mag = std::sqrt(std::abs(dx.x * dy.y - dx.y * dy.x));
    }
    const double f = std::min(1.0, 2.0 * scale / std::max(mag, 1e-9));
    cv::Mat3b src = image;
    cv::Matx33d toSrc = rectifiedToImage(page, scale, roi);
    if (f < 0.999) {
        // Only the part of the input the output needs is shrunk.
        const cv::Matx33d m = toSrc;
        std::vector<cv::Point2d> pts;
        for (cv::Point2d q : {cv::Point2d(0, 0), cv::Point2d(roi.width, 0),
                              cv::Point2d(roi.width, roi.height), cv::Point2d(0, roi.height)}) {
            const cv::Vec3d v = m * cv::Vec3d(q.x, q.y, 1.0);
            pts.emplace_back(v[0] / v[2], v[1] / v[2]);
        }
        cv::Rect need = cv::boundingRect(std::vector<cv::Point2f>(pts.begin(), pts.end()));
        need.x -= 4;
        need.y -= 4;
        need.width += 8;
        need.height += 8;
        need &= cv::Rect({0, 0}, image.size());
        if (need.area() == 0) {
            return cv::Mat3b(roi.size(), cv::Vec3b(255, 255, 255));
        }
        cv::resize(image(need), src, cv::Size(), f, f, cv::INTER_AREA);
        const cv::Matx33d shrink(src.cols / static_cast<double>(need.width), 0,
                                 -need.x * src.cols / static_cast<double>(need.width), 0,
                                 src.rows / static_cast<double>(need.height),
                                 -need.y * src.rows / static_cast<double>(need.height), 0, 0, 1);
        toSrc = shrink * toSrc;
    }
    cv::Mat3b out;
    cv::warpPerspective(src, out, cv::Mat(toSrc), roi.size(),
                        cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REPLICATE);
    return out;
}

Preview makePreview(const cv::Mat3b& image, int side) {
    Preview p;
    const double k = std::max(image.cols, image.rows) / static_cast<double>(std::max(1, side));
    if (k <= 1.0) {
        p.image = image;
        return p;
    }
    // An integer factor (OpenCV's area averaging has a fast path for it): at most `side`.
    const int f = static_cast<int>(std::ceil(k));
    const cv::Size size(std::max(1, image.cols / f), std::max(1, image.rows / f));
    cv::resize(image, p.image, size, 0, 0, cv::INTER_AREA);
    p.scale = size.width / static_cast<double>(image.cols);
    return p;
}

Page inPreview(const Page& page, const Preview& preview) {
    Page p = page;
    const cv::Matx33d s(preview.scale, 0, 0, 0, preview.scale, 0, 0, 0, 1);
    p.pageToImage = s * page.pageToImage;
    for (auto& c : p.corners) {
        c *= preview.scale;
    }
    return p;
}

Result<Page> findPage(const cv::Mat3b& image, const PageOptions& options) {
    if (image.empty()) {
        return fail(Errc::BadImage, "the image is empty");
    }
    return findPage(image, makePreview(image, 1280), options);
}

Result<Page> findPage(const cv::Mat3b& image, const Preview& preview, const PageOptions& options) {
    if (image.empty() || preview.image.empty()) {
        return fail(Errc::BadImage, "the image is empty");
    }
#ifdef PUPPET_HAVE_ARUCO
    if (options.useTemplate) {
        if (auto t = findTemplate(image, preview.image, preview.scale, options.analysisSide)) {
            return *t;
        }
    }
#endif
    const cv::Mat3b& src = preview.image;
    const double k = std::max(src.cols, src.rows) / static_cast<double>(options.analysisSide);
    cv::Mat3b small;
    if (k > 1.0) {
        cv::resize(src, small,
                   cv::Size(std::max(1, static_cast<int>(std::lround(src.cols / k))),
                            std::max(1, static_cast<int>(std::lround(src.rows / k)))),
                   0, 0, cv::INTER_AREA);
    } else {
        small = src;
    }
    const double sx = image.cols / static_cast<double>(small.cols);
    const double sy = image.rows / static_cast<double>(small.rows);

    // Paper-likeness: bright and colourless (Lab, 8-bit: L 0..255, a and b centred at 128).
    const cv::Mat3b lab = bgrToLab(small);
    cv::Mat1b chroma(small.size());
    for (int y = 0; y < lab.rows; ++y) {
        const auto* l = lab.ptr<cv::Vec3b>(y);
        auto* c = chroma.ptr<std::uint8_t>(y);
        for (int x = 0; x < lab.cols; ++x) {
            const double a = l[x][1] - 128.0, b = l[x][2] - 128.0;
            c[x] = cv::saturate_cast<std::uint8_t>(std::sqrt(a * a + b * b));
        }
    }
    // Bright against the brightest paper (a shadow and uneven light may take 60% away) and
    // colourless (white balance makes paper grey; tables, hands and skin have colour).
    int hist[256] = {};
    for (int y = 0; y < lab.rows; ++y) {
        for (int x = 0; x < lab.cols; ++x) {
            ++hist[lab(y, x)[0]];
        }
    }
    int p95 = 255;
    for (int v = 0, acc = 0; v < 256; ++v) {
        acc += hist[v];
        if (acc >= 0.95 * static_cast<double>(lab.total())) {
            p95 = v;
            break;
        }
    }
    cv::Mat1b bright(small.size());
    for (int y = 0; y < lab.rows; ++y) {
        for (int x = 0; x < lab.cols; ++x) {
            bright(y, x) = lab(y, x)[0] >= 0.4 * p95 && chroma(y, x) < 20 ? 255 : 0;
        }
    }
    if (p95 < 40) {
        return refuse(Refusal::TooDark, "the photo is too dark: no paper can be seen (more light)");
    }
    const int side = std::max(small.cols, small.rows);
    // The background is what is not paper-like, wide (an opening of 3% of the frame removes ink
    // strokes) and reaches the frame's edge: the table, hands, the camera's surroundings. The
    // paper is the rest; a drawing that crosses the paper keeps it in one piece.
    cv::Mat1b notPaper;
    cv::bitwise_not(bright, notPaper);
    const int ko = std::max(3, side * 3 / 100) | 1;
    cv::morphologyEx(notPaper, notPaper, cv::MORPH_OPEN,
                     cv::getStructuringElement(cv::MORPH_ELLIPSE, {ko, ko}));
    cv::Mat1b background(small.size(), std::uint8_t{0});
    {
        cv::Mat labels, stats, centroids;
        const int n =
            cv::connectedComponentsWithStats(notPaper, labels, stats, centroids, 8, CV_32S);
        for (int i = 1; i < n; ++i) {
            const int x = stats.at<int>(i, cv::CC_STAT_LEFT), y = stats.at<int>(i, cv::CC_STAT_TOP);
            const int w = stats.at<int>(i, cv::CC_STAT_WIDTH);
            const int h = stats.at<int>(i, cv::CC_STAT_HEIGHT);
            const bool edge = x == 0 || y == 0 || x + w == small.cols || y + h == small.rows;
            if (edge &&
                stats.at<int>(i, cv::CC_STAT_AREA) >= 0.01 * static_cast<double>(small.total())) {
                background.setTo(255, labels == i);
            }
        }
    }
    cv::Mat1b paperRegion;
    cv::bitwise_not(background, paperRegion);
    cv::Mat1b comp = fillHoles(largestComponent(paperRegion));
    const double frame = static_cast<double>(small.total());
    const double areaFrac = cv::countNonZero(comp) / frame;
    if (areaFrac < 0.15) {
        return refuse(Refusal::NoPage,
                      "no page: no sheet of paper found (nothing bright and colourless covers 15% "
                      "of the frame)");
    }
    {
        // Paper is colourless: a median chroma above 20 (8-bit Lab units) is a coloured surface
        // or noise, not a sheet of paper.
        std::vector<std::uint8_t> c;
        c.reserve(static_cast<std::size_t>(cv::countNonZero(comp)));
        for (int y = 0; y < comp.rows; ++y) {
            for (int x = 0; x < comp.cols; ++x) {
                if (comp(y, x)) {
                    c.push_back(chroma(y, x));
                }
            }
        }
        std::nth_element(c.begin(), c.begin() + static_cast<std::ptrdiff_t>(c.size() / 2), c.end());
        if (c[c.size() / 2] > 20) {
            return refuse(Refusal::NoPage,
                          "no page: the brightest region is too colourful to be a sheet of paper "
                          "(noise, a coloured surface or a photo without paper)");
        }
    }

    // Which frame edges does the paper touch (more than 5% of that edge)?
    const auto touches = [&](cv::Mat1b line) {
        return cv::countNonZero(line) > 0.05 * static_cast<double>(line.total());
    };
    const bool touchTop = touches(comp.row(0)), touchBottom = touches(comp.row(comp.rows - 1));
    const bool touchLeft = touches(comp.col(0)), touchRight = touches(comp.col(comp.cols - 1));
    const bool touching = touchTop || touchBottom || touchLeft || touchRight;

    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(comp.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    const auto& contour = *std::max_element(contours.begin(), contours.end(), [](auto& a, auto& b) {
        return cv::contourArea(a) < cv::contourArea(b);
    });

    std::optional<std::array<cv::Point2d, 4>> quad;
    if (!touching) {
        quad = quadOf(contour, comp, small.size());
    }
    if (!quad) {
        // A sheet on a bright surround (a white table, a scanner lid) is not separated by
        // brightness: look for its outline among the edges.
        quad = edgeQuad(lab, small.size(), p95);
    }
    if (quad) {
        std::array<cv::Point2d, 4> full{};
        for (std::size_t i = 0; i < 4; ++i) {
            full[i] = {(*quad)[i].x * sx, (*quad)[i].y * sy};
        }
        Page page = pageFromQuad(full, PageKind::Outline);
        // Paper: the whole rectified sheet less a 1% rim (the sheet's edge casts a dark line
        // that is not ink), at the analysis resolution.
        const double ps =
            std::min(1.0, options.analysisSide /
                              static_cast<double>(std::max(page.size.width, page.size.height)));
        const cv::Size psz(std::max(1, static_cast<int>(std::lround(page.size.width * ps))),
                           std::max(1, static_cast<int>(std::lround(page.size.height * ps))));
        page.paper = cv::Mat1b(psz, std::uint8_t{0});
        const int rim = std::max(2, std::max(psz.width, psz.height) / 100);
        cv::rectangle(page.paper, cv::Rect(rim, rim, psz.width - 2 * rim, psz.height - 2 * rim),
                      255, cv::FILLED);
        return page;
    }

    // No clean outline: the paper region as it is, no perspective correction.
    const cv::Rect box = cv::boundingRect(comp);
    const cv::Rect fullBox(
        static_cast<int>(std::floor(box.x * sx)), static_cast<int>(std::floor(box.y * sy)),
        static_cast<int>(std::ceil(box.width * sx)), static_cast<int>(std::ceil(box.height * sy)));
    const cv::Rect clipped = fullBox & cv::Rect({0, 0}, image.size());
    Page page = pageFromQuad(
        {cv::Point2d(clipped.x, clipped.y), cv::Point2d(clipped.x + clipped.width, clipped.y),
         cv::Point2d(clipped.x + clipped.width, clipped.y + clipped.height),
         cv::Point2d(clipped.x, clipped.y + clipped.height)},
        PageKind::Cropped);
    page.size = clipped.size();
    page.pageToImage = cv::Matx33d(1, 0, clipped.x, 0, 1, clipped.y, 0, 0, 1);
    page.cutOff = touching;
    // Paper: the region's convex hull (a sheet is convex: a coloured-in figure reaching the
    // frame's edge stays on it, a table beside the sheet does not), grown by 3% of the frame so
    // that ink at its edge stays in (analysis resolution, cropped to the page).
    cv::Mat1b hull(comp.size(), std::uint8_t{0});
    {
        std::vector<cv::Point> points;
        cv::convexHull(contour, points);
        cv::fillConvexPoly(hull, points, 255);
    }
    const int kg = std::max(3, side * 3 / 100) | 1;
    cv::Mat1b grown;
    cv::dilate(hull, grown, cv::getStructuringElement(cv::MORPH_ELLIPSE, {kg, kg}));
    // The growth never takes in the surround: a sheet lying askew and running out of the frame
    // had a band of table along its edges, and that band's dark edge outscored the child's
    // drawing as the "figure".
    grown.setTo(0, background);
    grown |= hull;
    page.paper = grown(box).clone();
    return page;
}

}  // namespace puppet::image
