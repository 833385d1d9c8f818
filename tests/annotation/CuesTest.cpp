#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Cues.hpp>
#include <puppet/annotation/Document.hpp>

namespace puppet::annotation {
namespace {

// A big round head on a trunk, outlined in black on white; `dots` squares of `side` px every
// `pitch` px inside the head (side 0: a face of two eyes and a mouth instead). Joints on the
// figure.
Annotation headWith(int side, int pitch, int& dots) {
    Annotation a;
    const cv::Size size(512, 512);
    cv::Mat3b img(size, cv::Vec3b(255, 255, 255));
    a.mask = cv::Mat1b::zeros(size);
    const cv::Point head(256, 165);
    const int r = 150;
    cv::circle(a.mask, head, r, 255, cv::FILLED);
    cv::rectangle(a.mask, cv::Rect(216, 300, 80, 200), 255, cv::FILLED);
    cv::circle(img, head, r, {20, 20, 20}, 3);
    dots = 0;
    if (side == 0) {
        cv::circle(img, {206, 130}, 12, {0, 0, 0}, cv::FILLED);
        cv::circle(img, {306, 130}, 12, {0, 0, 0}, cv::FILLED);
        cv::ellipse(img, {256, 230}, {50, 10}, 0, 0, 360, {0, 0, 0}, cv::FILLED);
    } else {
        for (int y = 20; y < 320; y += pitch) {
            for (int x = 100; x < 420; x += pitch) {
                if (std::hypot(x + side / 2 - head.x, y + side / 2 - head.y) < r - 20) {
                    cv::rectangle(img, cv::Rect(x, y, side, side), {0, 0, 0}, cv::FILLED);
                    ++dots;
                }
            }
        }
    }
    cv::cvtColor(img, a.image, cv::COLOR_BGR2BGRA);
    const auto set = [&](Joint j, double x, double y) {
        a.joints[static_cast<std::size_t>(index(j))] = {x, y};
    };
    set(Joint::Neck, 256, 165);
    set(Joint::Torso, 256, 350);
    set(Joint::Root, 256, 450);
    set(Joint::Hip, 256, 451);
    set(Joint::RightShoulder, 226, 320);
    set(Joint::RightElbow, 224, 360);
    set(Joint::RightHand, 222, 400);
    set(Joint::LeftShoulder, 286, 320);
    set(Joint::LeftElbow, 288, 360);
    set(Joint::LeftHand, 290, 400);
    set(Joint::RightHip, 236, 455);
    set(Joint::RightKnee, 234, 475);
    set(Joint::RightFoot, 232, 495);
    set(Joint::LeftHip, 276, 455);
    set(Joint::LeftKnee, 278, 475);
    set(Joint::LeftFoot, 280, 495);
    return a;
}

TEST(Cues, AFaceOfTwoEyesAndAMouthBecomesItsParts) {
    int dots = 0;
    Annotation a = headWith(0, 0, dots);
    const CueReport r = findCues(a);
    EXPECT_EQ(r.marks, 3);
    int eyes = 0, mouths = 0;
    for (const Part& p : a.parts) {
        eyes += p.label == "eye" ? 1 : 0;
        mouths += p.label == "mouth" ? 1 : 0;
    }
    EXPECT_EQ(eyes, 2);
    EXPECT_EQ(mouths, 1);
    EXPECT_TRUE(validate(a));
}

// Polka dots on a head are a pattern, not hundreds of face parts: the document stays valid
// (kMaxParts) and small, and the note says why no face was taken.
TEST(Cues, AHeadFullOfDotsIsAPatternNotAFace) {
    int dots = 0;
    Annotation a = headWith(12, 14, dots);
    ASSERT_GT(dots, kMaxParts) << "more marks than a document holds parts";
    const CueReport r = findCues(a);
    EXPECT_TRUE(a.parts.empty()) << a.parts.size() << " parts";
    EXPECT_NE(r.note.find("a pattern, not a face"), std::string::npos) << r.note;
    EXPECT_TRUE(validate(a)) << validate(a).error().message;
}

}  // namespace
}  // namespace puppet::annotation
