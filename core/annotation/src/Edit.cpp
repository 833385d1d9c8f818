#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Cues.hpp>
#include <puppet/annotation/Document.hpp>
#include <puppet/annotation/Edit.hpp>
#include <puppet/image/MaskOps.hpp>

namespace puppet::annotation {
namespace {

Part* findPart(Annotation& a, int id) {
    for (auto& p : a.parts) {
        if (p.id == id) {
            return &p;
        }
    }
    return nullptr;
}

Segment* findSegment(Annotation& a, int id) {
    for (auto& s : a.segments) {
        if (s.id == id) {
            return &s;
        }
    }
    return nullptr;
}

tl::unexpected<Error> noPart(int id) {
    return fail(Errc::NotFound, "there is no part " + std::to_string(id));
}

int nextPartId(const Annotation& a) {
    int id = 0;
    for (const auto& p : a.parts) {
        id = std::max(id, p.id + 1);
    }
    return id;
}

int nextSegmentId(const Annotation& a) {
    int id = 1;
    for (const auto& s : a.segments) {
        id = std::max(id, s.id + 1);
    }
    return id;
}

bool hasChildSegments(const Annotation& a, int id) {
    return std::any_of(a.segments.begin(), a.segments.end(),
                       [&](const Segment& s) { return s.parent == id; });
}

}  // namespace

EditHistory::EditHistory(Annotation initial, std::size_t maxSteps)
    : maxSteps_(std::max<std::size_t>(maxSteps, 1)) {
    states_.push_back(std::move(initial));
    labels_.emplace_back("start");
}

Status EditHistory::commit(Annotation next, std::string label) {
    if (auto ok = validate(next); !ok) {
        return fail(ok.error().code, "edit refused (" + label + "): " + ok.error().message);
    }
    states_.resize(index_ + 1);
    labels_.resize(index_ + 1);
    states_.push_back(std::move(next));
    labels_.push_back(std::move(label));
    if (states_.size() > maxSteps_ + 1) {
        states_.erase(states_.begin());
        labels_.erase(labels_.begin());
    }
    index_ = states_.size() - 1;
    return {};
}

Status EditHistory::undo() {
    if (!canUndo()) {
        return fail(Errc::InvalidArgument, "nothing to undo");
    }
    --index_;
    return {};
}

Status EditHistory::redo() {
    if (!canRedo()) {
        return fail(Errc::InvalidArgument, "nothing to redo");
    }
    ++index_;
    return {};
}

Status EditHistory::moveJoint(Joint joint, glm::dvec2 to) {
    Annotation next = current();
    if (!std::isfinite(to.x) || !std::isfinite(to.y)) {
        return fail(Errc::InvalidArgument, "the joint's new place is not a number");
    }
    next.joints[static_cast<std::size_t>(index(joint))] = to;
    // root and hip are one point (spec 1.1): moving one moves both.
    if (joint == Joint::Root || joint == Joint::Hip) {
        next.joints[static_cast<std::size_t>(index(Joint::Root))] = to;
        next.joints[static_cast<std::size_t>(index(Joint::Hip))] = to;
    }
    return commit(std::move(next), "move " + std::string(name(joint)));
}

Status EditHistory::flipFoot(Side foot) {
    Annotation next = current();
    Foot& f = foot == Side::Left ? next.leftFoot : next.rightFoot;
    const char* n = foot == Side::Left ? "left" : "right";
    if (!f.present) {
        return fail(Errc::InvalidArgument, std::string("the ") + n + " foot is not there");
    }
    if (f.dir == Dir::None) {
        return fail(Errc::InvalidArgument,
                    std::string("the ") + n + " foot faces no side: set a direction first");
    }
    f.dir = opposite(f.dir);
    return commit(std::move(next), std::string("flip the ") + n + " foot");
}

Status EditHistory::setFoot(Side foot, bool present, Dir dir) {
    Annotation next = current();
    Foot& f = foot == Side::Left ? next.leftFoot : next.rightFoot;
    f = {present, present ? dir : Dir::None};
    return commit(std::move(next),
                  std::string("set the ") + (foot == Side::Left ? "left" : "right") + " foot");
}

Status EditHistory::setPartTranslate(int partId, Translate t) {
    Annotation next = current();
    Part* p = findPart(next, partId);
    if (!p) {
        return noPart(partId);
    }
    p->translate = t;
    return commit(std::move(next), "translate of part " + std::to_string(partId));
}

Status EditHistory::setPartDir(int partId, Dir d) {
    Annotation next = current();
    Part* p = findPart(next, partId);
    if (!p) {
        return noPart(partId);
    }
    p->dir = d;
    return commit(std::move(next), "direction of part " + std::to_string(partId));
}

Status EditHistory::togglePartEnclosed(int partId) {
    Annotation next = current();
    Part* p = findPart(next, partId);
    if (!p) {
        return noPart(partId);
    }
    p->enclosed = !p->enclosed;
    return commit(std::move(next), "enclosed of part " + std::to_string(partId));
}

Status EditHistory::togglePartHideOnBack(int partId) {
    Annotation next = current();
    Part* p = findPart(next, partId);
    if (!p) {
        return noPart(partId);
    }
    p->hideOnBack = !p->hideOnBack;
    return commit(std::move(next), "hide on back of part " + std::to_string(partId));
}

Result<int> EditHistory::makePartFromMark(cv::Point at, const std::string& label) {
    Annotation next = current();
    cv::Mat1b m = markAt(next, at);
    if (m.empty() || cv::countNonZero(m) == 0) {
        return fail(Errc::NotFound, "there is no mark inside the figure at (" +
                                        std::to_string(at.x) + ", " + std::to_string(at.y) + ")");
    }
    for (const auto& p : next.parts) {
        if (!p.mask.empty() &&
            cv::countNonZero(image::eval(p.mask & m)) * 2 > cv::countNonZero(m)) {
            return fail(Errc::InvalidArgument, "that mark is already part " + std::to_string(p.id) +
                                                   (p.label.empty() ? "" : " (" + p.label + ")"));
        }
    }
    Part part;
    part.id = nextPartId(next);
    part.label = label.substr(0, kMaxLabelLength);
    part.mask = m;
    part.translate = Translate::Smooth;
    part.enclosed = true;
    part.hideOnBack = true;
    // The deepest segment holding the mark's pixels.
    int best = -1, bestDepth = -1;
    for (const auto& s : next.segments) {
        if (cv::countNonZero(image::eval(s.mask & m)) * 2 <= cv::countNonZero(m)) {
            continue;
        }
        int depth = 0;
        for (int q = s.parent; q != -1 && depth <= kMaxSegments; ++depth) {
            const Segment* ps = findSegment(next, q);
            q = ps ? ps->parent : -1;
        }
        if (depth > bestDepth) {
            bestDepth = depth;
            best = s.id;
        }
    }
    part.parent = best;
    part.parentKind = best >= 0 ? ParentKind::Segment : ParentKind::Root;
    const int id = part.id;
    next.parts.push_back(std::move(part));
    if (auto ok = commit(std::move(next), "make a part of the mark"); !ok) {
        return tl::unexpected(ok.error());
    }
    return id;
}

Status EditHistory::removePart(int partId) {
    Annotation next = current();
    Part* p = findPart(next, partId);
    if (!p) {
        return noPart(partId);
    }
    const int parent = p->parent;
    const ParentKind kind = p->parentKind;
    for (auto& q : next.parts) {
        if (q.parentKind == ParentKind::Part && q.parent == partId) {
            q.parent = parent;
            q.parentKind = kind;
        }
    }
    next.parts.erase(std::remove_if(next.parts.begin(), next.parts.end(),
                                    [&](const Part& q) { return q.id == partId; }),
                     next.parts.end());
    // Groups (mask-less parts) left without children go too.
    for (bool changed = true; changed;) {
        changed = false;
        for (auto it = next.parts.begin(); it != next.parts.end(); ++it) {
            const int id = it->id;
            const bool childless =
                it->mask.empty() &&
                std::none_of(next.parts.begin(), next.parts.end(), [&](const Part& q) {
                    return q.parentKind == ParentKind::Part && q.parent == id;
                });
            if (childless) {
                next.parts.erase(it);
                changed = true;
                break;
            }
        }
    }
    return commit(std::move(next), "remove part " + std::to_string(partId));
}

Result<int> EditHistory::splitSegment(int segmentId, int y, Dir upper, Dir lower) {
    Annotation next = current();
    cv::Mat1b whole;
    int parent = -1;
    if (segmentId == -1) {
        if (!next.segments.empty()) {
            return fail(Errc::InvalidArgument,
                        "the figure is already split into segments: split one of them");
        }
        whole = next.mask;
    } else {
        Segment* s = findSegment(next, segmentId);
        if (!s) {
            return fail(Errc::NotFound, "there is no segment " + std::to_string(segmentId));
        }
        if (hasChildSegments(next, segmentId)) {
            return fail(Errc::InvalidArgument, "segment " + std::to_string(segmentId) +
                                                   " is split already: split one of its parts");
        }
        whole = s->mask;
        parent = s->parent;
    }
    if (y <= 0 || y >= whole.rows) {
        return fail(Errc::InvalidArgument, "the cut at row " + std::to_string(y) +
                                               " is outside the drawing (0.." +
                                               std::to_string(whole.rows) + ")");
    }
    cv::Mat1b top = whole.clone(), bottom = whole.clone();
    top.rowRange(y, top.rows).setTo(0);
    bottom.rowRange(0, y).setTo(0);
    if (cv::countNonZero(top) == 0 || cv::countNonZero(bottom) == 0) {
        return fail(Errc::InvalidArgument,
                    "the cut at row " + std::to_string(y) + " leaves nothing " +
                        (cv::countNonZero(top) == 0 ? "above" : "below") + " it");
    }
    int upperId = segmentId;
    if (segmentId == -1) {
        upperId = nextSegmentId(next);
        Segment s;
        s.id = upperId;
        s.parent = -1;
        s.mask = top;
        s.dir = upper;
        next.segments.push_back(s);
    } else {
        Segment* s = findSegment(next, segmentId);
        s->mask = top;
        s->dir = upper;
        s->mirrorAxisX.reset();
    }
    Segment low;
    low.id = nextSegmentId(next);
    low.parent = parent;
    low.mask = bottom;
    low.dir = lower;
    const int lowerId = low.id;
    next.segments.push_back(low);
    // Parts follow the half holding most of their pixels.
    for (auto& p : next.parts) {
        const bool ofSplit = (segmentId == -1 && p.parentKind == ParentKind::Root) ||
                             (p.parentKind == ParentKind::Segment && p.parent == segmentId);
        if (!ofSplit) {
            continue;
        }
        int above = 0, below = 0;
        if (!p.mask.empty()) {
            above = cv::countNonZero(image::eval(p.mask & top));
            below = cv::countNonZero(image::eval(p.mask & bottom));
        }
        if (segmentId == -1 && p.mask.empty()) {
            continue;  // a group at the figure's root stays there
        }
        p.parentKind = ParentKind::Segment;
        p.parent = below > above ? lowerId : upperId;
    }
    if (auto ok = commit(std::move(next), "split at row " + std::to_string(y)); !ok) {
        return tl::unexpected(ok.error());
    }
    return lowerId;
}

Status EditHistory::setSegmentDir(int segmentId, Dir d) {
    Annotation next = current();
    Segment* s = findSegment(next, segmentId);
    if (!s) {
        return fail(Errc::NotFound, "there is no segment " + std::to_string(segmentId));
    }
    s->dir = d;
    return commit(std::move(next), "direction of segment " + std::to_string(segmentId));
}

}  // namespace puppet::annotation
