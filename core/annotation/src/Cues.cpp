#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Cues.hpp>
#include <puppet/annotation/Document.hpp>
#include <puppet/image/MaskOps.hpp>

namespace puppet::annotation {
namespace {

cv::Point2d J(const Annotation& a, Joint j) {
    const auto& p = a.joints[static_cast<std::size_t>(index(j))];
    return {p.x, p.y};
}

cv::Point clampPt(cv::Point2d p, cv::Size s) {
    return {std::clamp(static_cast<int>(std::lround(p.x)), 0, s.width - 1),
            std::clamp(static_cast<int>(std::lround(p.y)), 0, s.height - 1)};
}

// The component of `m` holding `p`, or the one nearest to it.
cv::Mat1b componentAt(const cv::Mat1b& m, cv::Point p) {
    cv::Mat labels;
    const int n = cv::connectedComponents(m, labels, 8, CV_32S);
    if (n <= 1) {
        return {};
    }
    int l = labels.at<int>(p);
    if (l == 0) {
        double best = 1e18;
        for (int y = 0; y < m.rows; ++y) {
            for (int x = 0; x < m.cols; ++x) {
                const int v = labels.at<int>(y, x);
                const double d = std::hypot(x - p.x, y - p.y);
                if (v && d < best) {
                    best = d;
                    l = v;
                }
            }
        }
    }
    return image::eval(labels == l);
}

// A face's features, with pupils, freckles and a few strands of hair, are fewer than this; a
// document holds at most kMaxParts parts.
constexpr std::size_t kMaxFaceMarks = 32;
static_assert(kMaxFaceMarks + 8 < static_cast<std::size_t>(kMaxParts));

struct Mark {
    cv::Mat1b mask;  // filled
    cv::Rect box;
    cv::Point2d c;  // centroid
    double area = 0;
    int inside = -1;  // index of the mark whose filled inside holds this one (a pupil)
};

Part makePart(int id, std::string label, cv::Mat1b mask) {
    Part p;
    p.id = id;
    p.label = std::move(label);
    p.mask = std::move(mask);
    return p;
}

}  // namespace

cv::Mat1b headRegion(const Annotation& a, int* cutY) {
    const cv::Point2d head = J(a, Joint::Neck), torso = J(a, Joint::Torso);
    const double d = torso.y - head.y;
    if (d < 4.0 || a.mask.empty()) {
        return {};
    }
    // The narrowest row of the figure between the head point and the torso, measured on the run
    // of figure pixels through the line between them.
    int bestY = static_cast<int>(std::lround(head.y + 0.5 * d));
    int bestW = 1 << 30;
    for (int y = static_cast<int>(head.y + 0.3 * d); y <= static_cast<int>(torso.y - 0.1 * d);
         ++y) {
        if (y < 0 || y >= a.mask.rows) {
            continue;
        }
        const double f = (y - head.y) / d;
        int x = static_cast<int>(std::lround(head.x + f * (torso.x - head.x)));
        x = std::clamp(x, 0, a.mask.cols - 1);
        if (!a.mask(y, x)) {
            continue;
        }
        int x0 = x, x1 = x;
        while (x0 > 0 && a.mask(y, x0 - 1)) {
            --x0;
        }
        while (x1 < a.mask.cols - 1 && a.mask(y, x1 + 1)) {
            ++x1;
        }
        if (x1 - x0 < bestW) {
            bestW = x1 - x0;
            bestY = y;
        }
    }
    if (cutY) {
        *cutY = bestY;
    }
    const int rows = std::clamp(bestY, 1, a.mask.rows);
    const cv::Mat1b upper = a.mask.rowRange(0, rows);
    if (cv::countNonZero(upper) == 0) {
        return {};
    }
    cv::Mat1b out(a.mask.size(), std::uint8_t{0});
    const cv::Point hp = clampPt(head, upper.size());
    const cv::Mat1b piece = componentAt(upper, hp);
    if (piece.empty()) {
        return {};
    }
    piece.copyTo(out.rowRange(0, rows));
    return out;
}

cv::Mat1b innerInk(const Annotation& a, const cv::Mat1b& region) {
    const cv::Mat1b& area = region.empty() ? a.mask : region;
    const cv::Rect box = cv::boundingRect(area);
    cv::Mat1b out(a.mask.size(), std::uint8_t{0});
    if (box.area() == 0) {
        return out;
    }
    // Darker than the surroundings (works on white paper and on a coloured-in face alike), in
    // the region's box grown by half the threshold's neighbourhood.
    const int side = std::max(box.width, box.height);
    const int block = std::max(11, side / 3) | 1;
    const cv::Rect roi =
        cv::Rect(box.x - block / 2, box.y - block / 2, box.width + block, box.height + block) &
        cv::Rect({0, 0}, a.mask.size());
    if (roi.width < 3 || roi.height < 3) {
        return out;  // no threshold neighbourhood fits (OpenCV refuses a block of 1)
    }
    cv::Mat1b gray;
    cv::cvtColor(a.image(roi), gray, cv::COLOR_BGRA2GRAY);
    cv::Mat1b ink;
    cv::adaptiveThreshold(gray, ink, 255, cv::ADAPTIVE_THRESH_MEAN_C, cv::THRESH_BINARY_INV,
                          std::min(block, (std::min(roi.width, roi.height) - 1) | 1), 12);
    // Away from the outline: the region eroded by its outline's width (4% of its size).
    const int e = std::max(2, static_cast<int>(std::lround(0.04 * side)));
    cv::Mat1b inner;
    cv::erode(area(roi), inner,
              cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * e + 1, 2 * e + 1}));
    cv::Mat1b marks;
    cv::bitwise_and(ink, inner, marks);
    // Marks that touch the outline are part of it (a chin line, hair strokes): only pieces wholly
    // inside count.
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(marks, labels, stats, centroids, 8, CV_32S);
    if (n <= 1) {
        return out;
    }
    cv::Mat1b rim;
    cv::erode(inner, rim, cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
    cv::bitwise_xor(inner, rim, rim);
    std::vector<std::uint8_t> keep(static_cast<std::size_t>(n), 1);
    keep.front() = 0;
    for (int y = 0; y < rim.rows; ++y) {
        for (int x = 0; x < rim.cols; ++x) {
            if (rim(y, x)) {
                keep[static_cast<std::size_t>(labels.at<int>(y, x))] = 0;
            }
        }
    }
    cv::Mat1b o = out(roi);
    for (int y = 0; y < o.rows; ++y) {
        for (int x = 0; x < o.cols; ++x) {
            o(y, x) = keep[static_cast<std::size_t>(labels.at<int>(y, x))] ? 255 : 0;
        }
    }
    return out;
}

