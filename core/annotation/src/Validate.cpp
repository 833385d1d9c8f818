#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Document.hpp>

namespace puppet::annotation {
namespace {

std::string at(cv::Point p) {
    // Appended piece by piece: g++ 12 warns falsely (-Wrestrict) on "(" + std::to_string(..).
    std::string s = "(";
    s += std::to_string(p.x);
    s += ", ";
    s += std::to_string(p.y);
    s += ")";
    return s;
}

cv::Point firstNonZero(const cv::Mat1b& m) {
    for (int y = 0; y < m.rows; ++y) {
        const auto* row = m.ptr<std::uint8_t>(y);
        for (int x = 0; x < m.cols; ++x) {
            if (row[x] != 0) {
                return {x, y};
            }
        }
    }
    return {-1, -1};
}

// Empty string when `m` is an image-sized binary mask (0 or 255 only).
std::string checkBinary(const cv::Mat1b& m, cv::Size size) {
    if (m.empty()) {
        return "mask is empty (no image)";
    }
    if (m.size() != size) {
        return "mask is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
               ", the drawing is " + std::to_string(size.width) + "x" + std::to_string(size.height);
    }
    for (int y = 0; y < m.rows; ++y) {
        const auto* row = m.ptr<std::uint8_t>(y);
        for (int x = 0; x < m.cols; ++x) {
            if (row[x] != 0 && row[x] != 255) {
                return "mask is not binary: value " + std::to_string(row[x]) + " at " + at({x, y}) +
                       " (only 0 and 255 are allowed)";
            }
        }
    }
    return {};
}

// Pixels of `m` outside `inside`, as a message ("" when none).
std::string outside(const cv::Mat1b& m, const cv::Mat1b& inside, const std::string& what) {
    cv::Mat1b out;
    cv::bitwise_and(m, ~inside, out);
    const int n = cv::countNonZero(out);
    if (n == 0) {
        return {};
    }
    return "mask has " + std::to_string(n) + " pixels outside " + what + ", first at " +
           at(firstNonZero(out));
}

bool finite(const glm::dmat3& t) {
    for (int c = 0; c < 3; ++c) {
        for (int r = 0; r < 3; ++r) {
            if (!std::isfinite(t[c][r])) {
                return false;
            }
        }
    }
    return true;
}

std::string segName(std::size_t i, int id) {
    return "segments[" + std::to_string(i) + "] (id " + std::to_string(id) + ")";
}
std::string partName(std::size_t i, int id) {
    return "parts[" + std::to_string(i) + "] (id " + std::to_string(id) + ")";
}

bool validDir(Dir d) {
    return d == Dir::None || d == Dir::Left || d == Dir::Right;
}

}  // namespace

double jointTolerancePx(const cv::Mat1b& figureMask) {
    if (figureMask.empty()) {
        return 4.0;
    }
    const cv::Rect box = cv::boundingRect(figureMask);
    return std::max(4.0, 0.03 * box.height);
}

std::optional<Joint> shortBone(const Annotation& a) {
    for (Joint j : kDrivenBones) {
        const auto c = static_cast<std::size_t>(index(j));
        const auto p = static_cast<std::size_t>(kJointParent[c]);
        if (glm::length(a.joints[c] - a.joints[p]) < kMinBonePx) {
            return j;
        }
    }
    return std::nullopt;
}

std::string keyviewProblem(const glm::dmat3& t, double maxShift) {
    if (!finite(t)) {
        return "is not finite";
    }
    if (std::abs(t[2][0]) > maxShift || std::abs(t[2][1]) > maxShift) {
        return "moves the part more than " + std::to_string(std::lround(maxShift)) +
               " px (4 drawing sizes)";
    }
    for (int c = 0; c < 2; ++c) {
        for (int r = 0; r < 2; ++r) {
            if (std::abs(t[c][r]) > 64.0) {
                return "scales the part more than 64 times";
            }
        }
    }
    // glm is column-major: t[column][row]; the bottom row is t[0][2], t[1][2], t[2][2].
    if (std::abs(t[0][2]) > 1e-9 || std::abs(t[1][2]) > 1e-9 || std::abs(t[2][2] - 1.0) > 1e-9) {
        return "is not affine (its bottom row must be 0 0 1)";
    }
    const double det = t[0][0] * t[1][1] - t[1][0] * t[0][1];
    if (std::abs(det) < 1e-12) {
        return "is singular";
    }
    return {};
}

Status validate(const Annotation& a) {
    // --- the drawing and the figure mask -----------------------------------------------------
    if (a.image.empty()) {
        return fail(Errc::Corrupt, "the drawing image is empty");
    }
    const cv::Size size = a.image.size();
    const double maxShift = 4.0 * std::max(size.width, size.height);  // keyview shift bound
    if (size.width > kMaxImageSide || size.height > kMaxImageSide) {
        return fail(Errc::TooLarge, "the drawing is " + std::to_string(size.width) + "x" +
                                        std::to_string(size.height) + ", more than " +
                                        std::to_string(kMaxImageSide) + " px on a side");
    }
    if (auto e = checkBinary(a.mask, size); !e.empty()) {
        return fail(Errc::Corrupt, "figure mask: " + e);
    }
    if (cv::countNonZero(a.mask) == 0) {
        return fail(Errc::Corrupt, "figure mask: it has no figure pixel");
    }
    {
        cv::Mat labels;
        const int n = cv::connectedComponents(a.mask, labels, 8, CV_32S) - 1;
        if (n != 1) {
            return fail(Errc::Corrupt, "figure mask: it has " + std::to_string(n) +
                                           " separate pieces; the figure must be one "
                                           "connected region (spec 1.2)");
        }
    }

    // --- joints ------------------------------------------------------------------------------
    {
        cv::Mat1f dist;
        cv::distanceTransform(~a.mask, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
        const double tol = jointTolerancePx(a.mask);
        for (int j = 0; j < kJointCount; ++j) {
            const auto& p = a.joints[static_cast<std::size_t>(j)];
            const std::string jn{kJointNames[static_cast<std::size_t>(j)]};
            if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
                return fail(Errc::Corrupt, "joint " + jn + ": position is not finite");
            }
            // In double first: a huge coordinate must not wrap into the drawing as an int.
            const bool inside =
                p.x >= -0.5 && p.y >= -0.5 && p.x < size.width - 0.5 && p.y < size.height - 0.5;
            const int x = inside ? static_cast<int>(std::lround(p.x)) : -1;
            const int y = inside ? static_cast<int>(std::lround(p.y)) : -1;
            if (!inside || x < 0 || y < 0 || x >= size.width || y >= size.height) {
                return fail(Errc::Corrupt, "joint " + jn + ": (" + std::to_string(p.x) + ", " +
                                               std::to_string(p.y) + ") is outside the drawing");
            }
            const double d = dist(y, x);
            if (d > tol) {
                return fail(Errc::Corrupt, "joint " + jn + ": (" + std::to_string(x) + ", " +
                                               std::to_string(y) + ") is " +
                                               std::to_string(static_cast<int>(std::ceil(d))) +
                                               " px outside the figure mask (tolerance " +
                                               std::to_string(static_cast<int>(tol)) + " px)");
            }
        }
    }

    // A driven bone needs a length to show a direction (spec 3.5); a joint dragged onto its
    // parent would give a rig that cannot be played.
    if (const auto j = shortBone(a)) {
        const auto p = static_cast<std::size_t>(kJointParent[static_cast<std::size_t>(index(*j))]);
        return fail(Errc::Corrupt, "joint " + std::string(name(*j)) + ": it is on " +
                                       std::string(kJointNames[p]) + " (a bone must be at least " +
                                       std::to_string(static_cast<int>(kMinBonePx)) + " px long)");
    }

    // --- feet --------------------------------------------------------------------------------
    if (!validDir(a.leftFoot.dir) || !validDir(a.rightFoot.dir)) {
        return fail(Errc::Corrupt, "feet: invalid direction");
    }

    // --- segments ----------------------------------------------------------------------------
    if (a.segments.size() > static_cast<std::size_t>(kMaxSegments)) {
        return fail(Errc::TooLarge, std::to_string(a.segments.size()) + " segments, more than " +
                                        std::to_string(kMaxSegments));
    }
    std::map<int, std::size_t> segIndex;
    for (std::size_t i = 0; i < a.segments.size(); ++i) {
        const auto& s = a.segments[i];
        if (s.id < 0 || s.id > kMaxSegmentId) {
            return fail(Errc::Corrupt, segName(i, s.id) + ": ids must be 0 to " +
                                           std::to_string(kMaxSegmentId) +
                                           " (the rig stores them in 16 bits)");
        }
        if (!segIndex.emplace(s.id, i).second) {
            return fail(Errc::Corrupt, segName(i, s.id) + ": id " + std::to_string(s.id) +
                                           " is already used by segments[" +
                                           std::to_string(segIndex[s.id]) + "]");
        }
        if (!validDir(s.dir)) {
            return fail(Errc::Corrupt, segName(i, s.id) + ": invalid direction");
        }
        if (s.label.size() > kMaxLabelLength) {
            return fail(Errc::Corrupt, segName(i, s.id) + ": label longer than " +
                                           std::to_string(kMaxLabelLength) + " bytes");
        }
        if (s.mirrorAxisX && (!std::isfinite(*s.mirrorAxisX) || *s.mirrorAxisX < 0.0 ||
                              *s.mirrorAxisX > static_cast<double>(size.width))) {
            return fail(Errc::Corrupt,
                        segName(i, s.id) + ": mirror_axis_x " + std::to_string(*s.mirrorAxisX) +
                            " is not inside the drawing [0, " + std::to_string(size.width) + "]");
        }
        if (auto e = checkBinary(s.mask, size); !e.empty()) {
            return fail(Errc::Corrupt, segName(i, s.id) + ": " + e);
        }
        if (cv::countNonZero(s.mask) == 0) {
            return fail(Errc::Corrupt, segName(i, s.id) + ": mask has no pixel");
        }
        if (auto e = outside(s.mask, a.mask, "the figure mask"); !e.empty()) {
            return fail(Errc::Corrupt, segName(i, s.id) + ": " + e);
        }
    }
    // Every parent first: the walk up below then only meets segments that exist.
    for (std::size_t i = 0; i < a.segments.size(); ++i) {
        const auto& s = a.segments[i];
        if (s.parent != -1 && !segIndex.count(s.parent)) {
            return fail(Errc::Corrupt, segName(i, s.id) + ": parent segment " +
                                           std::to_string(s.parent) + " does not exist");
        }
    }
    for (std::size_t i = 0; i < a.segments.size(); ++i) {
        const auto& s = a.segments[i];
        // Walk up: more steps than segments means a cycle.
        int p = s.parent;
        for (std::size_t steps = 0; p != -1; ++steps) {
            if (p == s.id || steps > a.segments.size()) {
                return fail(Errc::Corrupt,
                            segName(i, s.id) + ": the segment hierarchy has a cycle through it");
            }
            p = a.segments[segIndex.at(p)].parent;
        }
    }
    // Children of each parent (-1: the figure) partition the parent's pixels.
    {
        std::map<int, std::vector<std::size_t>> children;
        for (std::size_t i = 0; i < a.segments.size(); ++i) {
            children[a.segments[i].parent].push_back(i);
        }
        for (const auto& [parent, kids] : children) {
            const cv::Mat1b& pm = parent == -1 ? a.mask : a.segments[segIndex[parent]].mask;
            const std::string pn =
                parent == -1 ? std::string("the figure mask") : "segment " + std::to_string(parent);
            cv::Mat1b unionMask(size, std::uint8_t{0});
            for (std::size_t k : kids) {
                const auto& s = a.segments[k];
                cv::Mat1b overlap;
                cv::bitwise_and(unionMask, s.mask, overlap);
                if (const int n = cv::countNonZero(overlap); n > 0) {
                    return fail(Errc::Corrupt, segName(k, s.id) + ": overlaps another segment of " +
                                                   pn + " in " + std::to_string(n) +
                                                   " pixels, first at " +
                                                   at(firstNonZero(overlap)) +
                                                   " (segments must partition " + "their parent)");
                }
                if (parent != -1) {
                    if (auto e = outside(s.mask, pm, pn); !e.empty()) {
                        return fail(Errc::Corrupt, segName(k, s.id) + ": " + e);
                    }
                }
                unionMask |= s.mask;
            }
            cv::Mat1b missing;
            cv::bitwise_and(pm, ~unionMask, missing);
            if (const int n = cv::countNonZero(missing); n > 0) {
                return fail(Errc::Corrupt, "the segments of " + pn + " leave " + std::to_string(n) +
                                               " of its pixels uncovered, first at " +
                                               at(firstNonZero(missing)) +
                                               " (segments must partition their parent)");
            }
        }
    }

    // --- parts -------------------------------------------------------------------------------
    if (a.parts.size() > static_cast<std::size_t>(kMaxParts)) {
        return fail(Errc::TooLarge, std::to_string(a.parts.size()) + " parts, more than " +
                                        std::to_string(kMaxParts));
    }
    std::map<int, std::size_t> partIndex;
    for (std::size_t i = 0; i < a.parts.size(); ++i) {
        const auto& p = a.parts[i];
        if (p.id < 0) {
            return fail(Errc::Corrupt, partName(i, p.id) + ": ids must be >= 0");
        }
        if (!partIndex.emplace(p.id, i).second) {
            return fail(Errc::Corrupt, partName(i, p.id) + ": id " + std::to_string(p.id) +
                                           " is already used by parts[" +
                                           std::to_string(partIndex[p.id]) + "]");
        }
    }
    std::set<int> partsWithChildren;
    for (std::size_t i = 0; i < a.parts.size(); ++i) {
        const auto& p = a.parts[i];
        const std::string pn = partName(i, p.id);
        if (!validDir(p.dir)) {
            return fail(Errc::Corrupt, pn + ": invalid direction");
        }
        if (p.translate != Translate::None && p.translate != Translate::Smooth &&
            p.translate != Translate::Discrete) {
            return fail(Errc::Corrupt, pn + ": invalid translate");
        }
        if (p.label.size() > kMaxLabelLength) {
            return fail(Errc::Corrupt,
                        pn + ": label longer than " + std::to_string(kMaxLabelLength) + " bytes");
        }
        switch (p.parentKind) {
            case ParentKind::Root:
                if (p.parent != -1) {
                    return fail(Errc::Corrupt, pn + ": parent_kind root needs parent -1, not " +
                                                   std::to_string(p.parent));
                }
                break;
            case ParentKind::Segment:
                if (!segIndex.count(p.parent)) {
                    return fail(Errc::Corrupt, pn + ": parent segment " + std::to_string(p.parent) +
                                                   " does not exist");
                }
                break;
            case ParentKind::Part:
                if (!partIndex.count(p.parent)) {
                    return fail(Errc::Corrupt, pn + ": parent part " + std::to_string(p.parent) +
                                                   " does not exist");
                }
                partsWithChildren.insert(p.parent);
                break;
            default:
                return fail(Errc::Corrupt, pn + ": invalid parent_kind");
        }
        if (!p.mask.empty()) {
            if (auto e = checkBinary(p.mask, size); !e.empty()) {
                return fail(Errc::Corrupt, pn + ": " + e);
            }
            if (cv::countNonZero(p.mask) == 0) {
                return fail(Errc::Corrupt,
                            pn + ": mask has no pixel (leave it out for a mask-less group)");
            }
            if (auto e = outside(p.mask, a.mask, "the figure mask"); !e.empty()) {
                return fail(Errc::Corrupt, pn + ": " + e);
            }
        }
        if (p.transformLeft) {
            if (auto e = keyviewProblem(*p.transformLeft, maxShift); !e.empty()) {
                return fail(Errc::Corrupt, pn + ": transform_left " + e);
            }
        }
        if (p.transformRight) {
            if (auto e = keyviewProblem(*p.transformRight, maxShift); !e.empty()) {
                return fail(Errc::Corrupt, pn + ": transform_right " + e);
            }
        }
    }
    for (std::size_t i = 0; i < a.parts.size(); ++i) {
        const auto& p = a.parts[i];
        std::size_t cur = i;
        for (std::size_t steps = 0; a.parts[cur].parentKind == ParentKind::Part; ++steps) {
            const int parent = a.parts[cur].parent;
            if (parent == p.id || steps > a.parts.size()) {
                return fail(Errc::Corrupt,
                            partName(i, p.id) + ": the part hierarchy has a cycle through it");
            }
            cur = partIndex[parent];
        }
        if (p.mask.empty() && !partsWithChildren.count(p.id)) {
            return fail(Errc::Corrupt, partName(i, p.id) +
                                           ": a mask-less part (a group) needs at least one "
                                           "child part");
        }
    }

    // --- source ------------------------------------------------------------------------------
    const auto& h = a.source.drawingToImage;
    for (int k = 0; k < 9; ++k) {
        if (!std::isfinite(h.val[k])) {
            return fail(Errc::Corrupt, "source: drawing_to_image is not finite");
        }
    }
    if (std::abs(cv::determinant(h)) < 1e-12) {
        return fail(Errc::Corrupt, "source: drawing_to_image is singular");
    }
    if (a.source.imageSize.width < 0 || a.source.imageSize.height < 0) {
        return fail(Errc::Corrupt, "source: negative image size");
    }
    return {};
}

}  // namespace puppet::annotation
