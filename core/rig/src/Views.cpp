#include <cmath>
#include <limits>
#include <string>

#include <opencv2/imgproc.hpp>

#include <puppet/rig/Views.hpp>

#include "Internal.hpp"

namespace puppet::rig {

namespace {

using annotation::Annotation;
using detail::Hierarchy;

constexpr int kMargin = 4;  // px of empty border kept around the figure in a view's images

// Grows every image of the view so that `need` (drawing px) is inside `area`.
void grow(ViewImage& v, cv::Rect need, std::vector<cv::Mat1b*> extra = {}) {
    if ((need & v.area) == need) {
        return;
    }
    const cv::Rect area = (v.area | need) + cv::Size(0, 0);
    const cv::Rect grown(area.x - kMargin, area.y - kMargin, area.width + 2 * kMargin,
                         area.height + 2 * kMargin);
    const cv::Rect old(v.area.x - grown.x, v.area.y - grown.y, v.area.width, v.area.height);
    auto regrow = [&](auto& m, auto fill) {
        using M = std::decay_t<decltype(m)>;
        M out(grown.height, grown.width, fill);
        if (!m.empty()) {
            m.copyTo(out(old));
        }
        m = out;
    };
    regrow(v.rgba, cv::Vec4b(0, 0, 0, 0));
    regrow(v.mask, std::uint8_t(0));
    regrow(v.segment, std::int16_t(-1));
    for (auto& p : v.partMask) {
        if (!p.empty()) {
            regrow(p, std::uint8_t(0));
        }
    }
    for (cv::Mat1b* m : extra) {
        regrow(*m, std::uint8_t(0));
    }
    v.area = grown;
}

// m2 / 2 as text: "12", "-3.5".
std::string halfPixels(int m2) {
    const int whole = m2 / 2;  // toward zero
    return (m2 < 0 && whole == 0 ? "-" : "") + std::to_string(whole) + (m2 % 2 != 0 ? ".5" : "");
}

// Drawing-px rectangle of the horizontal mirror x' = m2 - x of `box` (drawing px).
cv::Rect mirroredRect(cv::Rect box, int m2) {
    return {m2 - (box.x + box.width - 1), box.y, box.width, box.height};
}

// Mirrors `sel` pixels of `img` (local box `src`) to x' = m2L - x (local), writing only where the
// mirrored selection is set. Returns the destination box (local).
template <class T>
void pasteMirrored(const cv::Mat_<T>& patch, const cv::Mat1b& selPatch, cv::Mat_<T>& img,
                   cv::Rect dst) {
    cv::Mat_<T> flipped;
    cv::Mat1b flippedSel;
    cv::flip(patch, flipped, 1);
    cv::flip(selPatch, flippedSel, 1);
    flipped.copyTo(img(dst), flippedSel);
}

// The label of the pixel nearest to p (drawing px) inside the figure, searching a growing
// square; -2 when nothing is within `maxRadius`.
int nearestLabel(const ViewImage& v, glm::dvec2 p, int maxRadius) {
    const cv::Point c = v.toLocal(
        cv::Point(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y))));
    const cv::Rect all(0, 0, v.mask.cols, v.mask.rows);
    if (all.contains(c) && v.mask(c)) {
        return v.segment(c);
    }
    for (int r = 1; r <= maxRadius; ++r) {
        int best = -2;
        double bestD = std::numeric_limits<double>::max();
        for (int dy = -r; dy <= r; ++dy) {
            for (int dx = -r; dx <= r; ++dx) {
                if (std::max(std::abs(dx), std::abs(dy)) != r) {
                    continue;
                }
                const cv::Point q = c + cv::Point(dx, dy);
                if (!all.contains(q) || !v.mask(q)) {
                    continue;
                }
                const double d = dx * dx + dy * dy;
                if (d < bestD) {
                    bestD = d;
                    best = v.segment(q);
                }
            }
        }
        if (best != -2) {
            return best;
        }
    }
    return -2;
}

