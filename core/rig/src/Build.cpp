#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include <glm/geometric.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

#include <puppet/annotation/Document.hpp>
#include <puppet/base/Log.hpp>
#include <puppet/rig/Build.hpp>
#include <puppet/rig/Views.hpp>

#include "Internal.hpp"

namespace puppet::rig {

namespace {

using annotation::Annotation;
using detail::Hierarchy;
using Clock = std::chrono::steady_clock;

// The story-mode page texture's long side at most (drawn stretched over the page).
constexpr int kMaxBackgroundSide = 2048;

double msSince(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

constexpr std::array<Joint, 3> kArmChain[2] = {
    {Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftHand},
    {Joint::RightShoulder, Joint::RightElbow, Joint::RightHand}};
constexpr std::array<Joint, 3> kLegChain[2] = {
    {Joint::LeftHip, Joint::LeftKnee, Joint::LeftFoot},
    {Joint::RightHip, Joint::RightKnee, Joint::RightFoot}};

glm::dvec2 px(const ViewImage& v, Joint j) {
    return v.joints[static_cast<std::size_t>(index(j))];
}

// Spec 2.3: which anatomical chain (0 = left_*, 1 = right_*) is drawing-right.
int drawingRightChain(const ViewImage& v, Joint leftRoot, Joint rightRoot) {
    const double dx = px(v, leftRoot).x - px(v, rightRoot).x;
    if (std::abs(dx) >= 2) {
        return dx > 0 ? 0 : 1;
    }
    // Label rule: left_* is DR unless that chain was mirrored an odd number of times.
    return v.jointMirrored[static_cast<std::size_t>(index(leftRoot))] ? 1 : 0;
}

// Layer and view textures are crops of a view image: (local rect, drawing px origin).
Texture crop(const cv::Mat4b& img, cv::Rect local, cv::Point areaTl) {
    Texture t;
    t.rgba = img(local).clone();
    t.origin = local.tl() + areaTl;
    return t;
}

// One oriented foot's region in a view (spec 2.5), local px.
struct FootCut {
    int legChain = 0;  // 0 left_*, 1 right_*
    Dir dir = Dir::None;
    cv::Mat1b region;  // F
    glm::dvec2 mid{}, d{}, chordMid{};
    double chordHalf = 0;
    std::int16_t segment = -1;
    std::uint8_t shin = 0;  // bone label of the shin (the foot joint)
};

glm::dvec2 reflect(const FootCut& f, glm::dvec2 p) {
    const glm::dvec2 n(-f.d.y, f.d.x);
    return p - 2.0 * glm::dot(p - f.chordMid, n) * n;
}

bool footCut(const ViewImage& v, const detail::BoneField& bones, int chain, FootCut& cut) {
    const auto& leg = kLegChain[chain];
    const glm::dvec2 tl(v.area.x, v.area.y);
    const glm::dvec2 K = px(v, leg[1]) - tl, A = px(v, leg[2]) - tl;
    if (glm::length(A - K) < 2) {
        return false;
    }
    cut.legChain = chain;
    cut.d = glm::normalize(A - K);
    cut.mid = 0.5 * (K + A);
    const glm::dvec2 n(-cut.d.y, cut.d.x);
    const std::uint8_t shin = static_cast<std::uint8_t>(index(leg[2]));
    // Only the shin's cells of the bone field can hold the foot.
    cv::Rect roi;
    for (int cy = 0; cy < bones.label.rows; ++cy) {
        for (int cx = 0; cx < bones.label.cols; ++cx) {
            if (bones.label(cy, cx) == shin) {
                const cv::Rect cell(bones.origin.x + cx * bones.scale,
                                    bones.origin.y + cy * bones.scale, bones.scale, bones.scale);
                roi = roi.empty() ? cell : (roi | cell);
            }
        }
    }
    roi &= cv::Rect(0, 0, v.mask.cols, v.mask.rows);
    if (roi.empty()) {
        return false;
    }
    cv::Mat1b cand(v.mask.size(), std::uint8_t(0));
    double tmin = std::numeric_limits<double>::max(), tmax = -tmin;
    for (int y = roi.y; y < roi.y + roi.height; ++y) {
        for (int x = roi.x; x < roi.x + roi.width; ++x) {
            if (!v.mask(y, x) || bones.labelAt(x, y) != shin) {
                continue;
            }
            const glm::dvec2 p(x, y);
            const double s = glm::dot(p - cut.mid, cut.d);
            if (s >= 0) {
                cand(y, x) = 255;
            }
            if (std::abs(s) <= 0.5) {
                const double t = glm::dot(p - cut.mid, n);
                tmin = std::min(tmin, t);
                tmax = std::max(tmax, t);
            }
        }
    }
    cv::Mat1i labels;
    const int count = cv::connectedComponents(cand(roi), labels, 8, CV_32S);
    if (count < 2) {
        return false;
    }
    // The piece containing the ankle, or the one nearest to it (labels are ROI-local).
    int keep = -1;
    double best = std::numeric_limits<double>::max();
    const cv::Point a(static_cast<int>(std::lround(A.x)) - roi.x,
                      static_cast<int>(std::lround(A.y)) - roi.y);
    if (cv::Rect(0, 0, labels.cols, labels.rows).contains(a) && labels(a) > 0) {
        keep = labels(a);
    } else {
        for (int y = 0; y < labels.rows; ++y) {
            for (int x = 0; x < labels.cols; ++x) {
                if (labels(y, x) > 0) {
                    const double d = glm::length(glm::dvec2(x + roi.x, y + roi.y) - A);
                    if (d < best) {
                        best = d;
                        keep = labels(y, x);
                    }
                }
            }
        }
    }
    cut.region = cv::Mat1b(v.mask.size(), std::uint8_t(0));
    cv::Mat1b keepMask;
    cv::compare(labels, keep, keepMask, cv::CMP_EQ);
    cut.region(roi).setTo(255, keepMask);
    cut.shin = shin;
    if (tmin <= tmax) {
        cut.chordMid = cut.mid + n * (0.5 * (tmin + tmax));
        cut.chordHalf = 0.5 * (tmax - tmin);
    } else {
        cut.chordMid = cut.mid;
    }
    const cv::Point am(static_cast<int>(std::lround(A.x)), static_cast<int>(std::lround(A.y)));
    if (cv::Rect(0, 0, v.segment.cols, v.segment.rows).contains(am)) {
        cut.segment = v.segment(am);
    }
    return true;
}

cv::Vec4b bilinear(const cv::Mat4b& img, glm::dvec2 p) {
    const int x0 = static_cast<int>(std::floor(p.x)), y0 = static_cast<int>(std::floor(p.y));
    const double fx = p.x - x0, fy = p.y - y0;
    cv::Vec4d acc(0, 0, 0, 0);
    double wsum = 0;
    for (int k = 0; k < 4; ++k) {
        const int x = x0 + (k & 1), y = y0 + (k >> 1);
        if (x < 0 || y < 0 || x >= img.cols || y >= img.rows) {
            continue;
        }
        const double w = ((k & 1) ? fx : 1 - fx) * ((k >> 1) ? fy : 1 - fy);
        const cv::Vec4b c = img(y, x);
        if (c[3] == 0) {
            continue;  // transparent pixels carry no colour
        }
        acc += cv::Vec4d(c[0], c[1], c[2], 255) * w;
        wsum += w;
    }
    if (wsum <= 0) {
        return {0, 0, 0, 0};
    }
    acc /= wsum;
    return cv::Vec4b(cv::saturate_cast<std::uint8_t>(acc[0]),
                     cv::saturate_cast<std::uint8_t>(acc[1]),
                     cv::saturate_cast<std::uint8_t>(acc[2]), 255);
}

double bilinearMask(const cv::Mat1b& m, glm::dvec2 p) {
    const int x0 = static_cast<int>(std::floor(p.x)), y0 = static_cast<int>(std::floor(p.y));
    const double fx = p.x - x0, fy = p.y - y0;
    double acc = 0;
    for (int k = 0; k < 4; ++k) {
        const int x = x0 + (k & 1), y = y0 + (k >> 1);
        if (x < 0 || y < 0 || x >= m.cols || y >= m.rows || !m(y, x)) {
            continue;
        }
        acc += ((k & 1) ? fx : 1 - fx) * ((k >> 1) ? fy : 1 - fy);
    }
    return acc;
}

// A base mask with its textures and labels (one per foot combination).
struct VariantImages {
    FootKey key;
    cv::Mat1b mask;
    cv::Mat4b front, back;
    cv::Mat1s segment;
};

// Spec 2.5 steps 3-4: reflect `cut` in place in a variant's images (made from the base ones).
// Returns the box (local px) the reflected foot was written to.
cv::Rect applyFootFlip(const FootCut& cut, const VariantImages& base, VariantImages& v) {
    const cv::Rect all(0, 0, base.mask.cols, base.mask.rows);
    const cv::Rect box = detail::maskBox(cut.region);
    // Destination box: the reflected corners.
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (int k = 0; k < 4; ++k) {
        const glm::dvec2 c(box.x - 1 + (k & 1) * (box.width + 1),
                           box.y - 1 + (k >> 1) * (box.height + 1));
        const glm::dvec2 r = reflect(cut, c);
        x0 = std::min(x0, r.x);
        y0 = std::min(y0, r.y);
        x1 = std::max(x1, r.x);
        y1 = std::max(y1, r.y);
    }
    const cv::Rect dst =
        cv::Rect(
            cv::Point(static_cast<int>(std::floor(x0)), static_cast<int>(std::floor(y0))),
            cv::Point(static_cast<int>(std::ceil(x1)) + 1, static_cast<int>(std::ceil(y1)) + 1)) &
        all;
    // F \ refl(F) becomes transparent: clear F, then write refl(F).
    v.mask.setTo(0, cut.region);
    v.segment.setTo(-1, cut.region);
    for (int y = box.y; y < box.y + box.height; ++y) {
        for (int x = box.x; x < box.x + box.width; ++x) {
            if (cut.region(y, x)) {
                v.front(y, x)[3] = 0;
                v.back(y, x)[3] = 0;
            }
        }
    }
    for (int y = dst.y; y < dst.y + dst.height; ++y) {
        for (int x = dst.x; x < dst.x + dst.width; ++x) {
            const glm::dvec2 s = reflect(cut, glm::dvec2(x, y));
            if (bilinearMask(cut.region, s) < 0.5) {
                continue;
            }
            v.mask(y, x) = 255;
            v.segment(y, x) = cut.segment;
            v.front(y, x) = bilinear(base.front, s);
            v.back(y, x) = bilinear(base.back, s);
            if (v.front(y, x)[3] == 0) {
                v.front(y, x) = base.front(y, x);
                v.front(y, x)[3] = 255;
            }
            if (v.back(y, x)[3] == 0) {
                v.back(y, x) = base.back(y, x);
                v.back(y, x)[3] = 255;
            }
        }
    }
    // Stitch (spec 2.5 step 4): a 3x3 close in a band on the foot side of the cut (only there,
    // so that the knee side stays identical, A5).
    const glm::dvec2 n(-cut.d.y, cut.d.x);
    const int reach = static_cast<int>(cut.chordHalf) + 4;
    const glm::dvec2 c = cut.chordMid;
    const cv::Rect band =
        cv::Rect(static_cast<int>(c.x) - reach - 2, static_cast<int>(c.y) - reach - 2,
                 2 * reach + 4, 2 * reach + 4) &
        all;
    cv::Mat1b closedBand;
    cv::morphologyEx(v.mask(band), closedBand, cv::MORPH_CLOSE,
                     cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
    for (int y = band.y; y < band.y + band.height; ++y) {
        for (int x = band.x; x < band.x + band.width; ++x) {
            if (!closedBand(y - band.y, x - band.x) || v.mask(y, x)) {
                continue;
            }
            const glm::dvec2 p(x, y);
            const double s = glm::dot(p - cut.mid, cut.d);
            if (s < 0 || s > 2 || std::abs(glm::dot(p - c, n)) > cut.chordHalf + 2) {
                continue;
            }
            v.mask(y, x) = 255;
            v.segment(y, x) = cut.segment;
            v.front(y, x) = bilinear(base.front, reflect(cut, p));
            v.back(y, x) = bilinear(base.back, reflect(cut, p));
            v.front(y, x)[3] = 255;
            v.back(y, x)[3] = 255;
        }
    }
    return dst | band;
}

// A reflected foot can leave specks apart from the figure (thin shins, resampling): a variant
// keeps its largest 8-connected piece, in its mask, labels and textures alike.
void keepLargestPiece(VariantImages& v) {
    cv::Mat1i labels, stats;
    cv::Mat centroids;
    const int n = cv::connectedComponentsWithStats(v.mask, labels, stats, centroids, 8, CV_32S);
    if (n <= 2) {
        return;
    }
    int keep = 1;
    for (int i = 2; i < n; ++i) {
        if (stats(i, cv::CC_STAT_AREA) > stats(keep, cv::CC_STAT_AREA)) {
            keep = i;
        }
    }
    const bool sharedBack = v.back.data == v.front.data;
    for (int y = 0; y < v.mask.rows; ++y) {
        for (int x = 0; x < v.mask.cols; ++x) {
            if (v.mask(y, x) && labels(y, x) != keep) {
                v.mask(y, x) = 0;
                v.segment(y, x) = -1;
                v.front(y, x)[3] = 0;
                if (!sharedBack) {
                    v.back(y, x)[3] = 0;
                }
            }
        }
    }
}

// The bone field of a variant: the base field, with the reflected foot's pixels labelled as its
// shin (at their mirror image's distance: the reflection runs along the shin). Saves a geodesic
// pass per variant; the labels elsewhere do not change.
detail::BoneField variantField(const detail::BoneField& base, const cv::Mat1b& baseMask,
                               const cv::Mat1b& variantMask,
                               const std::vector<std::pair<const FootCut*, cv::Rect>>& flips) {
    const int s = base.scale;
    cv::Rect cover(base.origin, cv::Size(base.label.cols * s, base.label.rows * s));
    for (const auto& f : flips) {
        cover |= f.second;
    }
    // Align the grown grid with the base cells.
    const int gx = (cover.x - base.origin.x) >= 0 ? 0 : (base.origin.x - cover.x + s - 1) / s;
    const int gy = (cover.y - base.origin.y) >= 0 ? 0 : (base.origin.y - cover.y + s - 1) / s;
    detail::BoneField f;
    f.scale = s;
    f.origin = base.origin - cv::Point(gx * s, gy * s);
    const int cols = (cover.x + cover.width - f.origin.x + s - 1) / s;
    const int rows = (cover.y + cover.height - f.origin.y + s - 1) / s;
    f.label = cv::Mat1b(rows, cols, std::uint8_t(255));
    f.dist = cv::Mat1f(rows, cols, 0.f);
    const cv::Rect place(gx, gy, base.label.cols, base.label.rows);
    base.label.copyTo(f.label(place));
    base.dist.copyTo(f.dist(place));
    for (const auto& [cut, box] : flips) {
        for (int y = box.y; y < box.y + box.height; ++y) {
            for (int x = box.x; x < box.x + box.width; ++x) {
                if (!variantMask(y, x) || baseMask(y, x)) {
                    continue;
                }
                const int cx = (x - f.origin.x) / s, cy = (y - f.origin.y) / s;
                if (cx < 0 || cy < 0 || cx >= cols || cy >= rows) {
                    continue;
                }
                const glm::dvec2 src = reflect(*cut, glm::dvec2(x, y));
                std::uint8_t l = 0;
                float d = 0;
                f.label(cy, cx) = cut->shin;
                f.dist(cy, cx) = detail::boneAt(base, src, 2, l, d) ? d : 0.f;
            }
        }
    }
    return f;
}

double minAngleOf(const std::vector<glm::dvec2>& v, const std::array<std::uint32_t, 3>& t) {
    double worst = 180;
    for (int k = 0; k < 3; ++k) {
        const glm::dvec2 a = v[t[static_cast<std::size_t>(k)]];
        const glm::dvec2 b = v[t[static_cast<std::size_t>((k + 1) % 3)]];
        const glm::dvec2 c = v[t[static_cast<std::size_t>((k + 2) % 3)]];
        const double lb = glm::length(b - a), lc = glm::length(c - a);
        if (lb <= 0 || lc <= 0) {
            return 0;
        }
        const double cosA = std::clamp(glm::dot(b - a, c - a) / (lb * lc), -1.0, 1.0);
        worst = std::min(worst, std::acos(cosA) * 180 / std::numbers::pi);
    }
    return worst;
}

class RigBuilder {
public:
    RigBuilder(const Annotation& a, const Hierarchy& h, const BuildOptions& o, BuildReport& r)
        : a_(a), h_(h), o_(o), r_(r) {}

    Result<Rig> run() {
        Rig rig;
        rig.imageSize = a_.image.size();
        rig.rootPx = a_.joints[index(Joint::Root)];
        const cv::Rect fig = detail::maskBox(a_.mask);
        rig.heightPx = fig.height;
        // The mesh's scale: the height, or half the width of a figure more than twice as wide
        // as tall (a lying figure, a line that passed for one), whose mesh would otherwise be
        // made of edges a few pixels long.
        meshScalePx_ = std::max<double>(fig.height, fig.width / 2.0);
        double legs = 0;
        for (const auto& leg : kLegChain) {
            legs += glm::length(a_.joints[static_cast<std::size_t>(index(leg[0]))] -
                                a_.joints[static_cast<std::size_t>(index(leg[1]))]) +
                    glm::length(a_.joints[static_cast<std::size_t>(index(leg[1]))] -
                                a_.joints[static_cast<std::size_t>(index(leg[2]))]);
        }
        rig.legLengthPx = legs / 2;
        if (!a_.source.image.empty()) {
            rig.name = a_.source.image;
        }
        for (const auto& s : a_.segments) {
            rig.segments.push_back({s.id, s.parent});
        }
        snapPx_ = std::max(annotation::jointTolerancePx(a_.mask), 0.03 * rig.heightPx) + 1.0;

        const bool cues = hasOrientationCues(a_);
        for (int vi = 0; vi < (cues ? 2 : 1); ++vi) {
            const Dir side = vi == 0 ? Dir::Left : Dir::Right;
            auto t0 = Clock::now();
            auto view = buildView(a_, side, o_.inpaintRadius);
            r_.viewsMs += msSince(t0);
            if (!view) {
                return tl::unexpected(view.error());
            }
            auto built = buildRigView(*view, rig);
            if (!built) {
                return tl::unexpected(built.error());
            }
            rig.views[static_cast<std::size_t>(vi)] = std::move(*built);
        }
        if (!cues) {
            rig.views[1] = rig.views[0];  // shares textures and ARAP factors
            rig.views[1].side = Dir::Right;
            rig.viewsShared = true;
        }
        if (o_.background) {
            auto t0 = Clock::now();
            rig.background = static_cast<int>(rig.textures.size());
            rig.textures.push_back(background());
            r_.backgroundMs += msSince(t0);
        }
        return rig;
    }

private:
    Result<View> buildRigView(ViewImage& vi, Rig& rig) {
        View view;
        view.side = vi.side;
        const std::size_t nP = a_.parts.size();

        // --- drawing-side limbs (spec 2.3) ---
        const int armDR = drawingRightChain(vi, Joint::LeftShoulder, Joint::RightShoulder);
        const int legDR = drawingRightChain(vi, Joint::LeftHip, Joint::RightHip);
        view.limbs[static_cast<std::size_t>(Limb::LeftArm)] = kArmChain[1 - armDR];
        view.limbs[static_cast<std::size_t>(Limb::RightArm)] = kArmChain[armDR];
        view.limbs[static_cast<std::size_t>(Limb::LeftLeg)] = kLegChain[1 - legDR];
        view.limbs[static_cast<std::size_t>(Limb::RightLeg)] = kLegChain[legDR];

        // --- foot regions (spec 2.5 steps 1-3), before the textures so that the view can grow
        // to hold the reflected feet ---
        auto t0 = Clock::now();
        auto localJoints = [&vi] {
            std::array<glm::dvec2, kJointCount> j{};
            for (std::size_t k = 0; k < j.size(); ++k) {
                j[k] = vi.joints[k] - glm::dvec2(vi.area.x, vi.area.y);
            }
            return j;
        };
        std::array<glm::dvec2, kJointCount> jointsLocal = localJoints();
        auto tb0 = Clock::now();
        detail::BoneField baseBones = detail::boneField(vi.mask, jointsLocal);
        r_.labelsMs += msSince(tb0);
        std::vector<FootCut> cuts;
        for (int chain = 0; chain < 2; ++chain) {
            const annotation::Foot& foot = chain == 0 ? a_.leftFoot : a_.rightFoot;
            if (!foot.present || foot.dir == Dir::None) {
                continue;
            }
            FootCut cut;
            if (!footCut(vi, baseBones, chain, cut)) {
                r_.notes.push_back(std::string(name(vi.side)) + " view: no foot region below the " +
                                   std::string(chain == 0 ? "left" : "right") + " knee");
                continue;
            }
            const Joint ankle = kLegChain[chain][2];
            cut.dir = vi.jointMirrored[static_cast<std::size_t>(index(ankle))] ? opposite(foot.dir)
                                                                               : foot.dir;
            cuts.push_back(std::move(cut));
        }
        cv::Rect need;
        for (const auto& cut : cuts) {
            const cv::Rect b = detail::maskBox(cut.region);
            const int r = static_cast<int>(std::ceil(std::hypot(b.width, b.height))) + 2;
            need |= cv::Rect(b.x - r, b.y - r, b.width + 2 * r, b.height + 2 * r) + vi.area.tl();
        }
        if (!need.empty() && (need & vi.area) != need) {
            const cv::Point before = vi.area.tl();
            const cv::Size oldSize = vi.area.size();
            detail::growView(vi, need);
            const cv::Point off = before - vi.area.tl();
            const cv::Rect place(off, oldSize);
            auto pad1b = [&](cv::Mat1b& m, std::uint8_t fill) {
                cv::Mat1b out(vi.mask.size(), fill);
                m.copyTo(out(place));
                m = out;
            };
            for (auto& cut : cuts) {
                pad1b(cut.region, 0);
                cut.mid += glm::dvec2(off.x, off.y);
                cut.chordMid += glm::dvec2(off.x, off.y);
            }
            baseBones.origin += off;
            jointsLocal = localJoints();
        }
        r_.feetMs += msSince(t0);

        // --- textures (spec 2.4) ---
        t0 = Clock::now();
        cv::Mat1b moving(vi.mask.size(), std::uint8_t(0)),
            hobStatic(vi.mask.size(), std::uint8_t(0));
        for (std::size_t p = 0; p < nP; ++p) {
            if (vi.partMask[p].empty()) {
                continue;
            }
            if (h_.partMoves[p]) {
                moving |= vi.partMask[p];
            } else if (h_.partHob[p]) {
                hobStatic |= vi.partMask[p];
            }
        }
        // Layer textures come from the view image before inpainting.
        std::vector<int> layerTexture(nP, -1);
        std::vector<cv::Rect> layerBox(nP);
        for (std::size_t p = 0; p < nP; ++p) {
            if (vi.partMask[p].empty() || cv::countNonZero(vi.partMask[p]) == 0) {
                continue;
            }
            const cv::Mat1b alpha = detail::dilatePx(vi.partMask[p], 1);
            const cv::Rect box = detail::maskBox(alpha);
            Texture t = crop(vi.rgba, box, vi.area.tl());
            if (h_.partMoves[p]) {
                // Moving descendants have their own layers: fill their pixels in this one.
                cv::Mat1b hole(vi.mask.size(), std::uint8_t(0));
                for (std::size_t q = 0; q < nP; ++q) {
                    if (q != p && h_.partMoves[q] && !vi.partMask[q].empty() &&
                        h_.partInSubtree(static_cast<int>(q), static_cast<int>(p))) {
                        hole |= detail::dilatePx(vi.partMask[q], 1);
                    }
                }
                const cv::Mat1b holeCrop = detail::andMask(hole(box), alpha(box));
                if (cv::countNonZero(holeCrop) > 0) {
                    detail::inpaintRgb(t.rgba, holeCrop, o_.inpaintRadius);
                }
            }
            const cv::Mat1b a = alpha(box);
            for (int y = 0; y < t.rgba.rows; ++y) {
                for (int x = 0; x < t.rgba.cols; ++x) {
                    t.rgba(y, x)[3] = a(y, x);
                }
            }
            layerTexture[p] = static_cast<int>(rig.textures.size());
            layerBox[p] = box + vi.area.tl();
            rig.textures.push_back(std::move(t));
        }
        VariantImages base;
        base.mask = vi.mask;
        base.segment = vi.segment;
        base.front = vi.rgba.clone();
        if (cv::countNonZero(moving) > 0) {
            detail::inpaintRgb(base.front, detail::andMask(detail::dilatePx(moving, 2), vi.mask),
                               o_.inpaintRadius);
        }
        const bool backDiffers = cv::countNonZero(hobStatic) > 0;
        base.back = base.front;
        if (backDiffers) {
            base.back = base.front.clone();
            detail::inpaintRgb(base.back, detail::andMask(detail::dilatePx(hobStatic, 2), vi.mask),
                               o_.inpaintRadius);
        }
        r_.texturesMs += msSince(t0);

        // --- foot variants (spec 2.5 steps 4-5): [0] has every foot as drawn ---
        t0 = Clock::now();
        const glm::dvec2 tl(vi.area.x, vi.area.y);
        std::vector<VariantImages> variants;
        std::vector<std::vector<std::pair<const FootCut*, cv::Rect>>> flipsOf;
        const int nCombos = 1 << cuts.size();
        for (int c = 0; c < nCombos; ++c) {
            VariantImages v;
            const bool anyFlip = c != 0;
            v.mask = anyFlip ? base.mask.clone() : base.mask;
            v.segment = anyFlip ? base.segment.clone() : base.segment;
            v.front = anyFlip ? base.front.clone() : base.front;
            v.back = backDiffers ? (anyFlip ? base.back.clone() : base.back) : v.front;
            std::vector<std::pair<const FootCut*, cv::Rect>> flips;
            for (std::size_t k = 0; k < cuts.size(); ++k) {
                const bool flip = (c >> k) & 1;
                const Dir side = flip ? opposite(cuts[k].dir) : cuts[k].dir;
                const bool isDR = cuts[k].legChain == legDR;
                (isDR ? v.key.dr : v.key.dl) = side;
                if (flip) {
                    flips.emplace_back(&cuts[k], applyFootFlip(cuts[k], base, v));
                }
            }
            if (!flips.empty()) {
                keepLargestPiece(v);
            }
            variants.push_back(std::move(v));
            flipsOf.push_back(std::move(flips));
        }
        r_.feetMs += msSince(t0);

        // Thin parts and diagonal pinches of the variant masks made by reflected feet are
        // regularized (mask, textures and labels alike) so that the mesh's polygon is simple and
        // lies within the mask; the view's own mask already is (buildView).
        for (auto& v : variants) {
            std::vector<cv::Point> added;
            if (detail::regularizeMask(v.mask, added) == 0) {
                continue;
            }
            // (The variant's own average once took in added pixels without a colour yet:
            // dark and paper-coloured specks on reflected feet.)
            cv::Mat4b* const images[] = {&v.front, &v.back};
            detail::fillAddedPixels(v.mask, added, images, v.segment);
            r_.notes.push_back(std::string(name(vi.side)) + " view: added " +
                               std::to_string(added.size()) + " pixel(s) to thin parts of a mask");
        }

        // --- one placement for every texture of the view ---
        cv::Mat1b uni(vi.mask.size(), std::uint8_t(0));
        for (const auto& v : variants) {
            uni |= v.mask;
        }
        cv::Rect texBox = detail::maskBox(uni);
        texBox = cv::Rect(texBox.x - 2, texBox.y - 2, texBox.width + 4, texBox.height + 4) &
                 cv::Rect(0, 0, uni.cols, uni.rows);

        // --- keypoints, meshes, labels, ARAP per variant (spec 2.6, 2.7, 2.9) ---
        view.rootPx = px(vi, Joint::Root);
        for (std::size_t vIdx = 0; vIdx < variants.size(); ++vIdx) {
            VariantImages& vimg = variants[vIdx];
            Variant var;
            var.feet = vimg.key;
            var.textureFront = static_cast<int>(rig.textures.size());
            rig.textures.push_back(crop(vimg.front, texBox, vi.area.tl()));
            var.textureBack = var.textureFront;
            if (backDiffers) {
                var.textureBack = static_cast<int>(rig.textures.size());
                rig.textures.push_back(crop(vimg.back, texBox, vi.area.tl()));
            }
            for (int y = 0; y < texBox.height; ++y) {
                for (int x = 0; x < texBox.width; ++x) {
                    const std::uint8_t m = vimg.mask(texBox.y + y, texBox.x + x);
                    rig.textures[static_cast<std::size_t>(var.textureFront)].rgba(y, x)[3] = m;
                    rig.textures[static_cast<std::size_t>(var.textureBack)].rgba(y, x)[3] = m;
                }
            }

            auto tm = Clock::now();
            detail::MeshRequest req;
            req.mask = &vimg.mask;
            req.areaTl = vi.area.tl();
            req.rootPx = view.rootPx;
            req.jointsPx = vi.joints;
            req.snapPx = snapPx_;
            req.simplifyPx = o_.simplifyPx;
            req.minAngleDeg = o_.minAngleDeg;
            req.maxEdgePx = std::max(o_.minEdgePx, o_.maxEdgeFraction * meshScalePx_);
            req.minHoleAreaPx = o_.minHoleAreaPx;
            auto mesh = detail::meshMask(req);
            if (!mesh) {
                return fail(mesh.error().code,
                            std::string(name(vi.side)) + " view: " + mesh.error().message);
            }
            for (auto& n : mesh->notes) {
                r_.notes.push_back(std::string(name(vi.side)) + " view: " + n);
            }
            var.mesh.rest = std::move(mesh->rest);
            var.mesh.triangles = std::move(mesh->triangles);
            var.mesh.handle = mesh->handle;
            if (vIdx == 0) {
                // Snapped keypoints become the view's rest keypoints (handles sit on them).
                for (int j = 0; j < kJointCount; ++j) {
                    const std::int32_t hv = var.mesh.handle[static_cast<std::size_t>(j)];
                    if (hv >= 0) {
                        vi.joints[static_cast<std::size_t>(j)] =
                            detail::toPx(var.mesh.rest[static_cast<std::size_t>(hv)], view.rootPx);
                    }
                }
            }
            r_.meshMs += msSince(tm);

            // Labels (spec 2.7).
            auto tb = Clock::now();
            const detail::BoneField bones =
                vIdx == 0 ? baseBones
                          : variantField(baseBones, base.mask, vimg.mask, flipsOf[vIdx]);
            labelTriangles(var.mesh, bones, vimg.segment, tl, view.rootPx);
            r_.labelsMs += msSince(tb);

            // uv: texture pixel centres.
            var.mesh.uv.resize(var.mesh.rest.size());
            for (std::size_t k = 0; k < var.mesh.rest.size(); ++k) {
                const glm::dvec2 p = detail::toPx(var.mesh.rest[k], view.rootPx) - tl;
                var.mesh.uv[k] =
                    glm::vec2(static_cast<float>((p.x - texBox.x + 0.5) / texBox.width),
                              static_cast<float>((p.y - texBox.y + 0.5) / texBox.height));
            }

            // Handles: distinct vertices, the first joint (in joint order) names each.
            for (int j = 0; j < kJointCount; ++j) {
                const std::int32_t hv = var.mesh.handle[static_cast<std::size_t>(j)];
                if (hv < 0) {
                    continue;
                }
                const auto u = static_cast<std::uint32_t>(hv);
                if (std::find(var.handleVertices.begin(), var.handleVertices.end(), u) ==
                    var.handleVertices.end()) {
                    var.handleVertices.push_back(u);
                    var.handleJoint.push_back(static_cast<std::int8_t>(j));
                } else if (static_cast<Joint>(j) != Joint::Hip) {
                    r_.notes.push_back(std::string(name(vi.side)) +
                                       " view: " + std::string(name(static_cast<Joint>(j))) +
                                       " shares its mesh vertex with another joint");
                }
            }
            if (var.handleVertices.size() < 2) {
                return fail(Errc::NoFigure, "fewer than two joints lie on the figure");
            }
            if (o_.factorize) {
                auto ta = Clock::now();
                auto arap =
                    deform::precompute(var.mesh.rest, var.mesh.triangles, var.handleVertices);
                r_.arapMs += msSince(ta);
                if (!arap) {
                    return fail(arap.error().code, std::string(name(vi.side)) +
                                                       " view: ARAP: " + arap.error().message);
                }
                var.arap = std::move(*arap);
            }
            view.variants.push_back(std::move(var));
        }
        for (std::size_t j = 0; j < view.joints.size(); ++j) {
            view.joints[j] = detail::toC(vi.joints[j], view.rootPx);
        }

        // --- part layers (spec 2.8) ---
        auto tp = Clock::now();
        buildLayers(vi, view, layerTexture, layerBox);
        r_.partsMs += msSince(tp);
        return view;
    }

    void labelTriangles(Mesh& mesh, const detail::BoneField& bones, const cv::Mat1s& segment,
                        glm::dvec2 tl, glm::dvec2 rootPx) const {
        const std::size_t nF = mesh.triangles.size();
        mesh.triBone.assign(nF, static_cast<std::uint8_t>(index(Joint::Torso)));
        mesh.triBoneDist.assign(nF, 0.f);
        mesh.triSeg.assign(nF, -1);
        const cv::Rect all(0, 0, segment.cols, segment.rows);
        for (std::size_t t = 0; t < nF; ++t) {
            const auto& tri = mesh.triangles[t];
            const glm::dvec2 c = (mesh.rest[tri[0]] + mesh.rest[tri[1]] + mesh.rest[tri[2]]) / 3.0;
            const glm::dvec2 p = detail::toPx(c, rootPx) - tl;
            std::uint8_t label = 0;
            float dist = 0;
            if (detail::boneAt(bones, p, 3, label, dist)) {
                mesh.triBone[t] = label;
                mesh.triBoneDist[t] = dist;
            }
            const cv::Point q(static_cast<int>(std::lround(p.x)),
                              static_cast<int>(std::lround(p.y)));
            if (all.contains(q)) {
                const int s = segment(q);
                mesh.triSeg[t] =
                    s >= 0 ? static_cast<std::int16_t>(a_.segments[static_cast<std::size_t>(s)].id)
                           : std::int16_t(-1);
            }
        }
    }

    // Spec 2.8: anchors, keyview transforms, hierarchy of the layers.
    void buildLayers(const ViewImage& vi, View& view, const std::vector<int>& layerTexture,
                     const std::vector<cv::Rect>& layerBox) const {
        const std::size_t nP = a_.parts.size();
        std::vector<int> layerOf(nP, -1);
        std::vector<glm::dvec2> anchorPx(nP);
        std::vector<bool> hasAnchor(nP, false);
        const glm::dvec2 tl(vi.area.x, vi.area.y);
        // Anchors bottom-up (mask-less nodes average their children's centroids).
        for (auto it = h_.partOrder.rbegin(); it != h_.partOrder.rend(); ++it) {
            const std::size_t p = static_cast<std::size_t>(*it);
            glm::dvec2 a;
            if (!vi.partMask[p].empty()) {
                if (detail::maskAnchor(vi.partMask[p], vi.partDir[p], a)) {
                    anchorPx[p] = a + tl;
                    hasAnchor[p] = true;
                }
                continue;
            }
            glm::dvec2 sum(0);
            int n = 0;
            for (int c : h_.partChildren[p]) {
                const std::size_t cu = static_cast<std::size_t>(c);
                glm::dvec2 cc;
                if (!vi.partMask[cu].empty()) {
                    if (detail::centroid(vi.partMask[cu], cc)) {
                        sum += cc + tl;
                        ++n;
                    }
                } else if (hasAnchor[cu]) {
                    sum += anchorPx[cu];
                    ++n;
                }
            }
            if (n > 0) {
                anchorPx[p] = sum / static_cast<double>(n);
                hasAnchor[p] = true;
            }
        }
        const cv::Rect figBox = detail::maskBox(vi.mask);
        // Box of every segment's pixels with its child segments (one pass over the labels).
        std::vector<cv::Rect> segBox(a_.segments.size());
        for (int y = 0; y < vi.segment.rows; ++y) {
            const std::int16_t* lab = vi.segment.ptr<std::int16_t>(y);
            for (int x = 0; x < vi.segment.cols; ++x) {
                for (int s = lab[x]; s >= 0; s = h_.segParent[static_cast<std::size_t>(s)]) {
                    cv::Rect& b = segBox[static_cast<std::size_t>(s)];
                    b = b.empty() ? cv::Rect(x, y, 1, 1) : (b | cv::Rect(x, y, 1, 1));
                }
            }
        }
        const glm::dmat3 flipY(1, 0, 0, 0, -1, 0, 0, 0, 1);  // image axes <-> C axes
        const glm::dmat3 flipX(-1, 0, 0, 0, 1, 0, 0, 0, 1);
        for (int pi : h_.partOrder) {
            const std::size_t p = static_cast<std::size_t>(pi);
            const auto& part = a_.parts[p];
            PartLayer L;
            L.partId = part.id;
            L.parentLayer = h_.partParentPart[p] >= 0
                                ? layerOf[static_cast<std::size_t>(h_.partParentPart[p])]
                                : -1;
            L.texture = layerTexture[p];
            L.box = layerBox[p];
            L.effDir = vi.partDir[p];
            L.mirrored = vi.partMirrored[p];
            L.translate = part.translate;
            L.enclosed = part.enclosed;
            L.hideOnBack = part.hideOnBack;
            L.drawn = h_.partMoves[p] && L.texture >= 0;
            L.depth = h_.partDepth[p];
            if (!hasAnchor[p]) {
                const cv::Rect b = detail::maskBox(vi.mask);
                anchorPx[p] = glm::dvec2(b.x + b.width / 2.0, b.y + b.height / 2.0) + tl;
            }
            L.anchor = detail::toC(anchorPx[p], view.rootPx);
            // Nearest ancestor with a mask: a part layer, else the owning segment, else the figure.
            cv::Rect refBox = figBox;
            for (int q = h_.partParentPart[p]; q >= 0;
                 q = h_.partParentPart[static_cast<std::size_t>(q)]) {
                if (!vi.partMask[static_cast<std::size_t>(q)].empty()) {
                    L.maskedAncestor = layerOf[static_cast<std::size_t>(q)];
                    refBox = detail::maskBox(vi.partMask[static_cast<std::size_t>(q)]);
                    break;
                }
            }
            if (L.maskedAncestor < 0 && h_.partOwnerSeg[p] >= 0) {
                const auto s = static_cast<std::size_t>(h_.partOwnerSeg[p]);
                L.enclosingSegment = a_.segments[s].id;
                if (!segBox[s].empty()) {
                    refBox = segBox[s];
                }
            }
            // Keyview transforms: given (image axes, anchor-relative) or the spec's defaults.
            // Defaults first (spec 2.8), then the annotation's matrices over them: they are
            // row-major in the document, the loader already gives a glm matrix acting on column
            // vectors; flipY takes image axes to C.
            const double delta = 0.35 * refBox.width / 2.0;
            glm::dmat3 tL(1.0), tR(1.0);
            tL[2][0] = -delta;
            tR[2][0] = delta;
            if (part.transformLeft) {
                tL = flipY * *part.transformLeft * flipY;
            }
            if (part.transformRight) {
                tR = flipY * *part.transformRight * flipY;
            }
            // A view mirrored relative to the drawing swaps and conjugates the pair (spec 2.8),
            // whether the user gave both, one or none (the defaults are mirror-invariant).
            if (L.mirrored) {
                const glm::dmat3 l = flipX * tR * flipX, r = flipX * tL * flipX;
                tL = l;
                tR = r;
            }
            if (part.translate == annotation::Translate::None) {
                tL = glm::dmat3(1.0);
                tR = glm::dmat3(1.0);
            }
            L.keyLeft = tL;
            L.keyRight = tR;
            // Segment at the anchor.
            const glm::dvec2 al = anchorPx[p] - tl;
            const cv::Point q(static_cast<int>(std::lround(al.x)),
                              static_cast<int>(std::lround(al.y)));
            int seg = -1;
            if (cv::Rect(0, 0, vi.segment.cols, vi.segment.rows).contains(q)) {
                seg = vi.segment(q);
            }
            if (seg < 0 && h_.partOwnerSeg[p] >= 0) {
                seg = h_.partOwnerSeg[p];
            }
            L.attachSegment = seg >= 0 ? a_.segments[static_cast<std::size_t>(seg)].id : -1;
            layerOf[p] = static_cast<int>(view.parts.size());
            view.parts.push_back(L);
        }
    }

    // Story mode: the drawing with the figure inpainted out, at most kMaxBackgroundSide px on its
    // long side (it is drawn stretched over the page, which no screen shows larger; an 8192 px
    // page alone filled a rig file's texture budget), the inpainting at a reduced scale for
    // speed.
    Texture background() const {
        Texture t;
        t.origin = {0, 0};
        const double fit = std::min(
            1.0, kMaxBackgroundSide / static_cast<double>(std::max(a_.image.cols, a_.image.rows)));
        cv::Mat4b page = a_.image;
        cv::Mat1b figure = a_.mask;
        if (fit < 1.0) {
            cv::resize(a_.image, page, cv::Size(), fit, fit, cv::INTER_AREA);
            cv::resize(a_.mask, figure, page.size(), 0, 0, cv::INTER_NEAREST);
        }
        cv::Mat3b bgr;
        cv::cvtColor(page, bgr, cv::COLOR_BGRA2BGR);
        const cv::Mat1b hole =
            detail::dilatePx(figure, std::max(3, static_cast<int>(0.01 * figure.rows)));
        const double holeArea = std::max(1, cv::countNonZero(hole));
        const double scale = std::min(1.0, std::sqrt(6000.0 / holeArea));
        cv::Mat3b small;
        cv::Mat1b smallHole;
        cv::resize(bgr, small, cv::Size(), scale, scale, cv::INTER_AREA);
        cv::resize(hole, smallHole, small.size(), 0, 0, cv::INTER_NEAREST);
        smallHole = detail::dilatePx(smallHole, 1);
        cv::Mat3b filled, up;
        cv::inpaint(small, smallHole, filled, 3, cv::INPAINT_TELEA);
        cv::resize(filled, up, bgr.size(), 0, 0, cv::INTER_LINEAR);
        up.copyTo(bgr, hole);
        cv::cvtColor(bgr, t.rgba, cv::COLOR_BGR2BGRA);
        return t;
    }

    const Annotation& a_;
    const Hierarchy& h_;
    const BuildOptions& o_;
    BuildReport& r_;
    double snapPx_ = 0;
    double meshScalePx_ = 0;  // px: what BuildOptions::maxEdgeFraction is a fraction of
};

}  // namespace

MeshQuality quality(const Mesh& mesh) {
    MeshQuality q;
    q.minAngleDeg = 180;
    for (const auto& t : mesh.triangles) {
        const glm::dvec2 a = mesh.rest[t[0]], b = mesh.rest[t[1]], c = mesh.rest[t[2]];
        const double area2 = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
        const double scale =
            std::max({glm::dot(b - a, b - a), glm::dot(c - b, c - b), glm::dot(a - c, a - c)});
        if (std::abs(area2) <= 1e-12 * scale) {
            ++q.degenerate;
        } else if (area2 < 0) {
            ++q.inverted;
        }
        q.minAngleDeg = std::min(q.minAngleDeg, minAngleOf(mesh.rest, t));
    }
    if (mesh.triangles.empty()) {
        q.minAngleDeg = 0;
    }
    return q;
}

Status factorize(Rig& rig) {
    const std::size_t views = rig.viewsShared ? 1 : 2;
    for (std::size_t v = 0; v < views; ++v) {
        for (auto& var : rig.views[v].variants) {
            auto arap = deform::precompute(var.mesh.rest, var.mesh.triangles, var.handleVertices);
            if (!arap) {
                return tl::unexpected(arap.error());
            }
            var.arap = std::move(*arap);
        }
    }
    if (rig.viewsShared) {
        for (std::size_t k = 0;
             k < rig.views[1].variants.size() && k < rig.views[0].variants.size(); ++k) {
            rig.views[1].variants[k].arap = rig.views[0].variants[k].arap;
        }
    }
    return {};
}

Result<Rig> build(const annotation::Annotation& a, const BuildOptions& options,
                  BuildReport* report) {
    const auto t0 = Clock::now();
    BuildReport local;
    BuildReport& r = report ? *report : local;
    r = {};
    if (auto s = annotation::validate(a); !s) {
        return tl::unexpected(s.error());
    }
    auto h = detail::buildHierarchy(a);
    if (!h) {
        return tl::unexpected(h.error());
    }
    try {
        auto rig = RigBuilder(a, *h, options, r).run();
        r.totalMs = msSince(t0);
        for (const auto& n : r.notes) {
            log::info("rig", n);
        }
        return rig;
    } catch (const cv::Exception& e) {
        return fail(Errc::Internal, std::string("rig build: OpenCV: ") + e.what());
    } catch (const std::bad_alloc&) {
        return fail(Errc::TooLarge, "rig build: out of memory");
    }
}

}  // namespace puppet::rig