cv::Mat1b markAt(const Annotation& a, cv::Point p) {
    if (p.x < 0 || p.y < 0 || p.x >= a.mask.cols || p.y >= a.mask.rows) {
        return {};
    }
    const cv::Mat1b ink = innerInk(a);
    // A tap lands on or near the stroke: search a small neighbourhood.
    const int r = std::max(3, std::max(a.mask.cols, a.mask.rows) / 100);
    cv::Point hit(-1, -1);
    double best = 1e18;
    for (int y = std::max(0, p.y - r); y <= std::min(a.mask.rows - 1, p.y + r); ++y) {
        for (int x = std::max(0, p.x - r); x <= std::min(a.mask.cols - 1, p.x + r); ++x) {
            const double d = std::hypot(x - p.x, y - p.y);
            if (ink(y, x) && d < best) {
                best = d;
                hit = {x, y};
            }
        }
    }
    if (hit.x < 0) {
        return {};
    }
    cv::Mat1b m = componentAt(ink, hit);
    m = image::fillHoles(m);
    cv::bitwise_and(m, a.mask, m);
    return m;
}

Dir footDirection(const cv::Mat1b& mask, glm::dvec2 knee, glm::dvec2 ankle) {
    if (mask.empty()) {
        return Dir::None;
    }
    const cv::Point2d k(knee.x, knee.y), an(ankle.x, ankle.y);
    const double shin = cv::norm(an - k);
    if (shin < 3.0) {
        return Dir::None;
    }
    // Everything below happens in a window around the shin and the foot.
    const double win = 1.5 * shin;
    const cv::Rect roi =
        cv::Rect(static_cast<int>(std::floor(std::min(k.x, an.x) - win)),
                 static_cast<int>(std::floor(std::min(k.y, an.y) - 0.2 * shin)),
                 static_cast<int>(std::ceil(std::abs(k.x - an.x) + 2 * win)),
                 static_cast<int>(std::ceil(std::abs(k.y - an.y) + 0.2 * shin + win))) &
        cv::Rect({0, 0}, mask.size());
    if (roi.area() == 0) {
        return Dir::None;
    }
    const cv::Point2d o(roi.x, roi.y);
    const cv::Mat1b m = mask(roi);
    const cv::Point2d kl = k - o, al = an - o;
    // The leg's width at mid-shin, from the distance to the background.
    cv::Mat1f dt;
    cv::distanceTransform(m, dt, cv::DIST_L2, 3);
    const cv::Point mid = clampPt((kl + al) / 2.0, m.size());
    const double legWidth = std::max(2.0, 2.0 * dt(mid));
    // The foot: the figure below the ankle's height (less a quarter leg width), within reach of
    // the ankle, the piece holding it.
    const double reach = std::max(3.0 * legWidth, 0.9 * shin);
    cv::Mat1b foot(m.size(), std::uint8_t{0});
    const int top = static_cast<int>(std::floor(al.y - 0.25 * legWidth));
    for (int y = std::max(0, top); y < m.rows; ++y) {
        for (int x = 0; x < m.cols; ++x) {
            if (m(y, x) && std::hypot(x - al.x, y - al.y) <= reach) {
                foot(y, x) = 255;
            }
        }
    }
    if (cv::countNonZero(foot) == 0) {
        return Dir::None;
    }
    foot = componentAt(foot, clampPt(al, m.size()));
    // Extents either side of the shin's line, measured horizontally at each row.
    const cv::Point2d dir = (an - k) / shin;
    double left = 0, right = 0;
    for (int y = 0; y < foot.rows; ++y) {
        for (int x = 0; x < foot.cols; ++x) {
            if (!foot(y, x)) {
                continue;
            }
            // x of the shin's line at this row.
            const double lx = std::abs(dir.y) > 1e-6 ? al.x + (y - al.y) * dir.x / dir.y : al.x;
            left = std::max(left, lx - x);
            right = std::max(right, x - lx);
        }
    }
    // And where the foot's mass lies against the line: a round foot under the ankle sits on it.
    double offset = 0.0;
    int count = 0;
    for (int y = 0; y < foot.rows; ++y) {
        for (int x = 0; x < foot.cols; ++x) {
            if (foot(y, x)) {
                const double lx = std::abs(dir.y) > 1e-6 ? al.x + (y - al.y) * dir.x / dir.y : al.x;
                offset += x - lx;
                ++count;
            }
        }
    }
    offset /= std::max(1, count);
    const double diff = right - left;
    if (std::abs(diff) < 0.6 * legWidth || std::abs(offset) < 0.35 * legWidth) {
        return Dir::None;
    }
    if (right > 1.6 * std::max(left, 0.5) && diff > 0 && offset > 0) {
        return Dir::Right;
    }
    if (left > 1.6 * std::max(right, 0.5) && diff < 0 && offset < 0) {
        return Dir::Left;
    }
    return Dir::None;
}