// Spec 2.2 mirror axis of segment s (as 2m, drawing px): the midpoint of its junction with the
// adjacent region (a sibling or the parent's remaining pixels) closest to the root keypoint.
// Returns false when the segment touches nothing else.
bool junctionAxis2(const ViewImage& v, const cv::Mat1b& sel, int& m2) {
    const glm::dvec2 root = v.joints[index(Joint::Root)];
    std::map<int, std::pair<int, int>> extent;  // neighbour label -> junction x range (local)
    std::map<int, double> closeness;            // neighbour label -> min distance to the root
    const cv::Rect box = detail::maskBox(sel);
    for (int y = box.y; y < box.y + box.height; ++y) {
        for (int x = box.x; x < box.x + box.width; ++x) {
            if (!sel(y, x)) {
                continue;
            }
            const int nx[4] = {x - 1, x + 1, x, x};
            const int ny[4] = {y, y, y - 1, y + 1};
            for (int k = 0; k < 4; ++k) {
                if (nx[k] < 0 || ny[k] < 0 || nx[k] >= sel.cols || ny[k] >= sel.rows) {
                    continue;
                }
                if (!v.mask(ny[k], nx[k]) || sel(ny[k], nx[k])) {
                    continue;
                }
                const int label = v.segment(ny[k], nx[k]);
                auto [it, added] = extent.try_emplace(label, x, x);
                if (!added) {
                    it->second.first = std::min(it->second.first, x);
                    it->second.second = std::max(it->second.second, x);
                }
                const double dx = x + v.area.x - root.x, dy = y + v.area.y - root.y;
                const double d = dx * dx + dy * dy;
                auto [ct, cadded] = closeness.try_emplace(label, d);
                if (!cadded) {
                    ct->second = std::min(ct->second, d);
                }
            }
        }
    }
    if (extent.empty()) {
        return false;
    }
    int best = extent.begin()->first;
    for (const auto& [label, d] : closeness) {
        if (d < closeness[best]) {
            best = label;
        }
    }
    m2 = extent[best].first + extent[best].second + 2 * v.area.x;
    return true;
}

int round2(double axis) {
    return static_cast<int>(std::lround(2.0 * axis));
}

class ViewBuilder {
public:
    ViewBuilder(const Annotation& a, const Hierarchy& h, Dir side, int radius)
        : a_(a), h_(h), radius_(radius) {
        v_.side = side;
    }

    Result<ViewImage> run() {
        if (auto s = init(); !s) {
            return tl::unexpected(s.error());
        }
        const Dir bad = opposite(v_.side);
        for (int s : h_.segOrder) {
            if (v_.segmentDir[static_cast<std::size_t>(s)] == bad) {
                if (auto st = mirrorSegment(s); !st) {
                    return tl::unexpected(st.error());
                }
            }
        }
        for (int p : h_.partOrder) {
            if (v_.partDir[static_cast<std::size_t>(p)] == bad) {
                mirrorPart(p);
            }
        }
        regularize();
        for (std::size_t i = 0; i < v_.segmentDir.size(); ++i) {
            if (v_.segmentDir[i] == bad) {
                return fail(Errc::Internal, "segment " + std::to_string(a_.segments[i].id) +
                                                " still faces the wrong way");
            }
        }
        for (std::size_t i = 0; i < v_.partDir.size(); ++i) {
            if (v_.partDir[i] == bad) {
                return fail(Errc::Internal, "part " + std::to_string(a_.parts[i].id) +
                                                " still faces the wrong way");
            }
        }
        return std::move(v_);
    }

private:
    Status init() {
        const cv::Rect page(0, 0, a_.image.cols, a_.image.rows);
        cv::Rect box = detail::maskBox(a_.mask);
        if (box.empty()) {
            return fail(Errc::NoFigure, "the figure mask is empty");
        }
        for (const auto& p : a_.parts) {
            if (!p.mask.empty()) {
                box |= detail::maskBox(p.mask);
            }
        }
        v_.area = cv::Rect(box.x - kMargin, box.y - kMargin, box.width + 2 * kMargin,
                           box.height + 2 * kMargin);
        const cv::Rect inPage = v_.area & page;
        const cv::Rect local = inPage - v_.area.tl();
        v_.rgba = cv::Mat4b(v_.area.size(), cv::Vec4b(0, 0, 0, 0));
        v_.mask = cv::Mat1b(v_.area.size(), std::uint8_t(0));
        v_.segment = cv::Mat1s(v_.area.size(), std::int16_t(-1));
        a_.image(inPage).copyTo(v_.rgba(local));
        a_.mask(inPage).copyTo(v_.mask(local));
        // Alpha is the mask; RGB outside the figure stays (paper) for inpainting near edges.
        for (int y = 0; y < v_.rgba.rows; ++y) {
            for (int x = 0; x < v_.rgba.cols; ++x) {
                v_.rgba(y, x)[3] = v_.mask(y, x) ? 255 : 0;
            }
        }
        for (int s : h_.segOrder) {  // deeper segments overwrite their parents
            const auto& m = a_.segments[static_cast<std::size_t>(s)].mask;
            if (m.size() != a_.mask.size()) {
                return fail(Errc::Corrupt,
                            "segment " +
                                std::to_string(a_.segments[static_cast<std::size_t>(s)].id) +
                                " mask size differs from the drawing");
            }
            v_.segment(local).setTo(static_cast<std::int16_t>(s), m(inPage) & v_.mask(local));
        }
        v_.partMask.resize(a_.parts.size());
        for (std::size_t i = 0; i < a_.parts.size(); ++i) {
            const auto& m = a_.parts[i].mask;
            if (m.empty()) {
                continue;
            }
            if (m.size() != a_.mask.size()) {
                return fail(Errc::Corrupt, "part " + std::to_string(a_.parts[i].id) +
                                               " mask size differs from the drawing");
            }
            v_.partMask[i] = cv::Mat1b(v_.area.size(), std::uint8_t(0));
            m(inPage).copyTo(v_.partMask[i](local));
        }
        v_.joints = a_.joints;
        v_.jointMirrored.fill(false);
        const int reach = std::max(8, static_cast<int>(0.1 * box.height));
        for (int j = 0; j < kJointCount; ++j) {
            jointSeg_[static_cast<std::size_t>(j)] =
                nearestLabel(v_, v_.joints[static_cast<std::size_t>(j)], reach);
        }
        v_.segmentDir.resize(a_.segments.size());
        v_.segmentMirrored.assign(a_.segments.size(), false);
        segXSign_.assign(a_.segments.size(), 1);
        segXOffset_.assign(a_.segments.size(), 0);
        for (std::size_t i = 0; i < a_.segments.size(); ++i) {
            v_.segmentDir[i] = a_.segments[i].dir;
        }
        v_.partDir.resize(a_.parts.size());
        v_.partMirrored.assign(a_.parts.size(), false);
        for (std::size_t i = 0; i < a_.parts.size(); ++i) {
            v_.partDir[i] = a_.parts[i].dir;
        }
        return {};
    }

