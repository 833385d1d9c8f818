#include "Internal.hpp"

#include <algorithm>
#include <numeric>
#include <string>

#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

namespace puppet::rig::detail {

bool Hierarchy::segInSubtree(int seg, int root) const {
    for (int s = seg; s >= 0; s = segParent[static_cast<std::size_t>(s)]) {
        if (s == root) {
            return true;
        }
    }
    return false;
}

bool Hierarchy::partInSubtree(int part, int root) const {
    for (int p = part; p >= 0; p = partParentPart[static_cast<std::size_t>(p)]) {
        if (p == root) {
            return true;
        }
    }
    return false;
}

bool Hierarchy::partUnderSegment(int part, int seg) const {
    const int owner = partOwnerSeg[static_cast<std::size_t>(part)];
    return owner >= 0 && segInSubtree(owner, seg);
}

Result<Hierarchy> buildHierarchy(const annotation::Annotation& a) {
    Hierarchy h;
    const std::size_t nS = a.segments.size(), nP = a.parts.size();
    for (std::size_t i = 0; i < nS; ++i) {
        if (!h.segIndex.emplace(a.segments[i].id, static_cast<int>(i)).second) {
            return fail(Errc::Corrupt,
                        "segment id " + std::to_string(a.segments[i].id) + " is used twice");
        }
    }
    for (std::size_t i = 0; i < nP; ++i) {
        if (!h.partIndex.emplace(a.parts[i].id, static_cast<int>(i)).second) {
            return fail(Errc::Corrupt,
                        "part id " + std::to_string(a.parts[i].id) + " is used twice");
        }
    }
    h.segParent.assign(nS, -1);
    h.segChildren.assign(nS, {});
    for (std::size_t i = 0; i < nS; ++i) {
        const int p = a.segments[i].parent;
        if (p < 0) {
            continue;
        }
        auto it = h.segIndex.find(p);
        if (it == h.segIndex.end()) {
            return fail(Errc::Corrupt, "segment " + std::to_string(a.segments[i].id) +
                                           " has an unknown parent " + std::to_string(p));
        }
        h.segParent[i] = it->second;
        h.segChildren[static_cast<std::size_t>(it->second)].push_back(static_cast<int>(i));
    }
    h.segDepth.assign(nS, 0);
    for (std::size_t i = 0; i < nS; ++i) {
        int d = 0;
        for (int s = h.segParent[i]; s >= 0; s = h.segParent[static_cast<std::size_t>(s)]) {
            if (++d > static_cast<int>(nS)) {
                return fail(Errc::Corrupt, "the segment hierarchy has a cycle (through segment " +
                                               std::to_string(a.segments[i].id) + ")");
            }
        }
        h.segDepth[i] = d;
    }
    h.segOrder.resize(nS);
    std::iota(h.segOrder.begin(), h.segOrder.end(), 0);
    std::stable_sort(h.segOrder.begin(), h.segOrder.end(), [&](int x, int y) {
        return h.segDepth[static_cast<std::size_t>(x)] < h.segDepth[static_cast<std::size_t>(y)];
    });

    h.partParentPart.assign(nP, -1);
    h.partParentSeg.assign(nP, -1);
    h.partChildren.assign(nP, {});
    for (std::size_t i = 0; i < nP; ++i) {
        const auto& p = a.parts[i];
        const std::string who = "part " + std::to_string(p.id);
        switch (p.parentKind) {
            case annotation::ParentKind::Root:
                break;
            case annotation::ParentKind::Segment: {
                auto it = h.segIndex.find(p.parent);
                if (it == h.segIndex.end()) {
                    return fail(Errc::Corrupt,
                                who + " has an unknown parent segment " + std::to_string(p.parent));
                }
                h.partParentSeg[i] = it->second;
                break;
            }
            case annotation::ParentKind::Part: {
                auto it = h.partIndex.find(p.parent);
                if (it == h.partIndex.end()) {
                    return fail(Errc::Corrupt,
                                who + " has an unknown parent part " + std::to_string(p.parent));
                }
                h.partParentPart[i] = it->second;
                h.partChildren[static_cast<std::size_t>(it->second)].push_back(static_cast<int>(i));
                break;
            }
        }
    }
    h.partDepth.assign(nP, 0);
    h.partOwnerSeg.assign(nP, -1);
    h.partMoves.assign(nP, false);
    h.partHob.assign(nP, false);
    for (std::size_t i = 0; i < nP; ++i) {
        int d = 0;
        int top = static_cast<int>(i);
        bool moves = false, hob = false;
        for (int p = static_cast<int>(i); p >= 0;
             p = h.partParentPart[static_cast<std::size_t>(p)]) {
            if (d > static_cast<int>(nP)) {
                return fail(Errc::Corrupt, "the part hierarchy has a cycle (through part " +
                                               std::to_string(a.parts[i].id) + ")");
            }
            const auto& part = a.parts[static_cast<std::size_t>(p)];
            moves = moves || part.translate != annotation::Translate::None;
            hob = hob || part.hideOnBack;
            top = p;
            ++d;
        }
        h.partDepth[i] = d - 1;
        h.partOwnerSeg[i] = h.partParentSeg[static_cast<std::size_t>(top)];
        h.partMoves[i] = moves;
        h.partHob[i] = hob;
        if (a.parts[i].mask.empty() && h.partChildren[i].empty()) {
            return fail(Errc::Corrupt, "part " + std::to_string(a.parts[i].id) +
                                           " has neither a mask nor child parts");
        }
    }
    h.partOrder.resize(nP);
    std::iota(h.partOrder.begin(), h.partOrder.end(), 0);
    std::stable_sort(h.partOrder.begin(), h.partOrder.end(), [&](int x, int y) {
        return h.partDepth[static_cast<std::size_t>(x)] < h.partDepth[static_cast<std::size_t>(y)];
    });
    return h;
}

cv::Rect maskBox(const cv::Mat1b& mask) {
    if (mask.empty() || cv::countNonZero(mask) == 0) {
        return {};
    }
    return cv::boundingRect(mask);
}

bool centroid(const cv::Mat1b& mask, glm::dvec2& out) {
    const cv::Rect box = maskBox(mask);
    if (box.empty()) {
        return false;
    }
    double sx = 0, sy = 0, n = 0;
    for (int y = box.y; y < box.y + box.height; ++y) {
        const std::uint8_t* row = mask.ptr<std::uint8_t>(y);
        for (int x = box.x; x < box.x + box.width; ++x) {
            if (row[x]) {
                sx += x;
                sy += y;
                n += 1;
            }
        }
    }
    out = glm::dvec2(sx / n, sy / n);
    return true;
}

bool maskAnchor(const cv::Mat1b& mask, Dir dir, glm::dvec2& out) {
    if (dir == Dir::None) {
        return centroid(mask, out);
    }
    const cv::Rect box = maskBox(mask);
    if (box.empty()) {
        return false;
    }
    const double midY = box.y + (box.height - 1) / 2.0;
    out = glm::dvec2(dir == Dir::Left ? box.x + box.width - 1 : box.x, midY);
    return true;
}

cv::Mat1b andMask(const cv::Mat1b& a, const cv::Mat1b& b) {
    cv::Mat1b out;
    cv::bitwise_and(a, b, out);
    return out;
}

cv::Mat1b dilatePx(const cv::Mat1b& mask, int px) {
    cv::Mat1b out;
    if (px <= 0) {
        return mask.clone();
    }
    cv::dilate(mask, out, cv::getStructuringElement(cv::MORPH_RECT, {2 * px + 1, 2 * px + 1}));
    return out;
}

void fillAddedPixels(const cv::Mat1b& mask, const std::vector<cv::Point>& added,
                     std::span<cv::Mat4b* const> images, cv::Mat1s& segment) {
    std::vector<cv::Point> pending = added;
    for (const cv::Point& p : pending) {
        for (cv::Mat4b* im : images) {
            (*im)(p)[3] = 0;  // no colour yet: not a source for its neighbours
        }
    }
    std::vector<cv::Vec3d> sum(images.size());
    for (int pass = 0; pass < 8 && !pending.empty(); ++pass) {
        std::vector<cv::Point> left;
        std::vector<cv::Point> done;
        for (const cv::Point& p : pending) {
            std::fill(sum.begin(), sum.end(), cv::Vec3d(0, 0, 0));
            int n = 0;
            for (const cv::Point d :
                 {cv::Point(-1, 0), cv::Point(1, 0), cv::Point(0, -1), cv::Point(0, 1),
                  cv::Point(-1, -1), cv::Point(1, 1), cv::Point(-1, 1), cv::Point(1, -1)}) {
                const cv::Point q = p + d;
                if (q.x < 0 || q.y < 0 || q.x >= mask.cols || q.y >= mask.rows || !mask(q) ||
                    (*images[0])(q)[3] == 0) {
                    continue;
                }
                for (std::size_t i = 0; i < images.size(); ++i) {
                    const cv::Vec4b c = (*images[i])(q);
                    sum[i] += cv::Vec3d(c[0], c[1], c[2]);
                }
                segment(p) = segment(q);
                ++n;
            }
            if (n == 0) {
                left.push_back(p);
                continue;
            }
            for (std::size_t i = 0; i < images.size(); ++i) {
                const cv::Vec3d c = sum[i] / n;
                (*images[i])(p) = cv::Vec4b(cv::saturate_cast<std::uint8_t>(c[0]),
                                            cv::saturate_cast<std::uint8_t>(c[1]),
                                            cv::saturate_cast<std::uint8_t>(c[2]), 0);
            }
            done.push_back(p);
        }
        // A pass's pixels become sources for the next pass only (the fill does not run along
        // a row within one pass).
        for (const cv::Point& p : done) {
            for (cv::Mat4b* im : images) {
                (*im)(p)[3] = 255;
            }
        }
        pending = std::move(left);
    }
    for (const cv::Point& p : pending) {
        for (cv::Mat4b* im : images) {
            (*im)(p)[3] = 255;
        }
    }
}

void inpaintRgb(cv::Mat4b& rgba, const cv::Mat1b& hole, int radius) {
    const cv::Rect box = maskBox(hole);
    if (box.empty()) {
        return;
    }
    const int pad = radius + 2;
    const cv::Rect work =
        cv::Rect(box.x - pad, box.y - pad, box.width + 2 * pad, box.height + 2 * pad) &
        cv::Rect(0, 0, rgba.cols, rgba.rows);
    cv::Mat3b bgr, filled;
    cv::cvtColor(rgba(work), bgr, cv::COLOR_BGRA2BGR);
    const cv::Mat1b h = hole(work);
    // Colour comes from the figure only: the pixels outside it (alpha 0: paper, or black where
    // the view grew past the page) are unknown too, else a hole at the figure's edge filled
    // with a dark or paper-white smear. Only the hole is written back.
    cv::Mat1b unknown(h.size());
    for (int y = 0; y < work.height; ++y) {
        const cv::Vec4b* in = rgba.ptr<cv::Vec4b>(work.y + y) + work.x;
        const std::uint8_t* hr = h.ptr<std::uint8_t>(y);
        std::uint8_t* ur = unknown.ptr<std::uint8_t>(y);
        for (int x = 0; x < work.width; ++x) {
            ur[x] = hr[x] != 0 || in[x][3] == 0 ? 255 : 0;
        }
    }
    const bool figureAround = cv::countNonZero(unknown) < static_cast<int>(unknown.total());
    cv::inpaint(bgr, figureAround ? unknown : h, filled, radius, cv::INPAINT_TELEA);
    for (int y = 0; y < work.height; ++y) {
        const std::uint8_t* hr = h.ptr<std::uint8_t>(y);
        const cv::Vec3b* fr = filled.ptr<cv::Vec3b>(y);
        cv::Vec4b* out = rgba.ptr<cv::Vec4b>(work.y + y) + work.x;
        for (int x = 0; x < work.width; ++x) {
            if (hr[x]) {
                out[x][0] = fr[x][0];
                out[x][1] = fr[x][1];
                out[x][2] = fr[x][2];
            }
        }
    }
}

}  // namespace puppet::rig::detail
