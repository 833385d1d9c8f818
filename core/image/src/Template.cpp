#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include <puppet/image/Read.hpp>
#include <puppet/image/Template.hpp>
#ifdef PUPPET_HAVE_ARUCO
#include <opencv2/aruco.hpp>
#endif

namespace puppet::image {

std::array<cv::Point2d, 4> TemplateLayout::markerCornersMm(int i) const {
    const double m = markerMm;
    cv::Point2d tl;
    switch (i) {
        case 0:
            tl = {marginMm, marginMm};
            break;
        case 1:
            tl = {pageWidthMm - marginMm - m, marginMm};
            break;
        case 2:
            tl = {pageWidthMm - marginMm - m, pageHeightMm - marginMm - m};
            break;
        default:
            tl = {marginMm, pageHeightMm - marginMm - m};
            break;
    }
    return {tl, tl + cv::Point2d(m, 0), tl + cv::Point2d(m, m), tl + cv::Point2d(0, m)};
}

TemplateLayout a4Layout() {
    return {};
}

TemplateLayout letterLayout() {
    TemplateLayout l;
    l.pageWidthMm = 215.9;
    l.pageHeightMm = 279.4;
    l.ids = {4, 5, 6, 7};
    return l;
}

#ifdef PUPPET_HAVE_ARUCO

namespace {
cv::Ptr<cv::aruco::Dictionary> dictionary() {
    return cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
}
}  // namespace

bool haveTemplateSupport() {
    return true;
}

cv::Mat1b markerCells(int id) {
    const auto dict = dictionary();
    const int cells = dict->markerSize + 2;
    cv::Mat img;
    cv::aruco::drawMarker(dict, id, cells, img, 1);
    cv::Mat1b out;
    cv::bitwise_not(img, out);
    return out;
}

cv::Mat1b renderTemplate(const TemplateLayout& layout, double dpi) {
    const double pxPerMm = dpi / 25.4;
    cv::Mat1b page(static_cast<int>(std::lround(layout.pageHeightMm * pxPerMm)),
                   static_cast<int>(std::lround(layout.pageWidthMm * pxPerMm)), std::uint8_t{255});
    for (int i = 0; i < 4; ++i) {
        const cv::Mat1b cells = markerCells(layout.ids[static_cast<std::size_t>(i)]);
        const auto c = layout.markerCornersMm(i);
        const double cell = layout.markerMm / cells.cols;
        for (int r = 0; r < cells.rows; ++r) {
            for (int q = 0; q < cells.cols; ++q) {
                if (!cells(r, q)) {
                    continue;
                }
                const cv::Point p0(static_cast<int>(std::lround((c[0].x + q * cell) * pxPerMm)),
                                   static_cast<int>(std::lround((c[0].y + r * cell) * pxPerMm)));
                const cv::Point p1(
                    static_cast<int>(std::lround((c[0].x + (q + 1) * cell) * pxPerMm)),
                    static_cast<int>(std::lround((c[0].y + (r + 1) * cell) * pxPerMm)));
                cv::rectangle(page, cv::Rect(p0, p1), 0, cv::FILLED);
            }
        }
    }
    return page;
}

namespace {

struct Markers {
    std::vector<std::vector<cv::Point2f>> corners;  // per marker, preview px
    std::vector<int> ids;
};

std::optional<Markers> detect(const cv::Mat3b& preview) {
    cv::Mat gray;
    cv::cvtColor(preview, gray, cv::COLOR_BGR2GRAY);
    Markers m;
    std::vector<std::vector<cv::Point2f>> rejected;
    auto params = cv::aruco::DetectorParameters::create();
    params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
    try {
        cv::aruco::detectMarkers(gray, dictionary(), m.corners, m.ids, params, rejected);
    } catch (const cv::Exception&) {
        return std::nullopt;
    }
    return m;
}

// Detect on a copy of at most 1280 px (fast), then refine the corners at full resolution.
double previewScaleOf(const cv::Mat3b& image, cv::Mat3b& small) {
    const double k = std::max(1.0, std::max(image.cols, image.rows) / 1280.0);
    if (k > 1.0) {
        cv::resize(image, small, cv::Size(), 1.0 / k, 1.0 / k, cv::INTER_AREA);
    } else {
        small = image;
    }
    return 1.0 / k;
}

// Marker centres may lie this far (a fraction of their distance) from where the markers' own
// size and orientation put them.
constexpr double kMaxSpacingError = 0.25;

std::optional<Page> registerSheet(const cv::Mat3b& image, const Markers& markers,
                                  double previewScale, const TemplateLayout& layout, int paperSide);

}  // namespace

std::optional<Page> findTemplate(const cv::Mat3b& image) {
    cv::Mat3b small;
    const double s = previewScaleOf(image, small);
    return findTemplate(image, small, s);
}

std::optional<Page> findTemplate(const cv::Mat3b& image, const TemplateLayout& layout) {
    cv::Mat3b small;
    const double s = previewScaleOf(image, small);
    return findTemplate(image, small, s, layout);
}

std::optional<Page> findTemplate(const cv::Mat3b& image, const cv::Mat3b& preview,
                                 double previewScale, const TemplateLayout& layout, int paperSide) {
    const auto markers = detect(preview);
    return markers ? registerSheet(image, *markers, previewScale, layout, paperSide) : std::nullopt;
}

std::optional<Page> findTemplate(const cv::Mat3b& image, const cv::Mat3b& preview,
                                 double previewScale, int paperSide) {
    const auto markers = detect(preview);
    if (!markers) {
        return std::nullopt;
    }
    // The sheet with the most of its markers in the photo.
    std::optional<TemplateLayout> best;
    std::size_t bestCount = 0;
    for (const TemplateLayout& l : {a4Layout(), letterLayout()}) {
        const auto n = static_cast<std::size_t>(std::count_if(
            markers->ids.begin(), markers->ids.end(),
            [&](int id) { return std::find(l.ids.begin(), l.ids.end(), id) != l.ids.end(); }));
        if (n > bestCount) {
            bestCount = n;
            best = l;
        }
    }
    return best ? registerSheet(image, *markers, previewScale, *best, paperSide) : std::nullopt;
}

namespace {

std::optional<Page> registerSheet(const cv::Mat3b& image, const Markers& markers,
                                  double previewScale, const TemplateLayout& layout,
                                  int paperSide) {
    const double k = 1.0 / previewScale;  // input px per preview px
    const auto& ids = markers.ids;
    const auto& corners = markers.corners;
    std::vector<cv::Point2f> img, mm;
    int found = 0;
    std::array<bool, 4> seen{};
    for (std::size_t m = 0; m < ids.size(); ++m) {
        const auto it = std::find(layout.ids.begin(), layout.ids.end(), ids[m]);
        if (it == layout.ids.end()) {
            continue;
        }
        const int i = static_cast<int>(it - layout.ids.begin());
        if (seen[static_cast<std::size_t>(i)]) {
            return std::nullopt;  // the same marker twice: not our sheet
        }
        seen[static_cast<std::size_t>(i)] = true;
        ++found;
        const auto ref = layout.markerCornersMm(i);
        for (int c = 0; c < 4; ++c) {
            const cv::Point2f p = corners[m][static_cast<std::size_t>(c)] * static_cast<float>(k);
            img.push_back(p);
            mm.emplace_back(static_cast<float>(ref[static_cast<std::size_t>(c)].x),
                            static_cast<float>(ref[static_cast<std::size_t>(c)].y));
        }
    }
    if (found < 3) {
        return std::nullopt;
    }
    if (k > 1.0) {
        // Sub-pixel refinement at full resolution, in small windows around each corner.
        const int win = std::max(3, static_cast<int>(std::lround(2 * k)));
        for (auto& p : img) {
            const cv::Rect r(static_cast<int>(p.x) - 3 * win, static_cast<int>(p.y) - 3 * win,
                             6 * win + 1, 6 * win + 1);
            if ((r & cv::Rect({0, 0}, image.size())) != r) {
                continue;
            }
            cv::Mat g;
            cv::cvtColor(image(r), g, cv::COLOR_BGR2GRAY);
            std::vector<cv::Point2f> one{
                p - cv::Point2f(static_cast<float>(r.x), static_cast<float>(r.y))};
            cv::cornerSubPix(
                g, one, cv::Size(win, win), cv::Size(-1, -1),
                cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 20, 0.01));
            p = one[0] + cv::Point2f(static_cast<float>(r.x), static_cast<float>(r.y));
        }
    }
    // Each marker's local scale (photo px per sheet mm along the sheet's x and y, from its
    // sides) and its centre. The markers' spacing must agree with their size: three large
    // markers close together (cut out, a close-up, a crafted image) otherwise gave a page many
    // times the photo, gigapixels. Between two markers the photo's scale changes with the
    // perspective; the mean of the two ends follows it within a few percent for a sheet whose
    // far end looks half as large as its near end.
    const double side = layout.markerMm;
    std::vector<cv::Point2d> centre, centreMm, ex, ey;
    double sidePx = 0.0;
    for (std::size_t g = 0; g < img.size(); g += 4) {
        const auto at = [&](std::size_t c) {
            return cv::Point2d(img[g + c]);
        };
        const auto atMm = [&](std::size_t c) {
            return cv::Point2d(mm[g + c]);
        };
        centre.push_back((at(0) + at(1) + at(2) + at(3)) / 4.0);
        centreMm.push_back((atMm(0) + atMm(1) + atMm(2) + atMm(3)) / 4.0);
        ex.push_back((at(1) - at(0) + at(2) - at(3)) / (2.0 * side));
        ey.push_back((at(3) - at(0) + at(2) - at(1)) / (2.0 * side));
        for (std::size_t c = 0; c < 4; ++c) {
            sidePx += cv::norm(at(c) - at((c + 1) % 4));
        }
    }
    for (std::size_t a = 0; a < centre.size(); ++a) {
        for (std::size_t b = a + 1; b < centre.size(); ++b) {
            const cv::Point2d d = centreMm[b] - centreMm[a];
            const cv::Point2d expected =
                (ex[a] + ex[b]) * (d.x / 2.0) + (ey[a] + ey[b]) * (d.y / 2.0);
            if (cv::norm(centre[b] - centre[a] - expected) >
                kMaxSpacingError * cv::norm(expected)) {
                return std::nullopt;
            }
        }
    }
    // Page px per mm from the markers' size in the photo (keeps the photo's resolution), at
    // most the photo's diagonal on the page's longer side.
    sidePx /= static_cast<double>(img.size());
    const double longMm = std::max(layout.pageWidthMm, layout.pageHeightMm);
    const double maxLongPx =
        std::min(std::hypot(image.cols, image.rows), static_cast<double>(kMaxInputSide));
    const double pxPerMm = std::min(sidePx / side, maxLongPx / longMm);
    std::vector<cv::Point2f> pagePx;
    for (const auto& q : mm) {
        pagePx.emplace_back(static_cast<float>(q.x * pxPerMm), static_cast<float>(q.y * pxPerMm));
    }
    const cv::Mat h = cv::findHomography(pagePx, img, 0);
    if (h.empty()) {
        return std::nullopt;
    }
    Page page;
    page.kind = PageKind::Template;
    page.pageToImage = cv::Matx33d(h);
    page.size = cv::Size(static_cast<int>(std::lround(layout.pageWidthMm * pxPerMm)),
                         static_cast<int>(std::lround(layout.pageHeightMm * pxPerMm)));
    const std::array<cv::Point2d, 4> pc = {cv::Point2d(0, 0), cv::Point2d(page.size.width, 0),
                                           cv::Point2d(page.size.width, page.size.height),
                                           cv::Point2d(0, page.size.height)};
    for (int i = 0; i < 4; ++i) {
        const cv::Vec3d v = page.pageToImage * cv::Vec3d(pc[static_cast<std::size_t>(i)].x,
                                                         pc[static_cast<std::size_t>(i)].y, 1.0);
        page.corners[static_cast<std::size_t>(i)] = {v[0] / v[2], v[1] / v[2]};
        const auto& c = page.corners[static_cast<std::size_t>(i)];
        page.cutOff = page.cutOff || c.x < 0 || c.y < 0 || c.x > image.cols || c.y > image.rows;
    }
    // Paper: the sheet less the markers (with a 2 mm halo) and a 1% rim, at the analysis
    // resolution (at most paperSide px on the longer side, as for an outlined sheet).
    const double ps =
        std::min(1.0, paperSide / static_cast<double>(std::max(page.size.width, page.size.height)));
    const cv::Size psz(std::max(1, static_cast<int>(std::lround(page.size.width * ps))),
                       std::max(1, static_cast<int>(std::lround(page.size.height * ps))));
    const double paperPerMm = pxPerMm * ps;  // paper px per mm
    page.paper = cv::Mat1b(psz, std::uint8_t{0});
    const int rim = std::max(2, std::max(psz.width, psz.height) / 100);
    cv::rectangle(page.paper, cv::Rect(rim, rim, psz.width - 2 * rim, psz.height - 2 * rim), 255,
                  cv::FILLED);
    for (int i = 0; i < 4; ++i) {
        const auto c = layout.markerCornersMm(i);
        const cv::Point p0(static_cast<int>((c[0].x - 2) * paperPerMm),
                           static_cast<int>((c[0].y - 2) * paperPerMm));
        const cv::Point p1(static_cast<int>(std::ceil((c[2].x + 2) * paperPerMm)),
                           static_cast<int>(std::ceil((c[2].y + 2) * paperPerMm)));
        cv::rectangle(page.paper, cv::Rect(p0, p1), 0, cv::FILLED);
    }
    if (page.cutOff) {
        // Only what the photo saw is paper: the rectified page repeats the photo's edge beyond
        // it, and a stroke crossing the edge became a streak to the sheet's side. The photo's
        // frame is warped from a copy of at most 1024 px (its edge is eroded by the rim anyway).
        const double fk = std::min(1.0, 1024.0 / std::max(image.cols, image.rows));
        const cv::Size fsz(std::max(1, static_cast<int>(std::lround(image.cols * fk))),
                           std::max(1, static_cast<int>(std::lround(image.rows * fk))));
        // paper px -> page px -> photo px -> frame px
        const cv::Matx33d toPage(page.size.width / static_cast<double>(psz.width), 0, 0, 0,
                                 page.size.height / static_cast<double>(psz.height), 0, 0, 0, 1);
        const cv::Matx33d toFrame(fsz.width / static_cast<double>(image.cols), 0, 0, 0,
                                  fsz.height / static_cast<double>(image.rows), 0, 0, 0, 1);
        cv::Mat1b inPhoto;
        const cv::Mat1b frame(fsz, std::uint8_t{255});
        cv::warpPerspective(frame, inPhoto, cv::Mat(toFrame * page.pageToImage * toPage), psz,
                            cv::INTER_NEAREST | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, 0);
        cv::erode(inPhoto, inPhoto, cv::Mat(), {-1, -1}, rim);
        page.paper &= inPhoto;
    }
    return page;
}

}  // namespace

#else

bool haveTemplateSupport() {
    return false;
}
cv::Mat1b markerCells(int) {
    return {};
}
cv::Mat1b renderTemplate(const TemplateLayout&, double) {
    return {};
}
std::optional<Page> findTemplate(const cv::Mat3b&) {
    return std::nullopt;
}
std::optional<Page> findTemplate(const cv::Mat3b&, const TemplateLayout&) {
    return std::nullopt;
}
std::optional<Page> findTemplate(const cv::Mat3b&, const cv::Mat3b&, double, int) {
    return std::nullopt;
}
std::optional<Page> findTemplate(const cv::Mat3b&, const cv::Mat3b&, double, const TemplateLayout&,
                                 int) {
    return std::nullopt;
}

#endif

}  // namespace puppet::image
