#pragma once

// Synthetic annotated figures drawn with OpenCV for the rig tests (spec 6, A1-A8): a biped with
// a left-facing head segment (and a nose in it), eyes in a translating mask-less group that hides
// on the back, a discrete mouth, a static right-facing arrow on the torso, buttons that hide on
// the back, and a pointed (right-facing) left foot.

#include <vector>

#include <glm/vec2.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Annotation.hpp>

namespace puppet::rig::testing {

inline constexpr int kHeadId = 1, kBodyId = 2;
inline constexpr int kNoseId = 10, kEyesId = 20, kEyeLId = 21, kEyeRId = 22, kMouthId = 40;
inline constexpr int kArrowId = 50, kButton1Id = 30, kButton2Id = 31;
inline constexpr int kCutY = 165;  // head above, body from here down

struct Options {
    bool headCue = true;  // head segment faces left (else none)
    bool parts = true;    // nose, eyes, mouth, arrow, buttons
    Dir leftFoot = Dir::Right;
    Dir rightFoot = Dir::None;
    bool nestedHair = false;  // the head split into hair (a tuft, facing right) and face
};

inline constexpr int kHairId = 3, kFaceId = 4;
inline constexpr int kHairCutY = 70;

inline void setJ(annotation::Annotation& a, Joint j, double x, double y) {
    a.joints[static_cast<std::size_t>(index(j))] = glm::dvec2(x, y);
}

// Draws `shape` on the picture in `colour` and on the figure mask.
template <class Draw>
void paint(annotation::Annotation& a, cv::Scalar colour, Draw draw) {
    cv::Mat3b bgr;
    cv::cvtColor(a.image, bgr, cv::COLOR_BGRA2BGR);
    draw(bgr, colour);
    draw(a.mask, cv::Scalar(255));
    cv::cvtColor(bgr, a.image, cv::COLOR_BGR2BGRA);
}

inline cv::Mat1b partMask(const annotation::Annotation& a,
                          const std::function<void(cv::Mat&, cv::Scalar)>& draw) {
    cv::Mat1b m(a.mask.size(), std::uint8_t(0));
    cv::Mat mm = m;
    draw(mm, cv::Scalar(255));
    return m;
}

inline annotation::Annotation figure(const Options& o = {}) {
    using annotation::Annotation;
    Annotation a;
    a.image = cv::Mat4b(520, 400, cv::Vec4b(245, 240, 235, 255));
    a.mask = cv::Mat1b(a.image.size(), std::uint8_t(0));
    const cv::Scalar black(20, 20, 20);
    // Body parts, filled and outlined.
    auto poly = [](std::vector<cv::Point> p) {
        return p;
    };
    paint(a, {60, 60, 160}, [](cv::Mat& m, cv::Scalar c) {  // legs
        cv::line(m, {160, 330}, {160, 460}, c, 36);
        cv::line(m, {240, 330}, {240, 460}, c, 36);
    });
    paint(a, {40, 40, 40}, [&](cv::Mat& m, cv::Scalar c) {  // feet: round, pointed
        cv::circle(m, {158, 478}, 22, c, cv::FILLED);
        cv::fillConvexPoly(m, poly({{222, 450}, {258, 452}, {290, 482}, {222, 496}}), c);
    });
    paint(a, {200, 120, 60}, [](cv::Mat& m, cv::Scalar c) {  // torso
        cv::rectangle(m, cv::Rect(140, 165, 121, 176), c, cv::FILLED);
    });
    paint(a, {80, 160, 80}, [](cv::Mat& m, cv::Scalar c) {  // arms
        cv::line(m, {150, 185}, {70, 225}, c, 26);
        cv::line(m, {250, 185}, {330, 225}, c, 26);
    });
    paint(a, {180, 200, 250}, [](cv::Mat& m, cv::Scalar c) {  // head and neck
        cv::circle(m, {200, 105}, 55, c, cv::FILLED);
        cv::rectangle(m, cv::Rect(185, 150, 31, 20), c, cv::FILLED);
    });
    if (o.nestedHair) {
        paint(a, {30, 80, 140}, [](cv::Mat& m, cv::Scalar c) {  // a tuft on the left
            cv::circle(m, {158, 58}, 16, c, cv::FILLED);
        });
    }
    {
        cv::Mat3b bgr;
        cv::cvtColor(a.image, bgr, cv::COLOR_BGRA2BGR);
        cv::circle(bgr, {200, 105}, 55, black, 3);
        cv::line(bgr, {140, 240}, {260, 240}, black, 2);  // a belt line: texture detail
        cv::cvtColor(bgr, a.image, cv::COLOR_BGR2BGRA);
    }
    setJ(a, Joint::Root, 200, 320);
    setJ(a, Joint::Hip, 200, 320);
    setJ(a, Joint::Torso, 200, 178);
    setJ(a, Joint::Neck, 206, 105);
    setJ(a, Joint::RightShoulder, 150, 185);
    setJ(a, Joint::RightElbow, 110, 205);
    setJ(a, Joint::RightHand, 72, 224);
    setJ(a, Joint::LeftShoulder, 250, 185);
    setJ(a, Joint::LeftElbow, 290, 205);
    setJ(a, Joint::LeftHand, 328, 224);
    setJ(a, Joint::RightHip, 160, 335);
    setJ(a, Joint::RightKnee, 160, 400);
    setJ(a, Joint::RightFoot, 160, 462);
    setJ(a, Joint::LeftHip, 240, 335);
    setJ(a, Joint::LeftKnee, 240, 400);
    setJ(a, Joint::LeftFoot, 240, 462);

    annotation::Segment head, body;
    head.id = kHeadId;
    head.dir = o.headCue ? Dir::Left : Dir::None;
    head.mask = a.mask.clone();
    head.mask(cv::Rect(0, kCutY, a.mask.cols, a.mask.rows - kCutY)).setTo(0);
    body.id = kBodyId;
    body.mask = a.mask.clone();
    body.mask(cv::Rect(0, 0, a.mask.cols, kCutY)).setTo(0);
    a.segments = {head, body};
    if (o.nestedHair) {
        annotation::Segment hair, face;
        hair.id = kHairId;
        hair.parent = kHeadId;
        hair.dir = Dir::Right;
        hair.mask = head.mask.clone();
        hair.mask(cv::Rect(0, kHairCutY, a.mask.cols, a.mask.rows - kHairCutY)).setTo(0);
        face.id = kFaceId;
        face.parent = kHeadId;
        face.mask = head.mask.clone();
        face.mask(cv::Rect(0, 0, a.mask.cols, kHairCutY)).setTo(0);
        a.segments.push_back(hair);
        a.segments.push_back(face);
    }
    a.leftFoot.dir = o.leftFoot;
    a.rightFoot.dir = o.rightFoot;

    if (o.parts) {
        auto addPart = [&](int id, int parent, annotation::ParentKind kind, cv::Scalar colour,
                           const std::function<void(cv::Mat&, cv::Scalar)>& draw) {
            annotation::Part p;
            p.id = id;
            p.parent = parent;
            p.parentKind = kind;
            if (draw) {
                cv::Mat3b bgr;
                cv::cvtColor(a.image, bgr, cv::COLOR_BGRA2BGR);
                cv::Mat mb = bgr;
                draw(mb, colour);
                cv::cvtColor(bgr, a.image, cv::COLOR_BGR2BGRA);
                p.mask = partMask(a, draw);
            }
            a.parts.push_back(p);
            return a.parts.size() - 1;
        };
        using K = annotation::ParentKind;
        const auto nose =
            addPart(kNoseId, kHeadId, K::Segment, {0, 0, 200}, [](cv::Mat& m, cv::Scalar c) {
                cv::fillConvexPoly(m, std::vector<cv::Point>{{158, 112}, {178, 100}, {178, 124}},
                                   c);
            });
        a.parts[nose].dir = Dir::Left;
        a.parts[nose].label = "nose";
        const auto eyes = addPart(kEyesId, kHeadId, K::Segment, {}, {});
        a.parts[eyes].translate = annotation::Translate::Smooth;
        a.parts[eyes].hideOnBack = true;
        a.parts[eyes].label = "eyes";
        for (int id : {kEyeLId, kEyeRId}) {
            const int cx = id == kEyeLId ? 188 : 220;
            const auto e =
                addPart(id, kEyesId, K::Part, {250, 250, 250}, [cx](cv::Mat& m, cv::Scalar c) {
                    cv::circle(m, {cx, 88}, 9, c, cv::FILLED);
                });
            a.parts[e].enclosed = true;
            a.parts[e].label = "eye";
            // A pupil drawn inside each eye (texture detail, not a part).
            cv::Mat3b bgr;
            cv::cvtColor(a.image, bgr, cv::COLOR_BGRA2BGR);
            cv::circle(bgr, {cx + 3, 88}, 4, cv::Scalar(10, 10, 10), cv::FILLED);
            cv::cvtColor(bgr, a.image, cv::COLOR_BGR2BGRA);
        }
        const auto mouth =
            addPart(kMouthId, kHeadId, K::Segment, {40, 40, 220}, [](cv::Mat& m, cv::Scalar c) {
                cv::ellipse(m, cv::Point(205, 132), cv::Size(14, 6), 0, 0, 360, c, cv::FILLED);
            });
        a.parts[mouth].translate = annotation::Translate::Discrete;
        const auto arrow =
            addPart(kArrowId, kBodyId, K::Segment, {0, 200, 220}, [](cv::Mat& m, cv::Scalar c) {
                cv::fillConvexPoly(m, std::vector<cv::Point>{{212, 250}, {246, 264}, {212, 278}},
                                   c);
            });
        a.parts[arrow].dir = Dir::Right;
        for (int id : {kButton1Id, kButton2Id}) {
            const int cy = id == kButton1Id ? 200 : 290;
            const auto b =
                addPart(id, kBodyId, K::Segment, {0, 220, 240}, [cy](cv::Mat& m, cv::Scalar c) {
                    cv::circle(m, {165, cy}, 7, c, cv::FILLED);
                });
            a.parts[b].hideOnBack = true;
        }
    }
    return a;
}

}  // namespace puppet::rig::testing
