// The Check screen: the figure with its skeleton and cues, and a helper's corrections of
// everything the paper annotates (section 3.1): joints (drag), feet (tap to flip), silhouette
// segments (a horizontal swipe splits, a tap sets the facing), part regions (tap a mark to make
// it a part or select it, then its attributes: translate, direction, enclosed, hidden on back).
// Every correction is validated (annotation::validate) before it is taken, is undoable, and
// rebuilds the rig on the worker while the screen keeps running.

#include <algorithm>
#include <cmath>
#include <numbers>

#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Document.hpp>
#include <puppet/base/Log.hpp>

#include "KioskImpl.hpp"

namespace puppet::firmware {

namespace {

constexpr std::size_t kUndoDepth = 12;

const glm::vec4 kWhite = tint(255, 255, 255);

glm::vec4 limbTint(int joint) {
    // The figure's own left in blue, right in orange, trunk in ink.
    switch (joint) {
        case index(Joint::LeftShoulder):
        case index(Joint::LeftElbow):
        case index(Joint::LeftHand):
        case index(Joint::LeftHip):
        case index(Joint::LeftKnee):
        case index(Joint::LeftFoot):
            return tint(47, 125, 225);
        case index(Joint::RightShoulder):
        case index(Joint::RightElbow):
        case index(Joint::RightHand):
        case index(Joint::RightHip):
        case index(Joint::RightKnee):
        case index(Joint::RightFoot):
            return tint(244, 130, 0);
        default:
            return tint(43, 45, 66);
    }
}

Dir cycle(Dir d) {
    return d == Dir::None ? Dir::Left : d == Dir::Left ? Dir::Right : Dir::None;
}

annotation::Translate cycle(annotation::Translate t) {
    using T = annotation::Translate;
    return t == T::None ? T::Smooth : t == T::Smooth ? T::Discrete : T::None;
}

// The deepest segment whose mask holds drawing pixel p (index into segments), or -1.
int segmentAt(const annotation::Annotation& a, cv::Point p) {
    int best = -1, bestDepth = -1;
    for (std::size_t i = 0; i < a.segments.size(); ++i) {
        const auto& s = a.segments[i];
        if (s.mask.empty() || p.x < 0 || p.y < 0 || p.x >= s.mask.cols || p.y >= s.mask.rows ||
            s.mask(p) == 0) {
            continue;
        }
        int depth = 0;
        for (int q = s.parent; q != -1 && depth < 64; ++depth) {
            int next = -1;
            for (const auto& t : a.segments) {
                if (t.id == q) {
                    next = t.parent;
                }
            }
            q = next;
        }
        if (depth > bestDepth) {
            best = static_cast<int>(i);
            bestDepth = depth;
        }
    }
    return best;
}

}  // namespace

glm::vec2 Kiosk::Impl::toScreen(glm::dvec2 p) const {
    return {check.drawRect.x + static_cast<float>(p.x * check.scale),
            check.drawRect.y + static_cast<float>(p.y * check.scale)};
}

glm::dvec2 Kiosk::Impl::toDrawing(glm::vec2 s) const {
    return {(s.x - check.drawRect.x) / check.scale, (s.y - check.drawRect.y) / check.scale};
}

std::array<Rect, 5> Kiosk::Impl::checkToolRects() const {
    // Joints, feet, segments, parts, undo: a column on the right.
    const float w = static_cast<float>(dev.display->width());
    const float h = static_cast<float>(dev.display->height());
    const float s = std::min(h / 6.5f, w * 0.1f);
    std::array<Rect, 5> r{};
    for (std::size_t i = 0; i < r.size(); ++i) {
        r[i] = {w - 2.2f * s, 10 + static_cast<float>(i) * s * 1.05f, s, s};
    }
    return r;
}

std::array<Rect, 5> Kiosk::Impl::partAttributeRects() const {
    // Translate, direction, enclosed, hidden on back, remove: a row under the drawing.
    const float h = static_cast<float>(dev.display->height());
    const float s = h / 8.0f;
    std::array<Rect, 5> r{};
    for (std::size_t i = 0; i < r.size(); ++i) {
        r[i] = {12 + static_cast<float>(i) * s * 1.15f, h - s - 10, s, s};
    }
    return r;
}

void Kiosk::Impl::refreshCheckCache() {
    check.partBoxes.clear();
    check.segmentBoxes.clear();
    if (!current || !current->annotation) {
        return;
    }
    for (const auto& p : current->annotation->parts) {
        check.partBoxes.push_back(p.mask.empty() ? cv::Rect() : cv::boundingRect(p.mask));
    }
    for (const auto& s : current->annotation->segments) {
        check.segmentBoxes.push_back(s.mask.empty() ? cv::Rect() : cv::boundingRect(s.mask));
    }
    check.drawing.pixels = current->annotation->image;
    check.drawing.bind();
}

Rect Kiosk::Impl::checkDrawingArea() const {
    const float w = static_cast<float>(dev.display->width());
    const float h = static_cast<float>(dev.display->height());
    const float u = std::min(w, h) / 480.0f;
    const auto tools = checkToolRects();
    return {10, 10, tools[0].x - 30 * u, h - 20 - h / 8.0f - 10};
}

void Kiosk::Impl::layoutCheck() {
    if (!current || !current->annotation) {
        return;
    }
    const cv::Mat& img = current->annotation->image;
    check.drawRect =
        fitRect(static_cast<float>(img.cols), static_cast<float>(img.rows), checkDrawingArea());
    check.scale = check.drawRect.w / static_cast<float>(std::max(1, img.cols));
}

void Kiosk::Impl::enterCheck(const std::string& why) {
    if (!current || !current->annotation) {
        // A gallery character has no annotation left to correct.
        note("check unavailable: " + why + " (no annotation)");
        return;
    }
    check.tool = Tool::Joints;
    check.dragJoint = -1;
    check.dragging = false;
    check.selectedPart = -1;
    check.showWhenRebuilt = false;
    // A rebuild of an earlier visit (or character) still in flight is not this one's.
    ++check.rebuildSerial;
    check.rebuilding = false;
    check.rigAnnotation = current->annotation;
    check.undo.clear();  // undo takes back this visit's corrections, never another child's
    refreshCheckCache();
    layoutCheck();
    clearStage();
    // Where the joints are on the screen, for the log (and the tests that correct them).
    std::string where = "; joints on screen:";
    for (int j = 0; j < kJointCount; ++j) {
        const glm::vec2 p = toScreen(current->annotation->joints[static_cast<std::size_t>(j)]);
        where += ' ';
        where += kJointNames[static_cast<std::size_t>(j)];
        where += '@';
        where += std::to_string(std::lround(p.x));
        where += ',';
        where += std::to_string(std::lround(p.y));
    }
    enter(State::Check, why + where);
}

bool Kiosk::Impl::applyEdit(annotation::Annotation edited, const std::string& what) {
    if (auto st = annotation::validate(edited); !st) {
        check.flashUntil = now() + milliseconds(700);
        note("correction refused (" + what + "): " + st.error().message);
        return false;
    }
    check.undo.push_back(*current->annotation);
    while (check.undo.size() > kUndoDepth) {
        check.undo.pop_front();
    }
    current->annotation = std::move(edited);
    ++check.edits;
    refreshCheckCache();
    note("correction: " + what);
    rebuild();
    return true;
}

void Kiosk::Impl::rebuild() {
    const std::uint64_t serial = ++check.rebuildSerial;
    check.rebuilding = true;
    check.rebuildSince = now();
    annotation::Annotation copy = *current->annotation;
    const std::string nm = current->name;
    worker->submitUrgent(
        [this, serial, copy = std::move(copy), nm, l = loop.get()]() mutable {
            auto c = buildCharacter(std::move(copy), nm, 1.0);
            Result<std::shared_ptr<CharacterAsset>> r =
                c ? Result<std::shared_ptr<CharacterAsset>>(
                        std::shared_ptr<CharacterAsset>(std::move(*c)))
                  : Result<std::shared_ptr<CharacterAsset>>(tl::unexpected(c.error()));
            l->post(
                [this, serial, r = std::move(r)]() mutable { onRebuilt(serial, std::move(r)); });
        },
        [this, serial, l = loop.get()](const std::string& what) {
            l->post([this, serial, what] {
                onRebuilt(serial,
                          tl::unexpected(Error{Errc::Internal, "the rig build threw: " + what}));
            });
        });
}

void Kiosk::Impl::dropRebuild(const std::string& why) {
    if (!check.rebuilding) {
        return;
    }
    ++check.rebuildSerial;
    check.rebuilding = false;
    check.showWhenRebuilt = false;
    if (current && check.rigAnnotation) {
        current->annotation = check.rigAnnotation;
        if (state == State::Check) {
            refreshCheckCache();
        }
    }
    note(why + "; the figure is as its rig has it, without the corrections still being built");
}

void Kiosk::Impl::onRebuilt(std::uint64_t serial, Result<std::shared_ptr<CharacterAsset>> r) {
    if (serial != check.rebuildSerial) {
        if (r) {
            retire(std::move(*r));
        }
        return;
    }
    check.rebuilding = false;
    if (!r) {
        check.flashUntil = now() + milliseconds(900);
        check.showWhenRebuilt = false;  // play waits for a rig that is not coming
        note("the corrected rig could not be built: " + r.error().message);
        return;
    }
    std::shared_ptr<CharacterAsset> next = std::move(*r);
    check.rigAnnotation = next->annotation;  // what this rig is made of
    if (current) {
        next->galleryId = current->galleryId;
        next->corrected = current->galleryId != 0;
        // The screen shows the newest annotation (a later edit may be waiting to be built).
        if (current->annotation) {
            next->annotation = current->annotation;
        }
        retire(current);
    }
    current = std::move(next);
    note("rig rebuilt in " + std::to_string(std::lround(current->buildMs)) + " ms");
    if (check.showWhenRebuilt && state == State::Check) {
        check.showWhenRebuilt = false;
        startShow();
    }
}

void Kiosk::Impl::checkButton(Button b) {
    if (b == Button::Play) {
        if (check.rebuilding) {
            check.showWhenRebuilt = true;
        } else {
            startShow();
        }
    } else if (b == Button::Next) {
        check.tool = static_cast<Tool>((static_cast<int>(check.tool) + 1) % 4);
        check.selectedPart = -1;
        check.dragJoint = -1;  // a drag of the joints tool ends with it
    } else if (b == Button::Turn && !check.undo.empty()) {
        annotation::Annotation prev = std::move(check.undo.back());
        check.undo.pop_back();
        current->annotation = std::move(prev);
        check.selectedPart = -1;  // the parts may differ now
        check.dragJoint = -1;
        refreshCheckCache();
        note("correction undone");
        rebuild();
    }
}

void Kiosk::Impl::commitJointDrag(const std::string& how) {
    const int j = check.dragJoint;
    check.dragJoint = -1;
    if (j < 0 || !current || !current->annotation) {
        return;
    }
    annotation::Annotation e = *current->annotation;
    const glm::dvec2 d = check.dragTo;
    e.joints[static_cast<std::size_t>(j)] = d;
    if (j == index(Joint::Root) || j == index(Joint::Hip)) {
        // Root and hip are one point of the skeleton.
        e.joints[static_cast<std::size_t>(index(Joint::Root))] = d;
        e.joints[static_cast<std::size_t>(index(Joint::Hip))] = d;
    }
    applyEdit(std::move(e), "joint " + std::string(kJointNames[static_cast<std::size_t>(j)]) +
                                " moved to (" + std::to_string(std::lround(d.x)) + ", " +
                                std::to_string(std::lround(d.y)) + ")" + how);
}

void Kiosk::Impl::letGoOfHeldDrag(Duration held) {
    const std::string s =
        std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(held).count());
    check.dragging = false;
    if (check.dragJoint >= 0) {
        commitJointDrag(" (held still for " + s + " ms: kept where it is)");
    } else {
        note("a touch held still for " + s + " ms was let go");
    }
}

