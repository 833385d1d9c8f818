#include "DemoCharacter.hpp"

#include <mutex>

#include <opencv2/imgproc.hpp>

#include <puppet/rig/Build.hpp>

#include "Drawing.hpp"

namespace puppet::testing {

namespace {

cv::Mat1b binary(const cv::Mat1b& m) {
    cv::Mat1b out;
    cv::threshold(m, out, 127, 255, cv::THRESH_BINARY);
    return out;
}

annotation::Annotation demoAnnotation() {
    demo::DemoFigure fig = demo::drawFigure(566, 7);
    for (cv::Mat1b* m : {&fig.figure, &fig.head, &fig.eyes[0], &fig.eyes[1], &fig.pupils[0],
                         &fig.pupils[1], &fig.mouth, &fig.nose}) {
        *m = binary(*m);
    }
    annotation::Annotation a;
    cv::cvtColor(fig.page, a.image, cv::COLOR_BGR2BGRA);
    a.mask = fig.figure.clone();
    for (std::size_t j = 0; j < kJointCount; ++j) {
        a.joints[j] = {fig.joints[j].x, fig.joints[j].y};
    }
    annotation::Segment head;
    head.id = kHeadSegment;
    head.label = "head";
    head.mask = fig.head.clone();
    annotation::Segment body;
    body.id = kBodySegment;
    body.label = "body";
    body.mask = fig.figure & ~fig.head;
    a.segments = {head, body};
    a.leftFoot = {true, Dir::Right};  // the figure's left foot, on the drawing's right
    a.rightFoot = {true, Dir::Left};
    auto part = [](int id, int parent, annotation::ParentKind kind, const char* label,
                   const cv::Mat1b& mask, bool enclosed) {
        annotation::Part p;
        p.id = id;
        p.parent = parent;
        p.parentKind = kind;
        p.label = label;
        p.mask = mask.clone();
        p.translate = annotation::Translate::Smooth;
        p.enclosed = enclosed;
        p.hideOnBack = true;
        return p;
    };
    using annotation::ParentKind;
    // The drawing-left eye looks far to the side in the left view (anchor-relative keyview
    // transform, drawing px): nearly in profile it leaves the head, and its enclosure clips it.
    annotation::Part eyeDL =
        part(kEyeDL, kHeadSegment, ParentKind::Segment, "eye", fig.eyes[0], true);
    glm::dmat3 lookLeft(1.0);
    lookLeft[2] = glm::dvec3(-72.0, 0.0, 1.0);
    eyeDL.transformLeft = lookLeft;
    a.parts = {eyeDL,
               part(kEyeDR, kHeadSegment, ParentKind::Segment, "eye", fig.eyes[1], true),
               part(kPupilDL, kEyeDL, ParentKind::Part, "pupil", fig.pupils[0], true),
               part(kPupilDR, kEyeDR, ParentKind::Part, "pupil", fig.pupils[1], true),
               part(kMouth, kHeadSegment, ParentKind::Segment, "mouth", fig.mouth, true),
               part(kNose, kHeadSegment, ParentKind::Segment, "nose", fig.nose, false)};
    a.source.image = "puppet-demo-drawing";
    a.source.imageSize = a.image.size();
    return a;
}

}  // namespace

Result<const DemoRig*> demoRig() {
    static std::mutex m;
    static std::unique_ptr<DemoRig> cached;
    static std::optional<Error> failure;
    std::lock_guard lock(m);
    if (cached) {
        return cached.get();
    }
    if (failure) {
        return tl::unexpected(*failure);
    }
    auto d = std::make_unique<DemoRig>();
    d->annotation = demoAnnotation();
    auto built = rig::build(d->annotation);
    if (!built) {
        failure = built.error();
        return tl::unexpected(built.error());
    }
    d->rig = std::move(*built);
    auto model = scene::CharacterModel::create(d->rig);
    if (!model) {
        failure = model.error();
        return tl::unexpected(model.error());
    }
    d->model.emplace(std::move(*model));
    cached = std::move(d);
    return cached.get();
}

motion::Clip standingClip(bool raiseLeftArm) {
    // World metres, +Y up, facing +Z: the figure's own left is +X.
    std::array<glm::vec3, motion::kClipPoints> p{};
    auto at = [&](Joint j) -> glm::vec3& {
        return p[static_cast<std::size_t>(j)];
    };
    at(Joint::Root) = {0, 0.95f, 0};
    at(Joint::Hip) = {0, 0.95f, 0};
    at(Joint::Torso) = {0, 1.25f, 0};
    at(Joint::Neck) = {0, 1.5f, 0};
    at(Joint::RightShoulder) = {-0.18f, 1.45f, 0};
    at(Joint::RightElbow) = {-0.42f, 1.24f, 0.01f};
    at(Joint::RightHand) = {-0.58f, 1.0f, 0.02f};
    at(Joint::LeftShoulder) = {0.18f, 1.45f, 0};
    at(Joint::LeftElbow) = {0.42f, 1.24f, 0.01f};
    at(Joint::LeftHand) = {0.58f, 1.0f, 0.02f};
    if (raiseLeftArm) {
        at(Joint::LeftElbow) = {0.24f, 1.72f, 0.01f};
        at(Joint::LeftHand) = {0.3f, 1.98f, 0.02f};
    }
    at(Joint::RightHip) = {-0.1f, 0.93f, 0};
    at(Joint::RightKnee) = {-0.11f, 0.5f, 0.02f};
    at(Joint::RightFoot) = {-0.12f, 0.07f, 0};
    at(Joint::LeftHip) = {0.1f, 0.93f, 0};
    at(Joint::LeftKnee) = {0.11f, 0.5f, 0.02f};
    at(Joint::LeftFoot) = {0.12f, 0.07f, 0};
    p[motion::kRightToe] = {-0.13f, 0.02f, 0.15f};
    p[motion::kLeftToe] = {0.13f, 0.02f, 0.15f};
    motion::Clip clip;
    clip.info.name = raiseLeftArm ? "stand-left-arm-up" : "stand";
    clip.info.convention = "authored";
    clip.frameTime = 1.0 / 30.0;
    clip.frameCount = 2;
    clip.hasToes = true;
    clip.points.assign(p.begin(), p.end());
    clip.points.insert(clip.points.end(), p.begin(), p.end());
    return clip;
}

}  // namespace puppet::testing