    // The view's mask regularized (detail::regularizeMask: no one-pixel-thin parts, no diagonal
    // pinches): the added pixels take their mask neighbours' colour and segment.
    void regularize() {
        std::vector<cv::Point> added;
        detail::regularizeMask(v_.mask, added);
        cv::Mat4b* const images[] = {&v_.rgba};
        detail::fillAddedPixels(v_.mask, added, images, v_.segment);
    }

    // Spec 2.2 step 2: the segment, its child segments, its parts and its keypoints.
    Status mirrorSegment(int s) {
        const std::size_t su = static_cast<std::size_t>(s);
        std::vector<std::uint8_t> inSub(a_.segments.size());
        for (std::size_t t = 0; t < inSub.size(); ++t) {
            inSub[t] = h_.segInSubtree(static_cast<int>(t), s) ? 255 : 0;
        }
        cv::Mat1b sel(v_.mask.size(), std::uint8_t(0));
        for (int y = 0; y < sel.rows; ++y) {
            const std::int16_t* lab = v_.segment.ptr<std::int16_t>(y);
            std::uint8_t* out = sel.ptr<std::uint8_t>(y);
            for (int x = 0; x < sel.cols; ++x) {
                out[x] = lab[x] >= 0 ? inSub[static_cast<std::size_t>(lab[x])] : 0;
            }
        }
        int m2 = 0;
        const auto& seg = a_.segments[su];
        if (seg.mirrorAxisX) {
            m2 = round2(segXSign_[su] * *seg.mirrorAxisX + segXOffset_[su]);
        } else if (!junctionAxis2(v_, sel, m2)) {
            m2 = round2(v_.joints[index(Joint::Root)].x);
        }

        std::vector<int> parts;
        for (std::size_t p = 0; p < a_.parts.size(); ++p) {
            if (h_.partUnderSegment(static_cast<int>(p), s)) {
                parts.push_back(static_cast<int>(p));
            }
        }
        // Make room for everything that moves.
        const cv::Rect selBox = detail::maskBox(sel) + v_.area.tl();
        cv::Rect need = selBox.empty() ? cv::Rect() : mirroredRect(selBox, m2);
        for (int p : parts) {
            const auto& pm = v_.partMask[static_cast<std::size_t>(p)];
            if (!pm.empty()) {
                const cv::Rect b = detail::maskBox(pm);
                if (!b.empty()) {
                    need |= mirroredRect(b + v_.area.tl(), m2);
                }
            }
        }
        if (!need.empty()) {
            // Mirrors keep a figure near its page; nested ones about far axes would not.
            const int side = std::max(a_.image.cols, a_.image.rows);
            const cv::Rect reach(-side, -side, a_.image.cols + 2 * side, a_.image.rows + 2 * side);
            if ((need & reach) != need) {
                return fail(Errc::InvalidArgument,
                            "segment " + std::to_string(seg.id) + " mirrored about x = " +
                                halfPixels(m2) + " (after its parents' mirrors) would lie " +
                                std::to_string(std::max(-need.x, need.br().x - a_.image.cols)) +
                                " px off the drawing: its mirror axis is far from it");
            }
            grow(v_, need, {&sel});
        }
        const int m2L = m2 - 2 * v_.area.x;
        auto dstOf = [&](cv::Rect src) {
            return cv::Rect(m2L - (src.x + src.width - 1), src.y, src.width, src.height);
        };

        const cv::Rect src = detail::maskBox(sel);
        cv::Mat1b mirroredSel(sel.size(), std::uint8_t(0));
        if (!src.empty()) {
            const cv::Mat4b rgbaPatch = v_.rgba(src).clone();
            const cv::Mat1s segPatch = v_.segment(src).clone();
            const cv::Mat1b selPatch = sel(src).clone();
            for (int y = src.y; y < src.y + src.height; ++y) {
                for (int x = src.x; x < src.x + src.width; ++x) {
                    if (sel(y, x)) {
                        v_.rgba(y, x)[3] = 0;
                        v_.mask(y, x) = 0;
                        v_.segment(y, x) = -1;
                    }
                }
            }
            const cv::Rect dst = dstOf(src);
            cv::Mat4b opaque = rgbaPatch.clone();
            for (int y = 0; y < opaque.rows; ++y) {
                for (int x = 0; x < opaque.cols; ++x) {
                    opaque(y, x)[3] = 255;
                }
            }
            pasteMirrored(opaque, selPatch, v_.rgba, dst);
            pasteMirrored(segPatch, selPatch, v_.segment, dst);
            cv::Mat1b full(selPatch.size(), std::uint8_t(255));
            pasteMirrored(full, selPatch, v_.mask, dst);
            pasteMirrored(full, selPatch, mirroredSel, dst);
        }
        for (std::size_t p = 0; p < a_.parts.size(); ++p) {
            auto& pm = v_.partMask[p];
            if (pm.empty()) {
                continue;
            }
            if (h_.partUnderSegment(static_cast<int>(p), s)) {
                const cv::Rect b = detail::maskBox(pm);
                if (b.empty()) {
                    continue;
                }
                const cv::Mat1b patch = pm(b).clone();
                pm(b).setTo(0);
                pasteMirrored(patch, patch, pm, dstOf(b));
            } else {
                pm.setTo(0, mirroredSel);  // mirrored pixels win
            }
        }
        for (int j = 0; j < kJointCount; ++j) {
            const std::size_t ju = static_cast<std::size_t>(j);
            if (jointSeg_[ju] >= 0 && h_.segInSubtree(jointSeg_[ju], s)) {
                v_.joints[ju].x = m2 - v_.joints[ju].x;
                v_.jointMirrored[ju] = !v_.jointMirrored[ju];
            }
        }
        for (std::size_t t = 0; t < a_.segments.size(); ++t) {
            if (h_.segInSubtree(static_cast<int>(t), s)) {
                v_.segmentDir[t] = opposite(v_.segmentDir[t]);
                v_.segmentMirrored[t] = !v_.segmentMirrored[t];
                segXSign_[t] = -segXSign_[t];
                segXOffset_[t] = m2 - segXOffset_[t];
            }
        }
        for (int p : parts) {
            const std::size_t pu = static_cast<std::size_t>(p);
            v_.partDir[pu] = opposite(v_.partDir[pu]);
            v_.partMirrored[pu] = !v_.partMirrored[pu];
        }
        return {};
    }