void Kiosk::Impl::checkGesture(const drivers::Gesture& g) {
    using K = drivers::GestureKind;
    if (g.kind == K::DragStart) {
        check.dragging = true;
    } else if (g.kind == K::DragEnd || g.kind == K::Cancel) {
        check.dragging = false;
    }
    if (!current || !current->annotation) {
        return;
    }
    const annotation::Annotation& a = *current->annotation;
    const float w = static_cast<float>(dev.display->width());
    const float h = static_cast<float>(dev.display->height());
    const float u = std::min(w, h) / 480.0f;
    // The play button.
    const glm::vec2 bc{w - 62 * u, h - 62 * u};
    if (g.kind == K::Tap && std::hypot(g.x - bc.x, g.y - bc.y) < 48 * u) {
        checkButton(Button::Play);
        return;
    }
    // Tools and undo.
    if (g.kind == K::Tap) {
        const auto tools = checkToolRects();
        for (std::size_t i = 0; i < tools.size(); ++i) {
            if (tools[i].contains(g.x, g.y)) {
                if (i == 4) {
                    checkButton(Button::Turn);
                } else {
                    check.tool = static_cast<Tool>(i);
                    check.selectedPart = -1;
                }
                return;
            }
        }
        if (check.tool == Tool::Parts && check.selectedPart >= 0 &&
            static_cast<std::size_t>(check.selectedPart) < a.parts.size()) {
            const auto attrs = partAttributeRects();
            for (std::size_t i = 0; i < attrs.size(); ++i) {
                if (!attrs[i].contains(g.x, g.y)) {
                    continue;
                }
                annotation::Annotation e = a;
                auto& p = e.parts[static_cast<std::size_t>(check.selectedPart)];
                std::string what = "part " + std::to_string(p.id) + " ";
                switch (i) {
                    case 0:
                        p.translate = cycle(p.translate);
                        what += "translate " + std::string(annotation::name(p.translate));
                        break;
                    case 1:
                        p.dir = cycle(p.dir);
                        what += "direction " + std::string(puppet::name(p.dir));
                        break;
                    case 2:
                        p.enclosed = !p.enclosed;
                        what += p.enclosed ? "enclosed" : "not enclosed";
                        break;
                    case 3:
                        p.hideOnBack = !p.hideOnBack;
                        what += p.hideOnBack ? "hidden on the back" : "shown on the back";
                        break;
                    default: {
                        const int id = p.id;
                        // Children of the removed part go to its parent.
                        for (auto& q : e.parts) {
                            if (q.parentKind == annotation::ParentKind::Part && q.parent == id) {
                                q.parent = p.parent;
                                q.parentKind = p.parentKind;
                            }
                        }
                        e.parts.erase(e.parts.begin() + check.selectedPart);
                        check.selectedPart = -1;
                        what += "is not a part region any more";
                    }
                }
                applyEdit(std::move(e), what);
                return;
            }
        }
    }
    const glm::dvec2 d = toDrawing({g.x, g.y});
    const glm::dvec2 d0 = toDrawing({g.startX, g.startY});
    const cv::Point px(static_cast<int>(std::lround(d.x)), static_cast<int>(std::lround(d.y)));
    const bool inside = px.x >= 0 && px.y >= 0 && px.x < a.mask.cols && px.y < a.mask.rows;
    const double grab = 30.0 * u / check.scale;  // drawing px
    switch (check.tool) {
        case Tool::Joints:
            // Grabbed when the finger starts moving: a long press lifted without moving sends
            // no end, and left a joint held (and the check screen waiting) for good.
            if (g.kind == K::DragStart) {
                double best = grab;
                check.dragJoint = -1;
                for (int j = 0; j < kJointCount; ++j) {
                    const double dist = glm::length(a.joints[static_cast<std::size_t>(j)] - d0);
                    if (dist < best) {
                        best = dist;
                        check.dragJoint = j;
                    }
                }
            }
            if ((g.kind == K::DragStart || g.kind == K::DragMove) && check.dragJoint >= 0) {
                check.dragTo = d;
            } else if (g.kind == K::DragEnd && check.dragJoint >= 0) {
                check.dragTo = d;
                commitJointDrag("");
            } else if (g.kind == K::Cancel) {
                check.dragJoint = -1;
            }
            break;
        case Tool::Feet:
            if (g.kind == K::Tap) {
                const double dl =
                    glm::length(a.joints[static_cast<std::size_t>(index(Joint::LeftFoot))] - d);
                const double dr =
                    glm::length(a.joints[static_cast<std::size_t>(index(Joint::RightFoot))] - d);
                if (std::min(dl, dr) > grab * 1.5) {
                    break;
                }
                annotation::Annotation e = a;
                annotation::Foot& f = dl < dr ? e.leftFoot : e.rightFoot;
                f.dir = cycle(f.dir);
                applyEdit(std::move(e), std::string(dl < dr ? "left" : "right") + " foot faces " +
                                            std::string(puppet::name(f.dir)));
            }
            break;
        case Tool::Segments:
            if (g.kind == K::DragEnd && std::abs(g.x - g.startX) > 3 * std::abs(g.y - g.startY) &&
                std::abs(g.x - g.startX) > 40 * u) {
                // A horizontal swipe splits the segment under it at that height.
                const int y = static_cast<int>(std::lround((d.y + d0.y) / 2));
                const cv::Point mid(static_cast<int>(std::lround((d.x + d0.x) / 2)), y);
                annotation::Annotation e = a;
                int si = segmentAt(e, mid);
                cv::Mat1b whole = si >= 0 ? e.segments[static_cast<std::size_t>(si)].mask : e.mask;
                const int parent = si >= 0 ? e.segments[static_cast<std::size_t>(si)].parent : -1;
                const Dir dir = si >= 0 ? e.segments[static_cast<std::size_t>(si)].dir : Dir::None;
                if (si >= 0) {
                    const int sid = e.segments[static_cast<std::size_t>(si)].id;
                    for (const auto& s : e.segments) {
                        if (s.parent == sid) {
                            check.flashUntil = now() + milliseconds(700);
                            note("correction refused: that segment is split already");
                            return;
                        }
                    }
                }
                if (y <= 0 || y >= whole.rows) {
                    break;
                }
                cv::Mat1b top(whole.size(), std::uint8_t{0}), bottom(whole.size(), std::uint8_t{0});
                whole.rowRange(0, y).copyTo(top.rowRange(0, y));
                whole.rowRange(y, whole.rows).copyTo(bottom.rowRange(y, whole.rows));
                if (cv::countNonZero(top) == 0 || cv::countNonZero(bottom) == 0) {
                    break;
                }
                int nextId = 1;
                for (const auto& s : e.segments) {
                    nextId = std::max(nextId, s.id + 1);
                }
                annotation::Segment upper, lower;
                upper.id = si >= 0 ? e.segments[static_cast<std::size_t>(si)].id : nextId++;
                lower.id = nextId;
                upper.parent = lower.parent = parent;
                upper.dir = lower.dir = dir;
                upper.mask = top;
                lower.mask = bottom;
                upper.label = "upper";
                lower.label = "lower";
                if (si >= 0) {
                    e.segments[static_cast<std::size_t>(si)] = upper;
                } else {
                    e.segments.push_back(upper);
                }
                e.segments.push_back(lower);
                // Parts hanging on the split segment go with the half that holds most of them.
                for (auto& p : e.parts) {
                    if (p.parentKind == annotation::ParentKind::Segment && p.parent == upper.id &&
                        !p.mask.empty()) {
                        cv::Mat both;
                        cv::bitwise_and(p.mask, bottom, both);
                        const int below = cv::countNonZero(both);
                        if (below * 2 > cv::countNonZero(p.mask)) {
                            p.parent = lower.id;
                        }
                    }
                }
                applyEdit(std::move(e), "split at y " + std::to_string(y));
            } else if (g.kind == K::Tap && inside) {
                const int si = segmentAt(a, px);
                if (si < 0) {
                    break;
                }
                annotation::Annotation e = a;
                auto& s = e.segments[static_cast<std::size_t>(si)];
                s.dir = cycle(s.dir);
                applyEdit(std::move(e), "segment " + std::to_string(s.id) + " faces " +
                                            std::string(puppet::name(s.dir)));
            }
            break;
        case Tool::Parts:
            if (g.kind == K::Tap && inside) {
                // An existing part under the finger: select it (the smallest that holds it).
                int hit = -1;
                long area = 0;
                for (std::size_t i = 0; i < a.parts.size(); ++i) {
                    const auto& p = a.parts[i];
                    if (!p.mask.empty() && p.mask(px) > 0) {
                        const long n = cv::countNonZero(p.mask);
                        if (hit < 0 || n < area) {
                            hit = static_cast<int>(i);
                            area = n;
                        }
                    }
                }
                if (hit >= 0) {
                    check.selectedPart = hit == check.selectedPart ? -1 : hit;
                    break;
                }
                // Else the mark under the finger becomes a part region.
                cv::Mat grey;
                cv::cvtColor(a.image, grey, cv::COLOR_BGRA2GRAY);
                cv::Mat ink;
                cv::compare(grey, 150, ink, cv::CMP_LT);
                cv::bitwise_and(ink, a.mask, ink);
                cv::Mat lab;
                const int n = cv::connectedComponents(ink, lab, 8, CV_32S);
                int want = 0;
                const int r = std::max(2, static_cast<int>(grab / 3));
                for (int dy = -r; dy <= r && want == 0; ++dy) {
                    for (int dx = -r; dx <= r && want == 0; ++dx) {
                        const cv::Point q = px + cv::Point(dx, dy);
                        if (q.x >= 0 && q.y >= 0 && q.x < lab.cols && q.y < lab.rows) {
                            want = lab.at<int>(q);
                        }
                    }
                }
                if (want <= 0 || want >= n) {
                    check.flashUntil = now() + milliseconds(500);
                    break;
                }
                cv::Mat1b mark;
                cv::compare(lab, want, mark, cv::CMP_EQ);
                // A filled mark: the eye's outline and its inside.
                std::vector<std::vector<cv::Point>> contours;
                cv::findContours(mark.clone(), contours, cv::RETR_EXTERNAL,
                                 cv::CHAIN_APPROX_SIMPLE);
                cv::drawContours(mark, contours, -1, cv::Scalar(255), cv::FILLED);
                cv::bitwise_and(mark, a.mask, mark);
                const int pixels = cv::countNonZero(mark);
                if (pixels < 4 || pixels > cv::countNonZero(a.mask) / 4) {
                    check.flashUntil = now() + milliseconds(600);
                    note("correction refused: that mark is the outline, not a part");
                    break;
                }
                annotation::Annotation e = a;
                annotation::Part p;
                int nextId = 1;
                for (const auto& q : e.parts) {
                    nextId = std::max(nextId, q.id + 1);
                }
                p.id = nextId;
                p.label = "mark";
                p.mask = mark;
                p.translate = annotation::Translate::Smooth;
                p.enclosed = true;
                p.hideOnBack = true;
                const int si = segmentAt(e, px);
                if (si >= 0) {
                    p.parent = e.segments[static_cast<std::size_t>(si)].id;
                    p.parentKind = annotation::ParentKind::Segment;
                }
                e.parts.push_back(std::move(p));
                check.selectedPart = static_cast<int>(e.parts.size()) - 1;
                if (!applyEdit(std::move(e), "a mark became part " + std::to_string(nextId))) {
                    check.selectedPart = -1;
                }
            }
            break;
    }
    if (g.kind == K::DragEnd || g.kind == K::Cancel) {
        check.dragJoint = -1;  // whatever tool the drag ended under
    }
}