CueReport findCues(Annotation& a) {
    CueReport report;
    a.parts.clear();
    a.segments.clear();

    // --- feet ------------------------------------------------------------------------------
    a.leftFoot.dir =
        footDirection(a.mask, a.joints[static_cast<std::size_t>(index(Joint::LeftKnee))],
                      a.joints[static_cast<std::size_t>(index(Joint::LeftFoot))]);
    a.rightFoot.dir =
        footDirection(a.mask, a.joints[static_cast<std::size_t>(index(Joint::RightKnee))],
                      a.joints[static_cast<std::size_t>(index(Joint::RightFoot))]);

    // --- the face --------------------------------------------------------------------------
    int cutY = 0;
    cv::Mat1b head = headRegion(a, &cutY);
    // The marks inside a region: dark pieces wholly inside, neither specks nor most of it. More
    // than a face has (polka dots, a checked hat) are a pattern: none, and `pattern` says so.
    int pattern = 0;
    const auto collect = [&](const cv::Mat1b& region) {
        std::vector<Mark> found;
        const cv::Rect rb = cv::boundingRect(region);
        const double regionArea = cv::countNonZero(region);
        const cv::Mat1b ink = innerInk(a, region);
        cv::Mat labels, stats, centroids;
        const int n =
            cv::connectedComponentsWithStats(ink(rb), labels, stats, centroids, 8, CV_32S);
        const auto boxOf = [&](int i) {
            return cv::Rect(
                rb.x + stats.at<int>(i, cv::CC_STAT_LEFT), rb.y + stats.at<int>(i, cv::CC_STAT_TOP),
                stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
        };
        std::vector<int> kept;
        for (int i = 1; i < n; ++i) {
            const double area = stats.at<int>(i, cv::CC_STAT_AREA);
            const cv::Rect box = boxOf(i);
            if (area >= std::max(6.0, 0.002 * regionArea) && area <= 0.3 * regionArea &&
                std::max(box.width, box.height) <= 0.7 * std::max(rb.width, rb.height)) {
                kept.push_back(i);
            }
        }
        if (kept.size() > kMaxFaceMarks) {
            pattern = static_cast<int>(kept.size());
            return found;
        }
        for (int i : kept) {
            const cv::Rect box = boxOf(i);
            Mark m;
            m.mask = cv::Mat1b(a.mask.size(), std::uint8_t{0});
            image::fillHoles(image::eval(labels == i)).copyTo(m.mask(rb));
            cv::bitwise_and(m.mask, region, m.mask);
            m.box = box;
            m.area = cv::countNonZero(m.mask);
            m.c = cv::Point2d(rb.x + centroids.at<double>(i, 0), rb.y + centroids.at<double>(i, 1));
            found.push_back(std::move(m));
        }
        return found;
    };
    std::vector<Mark> marks;
    if (!head.empty()) {
        marks = collect(head);
    }
    if (marks.empty() && pattern == 0) {
        // A face drawn on the body (a garlic, a candy corn: head and trunk are one): the figure
        // above the hips, the piece holding the torso.
        const int rootY =
            std::clamp(static_cast<int>(std::lround(J(a, Joint::Root).y)), 1, a.mask.rows);
        const cv::Mat1b upper = a.mask.rowRange(0, rootY);
        const cv::Mat1b piece = componentAt(upper, clampPt(J(a, Joint::Torso), upper.size()));
        if (!piece.empty()) {
            cv::Mat1b trunk(a.mask.size(), std::uint8_t{0});
            piece.copyTo(trunk.rowRange(0, rootY));
            std::vector<Mark> inTrunk = collect(trunk);
            if (!inTrunk.empty()) {
                marks = std::move(inTrunk);
                head = trunk;
            }
        }
    }
    if (head.empty()) {
        report.note = "no head found";
        return report;
    }
    if (marks.empty() && pattern > 0) {
        report.note = std::to_string(pattern) + " marks in the head: a pattern, not a face";
        return report;
    }
    const cv::Rect hb = cv::boundingRect(head);
    // A mark inside another's filled outline is its pupil (or an iris, a tooth...).
    for (std::size_t i = 0; i < marks.size(); ++i) {
        for (std::size_t j = 0; j < marks.size(); ++j) {
            if (i != j && marks[j].area > 1.5 * marks[i].area &&
                marks[j].mask(clampPt(marks[i].c, a.mask.size()))) {
                marks[i].inside = static_cast<int>(j);
            }
        }
    }
    report.marks = static_cast<int>(marks.size());
    if (marks.empty()) {
        report.note = "no marks inside the head";
        return report;
    }

    // Roles by place in the head: eyes high, a mouth low and wide, a nose between them.
    const double hw = std::max(1, hb.width), hy0 = hb.y, hh = std::max(1, hb.height);
    std::vector<int> top;  // marks not inside another
    for (std::size_t i = 0; i < marks.size(); ++i) {
        if (marks[i].inside < 0) {
            top.push_back(static_cast<int>(i));
        }
    }
    std::vector<std::string> role(marks.size(), "mark");
    // Eyes: the best pair of similar marks side by side in the upper 65% of the head.
    int e1 = -1, e2 = -1;
    double bestPair = 1e18;
    for (std::size_t i = 0; i < top.size(); ++i) {
        for (std::size_t j = i + 1; j < top.size(); ++j) {
            const Mark &m1 = marks[static_cast<std::size_t>(top[i])],
                       &m2 = marks[static_cast<std::size_t>(top[j])];
            const double dy = std::abs(m1.c.y - m2.c.y) / hh, dx = std::abs(m1.c.x - m2.c.x) / hw;
            const double ratio =
                std::max(m1.area, m2.area) / std::max(1.0, std::min(m1.area, m2.area));
            const double yMean = ((m1.c.y + m2.c.y) / 2.0 - hy0) / hh;
            // Hair and hats make a head tall: eyes sit anywhere above its lower quarter.
            if (dy > 0.15 || dx < 0.12 || dx > 0.75 || ratio > 4.0 || yMean > 0.75) {
                continue;
            }
            const double cost = dy + 0.2 * std::log(ratio) + 0.3 * yMean;
            if (cost < bestPair) {
                bestPair = cost;
                e1 = top[i];
                e2 = top[j];
            }
        }
    }
    if (e1 >= 0) {
        role[static_cast<std::size_t>(e1)] = role[static_cast<std::size_t>(e2)] = "eye";
    }
    const double eyeY =
        e1 >= 0
            ? (marks[static_cast<std::size_t>(e1)].c.y + marks[static_cast<std::size_t>(e2)].c.y) /
                  2.0
            : hy0 + 0.4 * hh;
    // Mouth: the widest mark below the eyes (lower part of the head), wider than tall.
    int mouth = -1;
    for (int i : top) {
        const Mark& m = marks[static_cast<std::size_t>(i)];
        if (role[static_cast<std::size_t>(i)] != "mark" || m.c.y < eyeY + 0.1 * hh ||
            m.box.width < 1.2 * m.box.height) {
            continue;
        }
        if (mouth < 0 || m.box.width > marks[static_cast<std::size_t>(mouth)].box.width) {
            mouth = i;
        }
    }
    if (mouth >= 0) {
        role[static_cast<std::size_t>(mouth)] = "mouth";
    }
    const double mouthY = mouth >= 0 ? marks[static_cast<std::size_t>(mouth)].c.y : hy0 + 0.85 * hh;
    // Nose: a remaining mark between the eyes' and the mouth's heights.
    int nose = -1;
    for (int i : top) {
        const Mark& m = marks[static_cast<std::size_t>(i)];
        if (role[static_cast<std::size_t>(i)] != "mark" || m.c.y < eyeY - 0.05 * hh ||
            m.c.y > mouthY) {
            continue;
        }
        if (nose < 0 || m.area > marks[static_cast<std::size_t>(nose)].area) {
            nose = i;
        }
    }
    if (nose >= 0) {
        role[static_cast<std::size_t>(nose)] = "nose";
    }
    // A single eye (a face in profile): the highest remaining mark in the upper half.
    if (e1 < 0) {
        int best = -1;
        for (int i : top) {
            const Mark& m = marks[static_cast<std::size_t>(i)];
            if (role[static_cast<std::size_t>(i)] == "mark" && (m.c.y - hy0) / hh < 0.6 &&
                (best < 0 || m.c.y < marks[static_cast<std::size_t>(best)].c.y)) {
                best = i;
            }
        }
        if (best >= 0) {
            role[static_cast<std::size_t>(best)] = "eye";
        }
    }
    for (std::size_t i = 0; i < marks.size(); ++i) {
        if (marks[i].inside >= 0) {
            role[i] = role[static_cast<std::size_t>(marks[i].inside)] == "eye" ? "pupil" : "mark";
        }
    }

    // Where the face looks: its features' centre against the head's, and a nose off centre.
    double fx = 0, fw = 0;
    for (std::size_t i = 0; i < marks.size(); ++i) {
        if (role[i] != "mark" && marks[i].inside < 0) {
            fx += marks[i].c.x * marks[i].area;
            fw += marks[i].area;
        }
    }
    cv::Moments hm = cv::moments(head, true);
    const double headCx = hm.m10 / std::max(1.0, hm.m00);
    Dir face = Dir::None;
    if (fw > 0) {
        const double off = (fx / fw - headCx) / hw;
        if (off < -0.12) {
            face = Dir::Left;
        } else if (off > 0.12) {
            face = Dir::Right;
        }
    }
    Dir noseDir = Dir::None;
    if (nose >= 0) {
        const double off = (marks[static_cast<std::size_t>(nose)].c.x - headCx) / hw;
        noseDir = off < -0.12 ? Dir::Left : off > 0.12 ? Dir::Right : Dir::None;
        if (face == Dir::None) {
            face = noseDir;
        }
    }
    report.face = face;

    // --- segments: the head facing a side is its own silhouette segment -----------------------
    int parent = -1;
    ParentKind parentKind = ParentKind::Root;
    if (face != Dir::None) {
        Segment h;
        h.id = 1;
        h.label = "head";
        h.dir = face;
        h.mask = head.clone();
        Segment body;
        body.id = 2;
        body.label = "body";
        body.mask = image::eval(a.mask & ~head);
        if (cv::countNonZero(body.mask) > 0) {
            a.segments = {h, body};
            parent = 1;
            parentKind = ParentKind::Segment;
        }
    }

    // --- parts: a mask-less "face" group holding the features --------------------------------
    Part group;
    group.id = 100;
    group.parent = parent;
    group.parentKind = parentKind;
    group.label = "face";
    group.translate = Translate::Smooth;
    group.hideOnBack = true;
    std::vector<Part> parts;
    std::vector<int> partOfMark(marks.size(), -1);
    int nextId = 101;
    for (int pass = 0; pass < 2; ++pass) {  // outlines first, then what lies inside them
        for (std::size_t i = 0; i < marks.size(); ++i) {
            if ((pass == 0) != (marks[i].inside < 0)) {
                continue;
            }
            Part p = makePart(nextId++, role[i], marks[i].mask);
            p.translate = Translate::Smooth;
            p.enclosed = true;
            p.hideOnBack = true;
            if (role[i] == "nose") {
                p.dir = noseDir;
                p.enclosed = false;  // a profile nose sticks out of the head
            }
            if (role[i] == "mark") {
                // Freckles, hair clips...: they stay where they are drawn.
                p.translate = Translate::None;
                p.hideOnBack = false;
            }
            if (marks[i].inside >= 0 &&
                partOfMark[static_cast<std::size_t>(marks[i].inside)] >= 0) {
                p.parent = partOfMark[static_cast<std::size_t>(marks[i].inside)];
                p.parentKind = ParentKind::Part;
            } else if (role[i] != "mark") {
                p.parent = group.id;
                p.parentKind = ParentKind::Part;
            } else {
                p.parent = parent;
                p.parentKind = parentKind;
            }
            partOfMark[i] = p.id;
            parts.push_back(std::move(p));
        }
    }
    const bool groupUsed = std::any_of(parts.begin(), parts.end(), [&](const Part& p) {
        return p.parentKind == ParentKind::Part && p.parent == group.id;
    });
    if (groupUsed) {
        a.parts.push_back(group);
    }
    for (auto& p : parts) {
        a.parts.push_back(std::move(p));
    }
    report.note = std::to_string(marks.size()) + " marks in the head";
    return report;
}

}  // namespace puppet::annotation
