#pragma once

// A small valid annotation drawn with OpenCV, for the document and edit tests.

#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Annotation.hpp>

namespace puppet::annotation::testing {

// A 200x300 stick-ish figure: head disc, trunk, arms, legs (figure = 255), joints on it,
// two segments (head above y = 80, body below), an eye pair under a mask-less "eyes" group and
// a mouth, all on the head segment.
inline Annotation makeFigure() {
    Annotation a;
    const cv::Size size(200, 300);
    a.image = cv::Mat4b(size, cv::Vec4b(250, 250, 250, 255));
    a.mask = cv::Mat1b::zeros(size);
    cv::circle(a.mask, {100, 50}, 35, 255, cv::FILLED);
    cv::rectangle(a.mask, cv::Rect(75, 80, 50, 110), 255, cv::FILLED);
    cv::line(a.mask, {80, 100}, {20, 150}, 255, 14);
    cv::line(a.mask, {120, 100}, {180, 150}, 255, 14);
    cv::line(a.mask, {85, 185}, {70, 285}, 255, 16);
    cv::line(a.mask, {115, 185}, {130, 285}, 255, 16);
    a.image.setTo(cv::Vec4b(60, 40, 40, 255), a.mask);

    using J = Joint;
    auto set = [&](J j, double x, double y) {
        a.joints[static_cast<std::size_t>(index(j))] = {x, y};
    };
    set(J::Root, 100, 180);
    set(J::Hip, 100, 180);
    set(J::Torso, 100, 100);
    set(J::Neck, 100, 50);
    set(J::RightShoulder, 82, 100);
    set(J::RightElbow, 50, 125);
    set(J::RightHand, 22, 148);
    set(J::LeftShoulder, 118, 100);
    set(J::LeftElbow, 150, 125);
    set(J::LeftHand, 178, 148);
    set(J::RightHip, 88, 185);
    set(J::RightKnee, 78, 235);
    set(J::RightFoot, 71, 280);
    set(J::LeftHip, 112, 185);
    set(J::LeftKnee, 122, 235);
    set(J::LeftFoot, 129, 280);

    Segment head;
    head.id = 1;
    head.label = "head";
    head.dir = Dir::Left;
    head.mask = cv::Mat1b::zeros(size);
    head.mask.rowRange(0, 80).setTo(255);
    head.mask &= a.mask;
    head.mirrorAxisX = 100.0;
    Segment body;
    body.id = 2;
    body.label = "body";
    body.mask = a.mask & ~head.mask;
    a.segments = {head, body};

    Part eyes;
    eyes.id = 10;
    eyes.parent = 1;
    eyes.parentKind = ParentKind::Segment;
    eyes.label = "eyes";
    eyes.translate = Translate::Smooth;
    eyes.hideOnBack = true;
    eyes.transformLeft = glm::dmat3(1.0);
    (*eyes.transformLeft)[2][0] = -8.0;  // translate x by -8 px
    Part eyeL, eyeR, mouth;
    eyeL.id = 11;
    eyeL.parent = 10;
    eyeL.parentKind = ParentKind::Part;
    eyeL.label = "eye";
    eyeL.mask = cv::Mat1b::zeros(size);
    cv::circle(eyeL.mask, {88, 42}, 5, 255, cv::FILLED);
    eyeL.enclosed = true;
    eyeR = eyeL;  // shares eyeL's mask buffer: give it its own (assigning zeros() would not)
    eyeR.id = 12;
    eyeR.mask = cv::Mat1b(size, std::uint8_t{0});
    cv::circle(eyeR.mask, {112, 42}, 5, 255, cv::FILLED);
    mouth.id = 13;
    mouth.parent = 1;
    mouth.parentKind = ParentKind::Segment;
    mouth.label = "mouth";
    mouth.mask = cv::Mat1b::zeros(size);
    cv::ellipse(mouth.mask, {100, 65}, {12, 5}, 0, 0, 180, 255, cv::FILLED);
    mouth.translate = Translate::Discrete;
    mouth.dir = Dir::Right;
    mouth.enclosed = true;
    mouth.hideOnBack = true;
    a.parts = {eyes, eyeL, eyeR, mouth};

    a.leftFoot = {true, Dir::Left};
    a.rightFoot = {false, Dir::None};
    a.source.image = "photo.jpg";
    a.source.imageSize = {1000, 1500};
    a.source.drawingToImage = cv::Matx33d(2, 0, 300, 0, 2, 400, 0, 0, 1);
    return a;
}

}  // namespace puppet::annotation::testing