void Kiosk::Impl::drawCheck(float w, float h) {
    const double t = seconds();
    const float u = static_cast<float>(std::min(w, h)) / 480.0f;
    const PictureBook& pb = *pictures;
    list.clearColor = tint(226, 222, 214);
    if (!current || !current->annotation) {
        return;
    }
    const annotation::Annotation& a = *current->annotation;
    const auto tools = checkToolRects();
    layoutCheck();
    painter.quad(check.drawing.ref, check.drawRect, kWhite);
    const scene::TextureRef& white = pb.icon(Icon::White);
    // Segments: their boxes' split lines and facing arrows.
    for (std::size_t i = 0; i < a.segments.size() && i < check.segmentBoxes.size(); ++i) {
        const cv::Rect& b = check.segmentBoxes[i];
        const glm::vec2 tl = toScreen({b.x, b.y}), br = toScreen({b.x + b.width, b.y + b.height});
        painter.line(white, {tl.x, tl.y}, {br.x, tl.y}, 2 * u, tint(120, 80, 200, 0.7f));
        const Dir dir = a.segments[i].dir;
        const Icon ic = dir == Dir::Left    ? Icon::ArrowLeft
                        : dir == Dir::Right ? Icon::ArrowRight
                                            : Icon::Ring;
        const float s = 22 * u;
        painter.quad(pb.icon(ic), {br.x + 4 * u, (tl.y + br.y) / 2 - s / 2, s, s},
                     tint(120, 80, 200, check.tool == Tool::Segments ? 1.0f : 0.5f));
    }
    // Parts: their boxes, coloured by how they move.
    for (std::size_t i = 0; i < a.parts.size() && i < check.partBoxes.size(); ++i) {
        const cv::Rect& b = check.partBoxes[i];
        if (b.empty()) {
            continue;
        }
        const auto& p = a.parts[i];
        const glm::vec4 col = p.translate == annotation::Translate::None     ? tint(140, 140, 140)
                              : p.translate == annotation::Translate::Smooth ? tint(52, 178, 74)
                                                                             : tint(47, 125, 225);
        const glm::vec2 tl = toScreen({b.x - 1, b.y - 1}),
                        br = toScreen({b.x + b.width + 1, b.y + b.height + 1});
        const glm::vec2 c[4] = {tl, {br.x, tl.y}, br, {tl.x, br.y}};
        painter.outline(white, c, (static_cast<int>(i) == check.selectedPart ? 4.0f : 2.0f) * u,
                        col);
    }
    // Bones and joints.
    glm::dvec2 joints[kJointCount];
    for (int j = 0; j < kJointCount; ++j) {
        joints[j] = a.joints[static_cast<std::size_t>(j)];
    }
    if (check.dragJoint >= 0) {
        joints[check.dragJoint] = check.dragTo;
        if (check.dragJoint == index(Joint::Root) || check.dragJoint == index(Joint::Hip)) {
            joints[index(Joint::Root)] = joints[index(Joint::Hip)] = check.dragTo;
        }
    }
    for (int j = 1; j < kJointCount; ++j) {
        const int p = kJointParent[static_cast<std::size_t>(j)];
        painter.line(white, toScreen(joints[p]), toScreen(joints[j]), 4 * u, limbTint(j));
    }
    for (int j = 0; j < kJointCount; ++j) {
        const float r = (j == check.dragJoint ? 10.0f : 6.0f) * u;
        const glm::vec2 c = toScreen(joints[j]);
        painter.quad(pb.icon(Icon::Disc), {c.x - r - u, c.y - r - u, 2 * r + 2 * u, 2 * r + 2 * u},
                     kWhite);
        painter.quad(pb.icon(Icon::Disc), {c.x - r, c.y - r, 2 * r, 2 * r}, limbTint(j));
    }
    // Feet directions.
    for (int side = 0; side < 2; ++side) {
        const annotation::Foot& f = side == 0 ? a.leftFoot : a.rightFoot;
        const glm::vec2 c = toScreen(joints[index(side == 0 ? Joint::LeftFoot : Joint::RightFoot)]);
        const Icon ic = f.dir == Dir::Left    ? Icon::ArrowLeft
                        : f.dir == Dir::Right ? Icon::ArrowRight
                                              : Icon::Foot;
        const float s = 24 * u;
        painter.quad(pb.icon(ic), {c.x - s / 2, c.y + 6 * u, s, s},
                     tint(43, 45, 66, check.tool == Tool::Feet ? 1.0f : 0.55f));
    }
    // Tools.
    const Icon toolIcons[5] = {Icon::Hand, Icon::Foot, Icon::Scissors, Icon::Eye, Icon::Undo};
    for (std::size_t i = 0; i < 5; ++i) {
        const Rect& r = tools[i];
        const bool on = i < 4 && static_cast<std::size_t>(check.tool) == i;
        painter.quad(pb.icon(Icon::Disc), r, on ? tint(43, 45, 66) : tint(255, 255, 255, 0.8f));
        painter.quad(
            pb.icon(toolIcons[i]), {r.x + r.w * 0.2f, r.y + r.h * 0.2f, r.w * 0.6f, r.h * 0.6f},
            on ? kWhite
               : (i == 4 && check.undo.empty() ? tint(43, 45, 66, 0.3f) : tint(43, 45, 66)));
    }
    // The selected part's attributes.
    if (check.tool == Tool::Parts && check.selectedPart >= 0 &&
        static_cast<std::size_t>(check.selectedPart) < a.parts.size()) {
        const auto& p = a.parts[static_cast<std::size_t>(check.selectedPart)];
        const auto attrs = partAttributeRects();
        const Icon icons[5] = {Icon::Next,
                               p.dir == Dir::Left    ? Icon::ArrowLeft
                               : p.dir == Dir::Right ? Icon::ArrowRight
                                                     : Icon::Disc,
                               Icon::Ring, Icon::Turn, Icon::Trash};
        const bool on[5] = {p.translate != annotation::Translate::None, p.dir != Dir::None,
                            p.enclosed, p.hideOnBack, false};
        for (std::size_t i = 0; i < 5; ++i) {
            const Rect& r = attrs[i];
            const glm::vec4 bg = i == 0 && p.translate == annotation::Translate::Discrete
                                     ? tint(47, 125, 225)
                                 : on[i] ? tint(52, 178, 74)
                                         : tint(255, 255, 255, 0.85f);
            painter.quad(pb.icon(Icon::Disc), r, i == 4 ? tint(200, 60, 50) : bg);
            painter.quad(pb.icon(icons[i]),
                         {r.x + r.w * 0.22f, r.y + r.h * 0.22f, r.w * 0.56f, r.h * 0.56f},
                         on[i] || i == 4 ? kWhite : tint(43, 45, 66));
        }
    }
    if (now() < check.flashUntil) {
        const float s = 120 * u;
        painter.quad(pb.icon(Icon::Cross),
                     {check.drawRect.center().x - s / 2, check.drawRect.center().y - s / 2, s, s},
                     tint(200, 60, 50, 0.85f));
    }
    // Play, with the time left before it goes on by itself.
    const glm::vec2 bc{w - 62 * u, h - 62 * u};
    drawButtonHint(Button::Play, bc, 40 * u, t, true);
    if (check.rebuilding) {
        for (int i = 0; i < 6; ++i) {
            const float ang = 2 * std::numbers::pi_v<float> * static_cast<float>(i) / 6 +
                              static_cast<float>(t) * 4;
            const glm::vec2 q = bc + glm::vec2(std::cos(ang), std::sin(ang)) * 52.0f * u;
            painter.quad(pb.icon(Icon::Disc), {q.x - 4 * u, q.y - 4 * u, 8 * u, 8 * u},
                         tint(43, 45, 66));
        }
    } else {
        const double idle =
            std::chrono::duration<double, std::milli>(now() - std::max(lastInput, stateSince))
                .count();
        // A drag under way holds the screen: the ring stays full.
        drawCountdown(bc, 52 * u,
                      check.dragging ? 1.0 : 1.0 - idle / opt.board.kiosk.checkTimeoutMs);
    }
}

}  // namespace puppet::firmware