    // Spec 2.8 anchor (drawing px) of part p in the current view.
    bool anchor(int p, glm::dvec2& out) const {
        const std::size_t pu = static_cast<std::size_t>(p);
        const auto& pm = v_.partMask[pu];
        if (!pm.empty()) {
            if (!detail::maskAnchor(pm, v_.partDir[pu], out)) {
                return false;
            }
            out += glm::dvec2(v_.area.x, v_.area.y);
            return true;
        }
        glm::dvec2 sum(0);
        int n = 0;
        for (int c : h_.partChildren[pu]) {
            glm::dvec2 cc;
            const auto& cm = v_.partMask[static_cast<std::size_t>(c)];
            const bool ok = cm.empty() ? anchor(c, cc) : detail::centroid(cm, cc);
            if (ok) {
                if (!cm.empty()) {
                    cc += glm::dvec2(v_.area.x, v_.area.y);
                }
                sum += cc;
                ++n;
            }
        }
        if (n == 0) {
            return false;
        }
        out = sum / static_cast<double>(n);
        return true;
    }

    // Spec 2.2 step 3: the part and its child parts, about the part's anchor line.
    void mirrorPart(int p) {
        std::vector<int> sub;
        for (std::size_t q = 0; q < a_.parts.size(); ++q) {
            if (h_.partInSubtree(static_cast<int>(q), p)) {
                sub.push_back(static_cast<int>(q));
            }
        }
        glm::dvec2 a;
        const bool hasAnchor = anchor(p, a);
        if (hasAnchor) {
            const int m2 = round2(a.x);
            cv::Rect need;
            for (int q : sub) {
                const auto& pm = v_.partMask[static_cast<std::size_t>(q)];
                if (!pm.empty()) {
                    const cv::Rect b = detail::maskBox(pm);
                    if (!b.empty()) {
                        need |= mirroredRect(b + v_.area.tl(), m2);
                    }
                }
            }
            if (!need.empty()) {
                grow(v_, need);
            }
            const int m2L = m2 - 2 * v_.area.x;
            cv::Mat1b uni(v_.mask.size(), std::uint8_t(0));
            for (int q : sub) {
                const auto& pm = v_.partMask[static_cast<std::size_t>(q)];
                if (!pm.empty()) {
                    uni |= pm;
                }
            }
            const cv::Rect src = detail::maskBox(uni);
            if (!src.empty()) {
                const cv::Rect dst(m2L - (src.x + src.width - 1), src.y, src.width, src.height);
                const cv::Mat4b patch = v_.rgba(src).clone();
                const cv::Mat1b selPatch = uni(src).clone();
                // The original footprint is inpainted, then the mirrored pixels are composited
                // (RGB only: alpha stays the view mask).
                const cv::Mat1b hole = detail::andMask(detail::dilatePx(uni, 2), v_.mask);
                detail::inpaintRgb(v_.rgba, hole, radius_);
                cv::Mat4b flipped;
                cv::Mat1b flippedSel;
                cv::flip(patch, flipped, 1);
                cv::flip(selPatch, flippedSel, 1);
                cv::Mat4b target = v_.rgba(dst);
                for (int y = 0; y < dst.height; ++y) {
                    for (int x = 0; x < dst.width; ++x) {
                        if (flippedSel(y, x)) {
                            const cv::Vec4b c = flipped(y, x);
                            target(y, x) = cv::Vec4b(c[0], c[1], c[2], target(y, x)[3]);
                        }
                    }
                }
                for (int q : sub) {
                    auto& pm = v_.partMask[static_cast<std::size_t>(q)];
                    if (pm.empty()) {
                        continue;
                    }
                    const cv::Rect b = detail::maskBox(pm);
                    if (b.empty()) {
                        continue;
                    }
                    const cv::Mat1b mp = pm(b).clone();
                    pm(b).setTo(0);
                    pasteMirrored(mp, mp, pm,
                                  cv::Rect(m2L - (b.x + b.width - 1), b.y, b.width, b.height));
                }
            }
        }
        for (int q : sub) {
            const std::size_t qu = static_cast<std::size_t>(q);
            v_.partDir[qu] = opposite(v_.partDir[qu]);
            v_.partMirrored[qu] = !v_.partMirrored[qu];
        }
    }

    const Annotation& a_;
    const Hierarchy& h_;
    int radius_;
    ViewImage v_;
    std::array<int, kJointCount> jointSeg_{};  // segment index of each keypoint (-1 root)
    std::vector<int> segXSign_;                // drawing x -> current x: sign * x + offset
    std::vector<double> segXOffset_;
};

}  // namespace

void detail::growView(ViewImage& v, cv::Rect need) {
    grow(v, need);
}

bool hasOrientationCues(const annotation::Annotation& a) {
    for (const auto& s : a.segments) {
        if (s.dir != Dir::None) {
            return true;
        }
    }
    for (const auto& p : a.parts) {
        if (p.dir != Dir::None) {
            return true;
        }
    }
    return false;
}

Result<ViewImage> buildView(const annotation::Annotation& a, Dir side, int inpaintRadius) {
    if (side != Dir::Left && side != Dir::Right) {
        return fail(Errc::InvalidArgument, "a view faces left or right");
    }
    if (a.image.empty() || a.mask.size() != a.image.size()) {
        return fail(Errc::InvalidArgument, "the drawing and its mask must have the same size");
    }
    auto h = detail::buildHierarchy(a);
    if (!h) {
        return tl::unexpected(h.error());
    }
    return ViewBuilder(a, *h, side, inpaintRadius).run();
}

}  // namespace puppet::rig
