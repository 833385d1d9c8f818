#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Document.hpp>
#include <puppet/annotation/Edit.hpp>
#include <puppet/image/MaskOps.hpp>

#include "Fixtures.hpp"

namespace puppet::annotation {
namespace {

using testing::makeFigure;

const Part* find(const Annotation& a, int id) {
    for (const auto& p : a.parts) {
        if (p.id == id) {
            return &p;
        }
    }
    return nullptr;
}

// The part, or a test failure (an exception gtest reports) when there is none.
const Part& part(const Annotation& a, int id) {
    const Part* p = find(a, id);
    if (!p) {
        throw std::runtime_error("no part " + std::to_string(id));
    }
    return *p;
}

glm::dvec2 joint(const Annotation& a, Joint j) {
    return a.joints[static_cast<std::size_t>(index(j))];
}

TEST(Edit, MoveJointUndoRedo) {
    EditHistory h(makeFigure());
    const glm::dvec2 before = joint(h.current(), Joint::LeftElbow);
    ASSERT_TRUE(h.moveJoint(Joint::LeftElbow, {155.0, 130.0}));
    EXPECT_EQ(joint(h.current(), Joint::LeftElbow), glm::dvec2(155.0, 130.0));
    EXPECT_EQ(h.lastEdit(), "move left_elbow");
    ASSERT_TRUE(h.undo());
    EXPECT_EQ(joint(h.current(), Joint::LeftElbow), before);
    EXPECT_FALSE(h.undo()) << "nothing before the start";
    ASSERT_TRUE(h.redo());
    EXPECT_EQ(joint(h.current(), Joint::LeftElbow), glm::dvec2(155.0, 130.0));
    EXPECT_FALSE(h.redo());
}

TEST(Edit, MoveJointOutsideTheFigureIsRefusedAndChangesNothing) {
    EditHistory h(makeFigure());
    const auto ok = h.moveJoint(Joint::Neck, {190.0, 10.0});
    ASSERT_FALSE(ok);
    EXPECT_NE(ok.error().message.find("outside the figure mask"), std::string::npos)
        << ok.error().message;
    EXPECT_EQ(joint(h.current(), Joint::Neck), glm::dvec2(100.0, 50.0));
    EXPECT_FALSE(h.canUndo());
}

TEST(Edit, AJointDraggedOntoItsParentIsRefused) {
    // A hand on its elbow leaves the forearm no length, so no direction to show (spec 3.5).
    EditHistory h(makeFigure());
    const glm::dvec2 elbow = joint(h.current(), Joint::LeftElbow);
    const auto ok = h.moveJoint(Joint::LeftHand, elbow + glm::dvec2(0.4, 0.0));
    ASSERT_FALSE(ok);
    EXPECT_NE(ok.error().message.find("left_hand: it is on left_elbow"), std::string::npos)
        << ok.error().message;
    EXPECT_FALSE(h.canUndo());
    // One pixel away is a bone.
    EXPECT_TRUE(h.moveJoint(Joint::LeftHand, elbow + glm::dvec2(1.0, 0.0)));
}

TEST(Edit, RootAndHipMoveTogether) {
    EditHistory h(makeFigure());
    ASSERT_TRUE(h.moveJoint(Joint::Hip, {102.0, 175.0}));
    EXPECT_EQ(joint(h.current(), Joint::Root), glm::dvec2(102.0, 175.0));
}

TEST(Edit, NewEditAfterUndoDropsTheRedo) {
    EditHistory h(makeFigure());
    ASSERT_TRUE(h.moveJoint(Joint::LeftHand, {176.0, 146.0}));
    ASSERT_TRUE(h.undo());
    ASSERT_TRUE(h.moveJoint(Joint::RightHand, {24.0, 146.0}));
    EXPECT_FALSE(h.canRedo());
    EXPECT_EQ(joint(h.current(), Joint::LeftHand), glm::dvec2(178.0, 148.0));
}

TEST(Edit, HistoryIsBounded) {
    EditHistory h(makeFigure(), 3);
    for (int i = 0; i < 6; ++i) {
        ASSERT_TRUE(h.moveJoint(Joint::LeftHand, {170.0 + i, 146.0}));
    }
    int undos = 0;
    while (h.canUndo()) {
        ASSERT_TRUE(h.undo());
        ++undos;
    }
    EXPECT_EQ(undos, 3);
}

TEST(Edit, Feet) {
    EditHistory h(makeFigure());
    ASSERT_TRUE(h.flipFoot(Side::Left));
    EXPECT_EQ(h.current().leftFoot.dir, Dir::Right);
    const auto absent = h.flipFoot(Side::Right);
    ASSERT_FALSE(absent);
    EXPECT_NE(absent.error().message.find("not there"), std::string::npos);
    ASSERT_TRUE(h.setFoot(Side::Right, true, Dir::None));
    const auto none = h.flipFoot(Side::Right);
    ASSERT_FALSE(none);
    EXPECT_NE(none.error().message.find("faces no side"), std::string::npos);
    ASSERT_TRUE(h.setFoot(Side::Right, true, Dir::Left));
    ASSERT_TRUE(h.flipFoot(Side::Right));
    EXPECT_EQ(h.current().rightFoot.dir, Dir::Right);
    ASSERT_TRUE(h.undo());
    EXPECT_EQ(h.current().rightFoot.dir, Dir::Left);
}

TEST(Edit, PartAttributes) {
    EditHistory h(makeFigure());
    ASSERT_TRUE(h.togglePartEnclosed(13));
    EXPECT_FALSE(part(h.current(), 13).enclosed);
    ASSERT_TRUE(h.togglePartHideOnBack(13));
    EXPECT_FALSE(part(h.current(), 13).hideOnBack);
    ASSERT_TRUE(h.setPartTranslate(13, Translate::None));
    ASSERT_TRUE(h.setPartDir(13, Dir::Left));
    EXPECT_EQ(part(h.current(), 13).translate, Translate::None);
    EXPECT_EQ(part(h.current(), 13).dir, Dir::Left);
    for (int i = 0; i < 4; ++i) {
        ASSERT_TRUE(h.undo());
    }
    EXPECT_TRUE(part(h.current(), 13).enclosed);
    EXPECT_EQ(part(h.current(), 13).translate, Translate::Discrete);
    const auto missing = h.togglePartEnclosed(77);
    ASSERT_FALSE(missing);
    EXPECT_EQ(missing.error().code, Errc::NotFound);
}

// The fixture with a drawing people could tap on: paper inside, an outline, a freckle.
Annotation drawnFigure() {
    Annotation a = makeFigure();
    a.image = cv::Mat4b(a.mask.size(), cv::Vec4b(245, 245, 245, 255));
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(a.mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    cv::drawContours(a.image, contours, -1, cv::Scalar(30, 30, 30, 255), 3);
    cv::circle(a.image, {100, 35}, 4, cv::Scalar(30, 30, 30, 255), cv::FILLED);
    return a;
}

TEST(Edit, AMarkBecomesAPartAndStopsBeingOne) {
    EditHistory h(drawnFigure());
    const auto none = h.makePartFromMark({60, 240}, "button");
    ASSERT_FALSE(none) << "nothing drawn there";
    const auto id = h.makePartFromMark({101, 36}, "freckle");
    ASSERT_TRUE(id) << id.error().message;
    const Part& p = part(h.current(), *id);
    EXPECT_EQ(p.label, "freckle");
    EXPECT_EQ(p.parentKind, ParentKind::Segment);
    EXPECT_EQ(p.parent, 1) << "the head segment holds it";
    EXPECT_EQ(p.mask(35, 100), 255);
    EXPECT_LT(cv::countNonZero(p.mask), 100);
    const auto again = h.makePartFromMark({100, 35}, "freckle");
    ASSERT_FALSE(again);
    EXPECT_NE(again.error().message.find("already part"), std::string::npos);
    ASSERT_TRUE(h.removePart(*id));
    EXPECT_EQ(find(h.current(), *id), nullptr);
}

TEST(Edit, RemovingTheLastChildOfAGroupRemovesTheGroup) {
    EditHistory h(makeFigure());
    ASSERT_TRUE(h.removePart(11));
    EXPECT_NE(find(h.current(), 10), nullptr) << "the eyes group still holds eye 12";
    ASSERT_TRUE(h.removePart(12));
    EXPECT_EQ(find(h.current(), 10), nullptr);
    EXPECT_TRUE(validate(h.current()));
    ASSERT_TRUE(h.undo());
    ASSERT_TRUE(h.undo());
    EXPECT_EQ(h.current().parts.size(), 4u);
}

TEST(Edit, RemovingAGroupKeepsItsChildren) {
    EditHistory h(makeFigure());
    ASSERT_TRUE(h.removePart(10));
    const Part& eye = part(h.current(), 11);
    EXPECT_EQ(eye.parentKind, ParentKind::Segment);
    EXPECT_EQ(eye.parent, 1);
}

TEST(Edit, SplitTheFigureThenASegment) {
    Annotation a = makeFigure();
    a.segments.clear();
    for (auto& p : a.parts) {
        if (p.parentKind == ParentKind::Segment) {
            p.parentKind = ParentKind::Root;
            p.parent = -1;
        }
    }
    EditHistory h(a);
    const auto lower = h.splitSegment(-1, 82, Dir::Right, Dir::None);
    ASSERT_TRUE(lower) << lower.error().message;
    const Annotation& b = h.current();
    ASSERT_EQ(b.segments.size(), 2u);
    EXPECT_EQ(b.segments[0].dir, Dir::Right);
    EXPECT_EQ(cv::countNonZero(b.segments[0].mask) + cv::countNonZero(b.segments[1].mask),
              cv::countNonZero(b.mask));
    EXPECT_EQ(part(b, 13).parentKind, ParentKind::Segment) << "the mouth follows the head";
    EXPECT_EQ(part(b, 13).parent, b.segments[0].id);
    EXPECT_EQ(part(b, 10).parentKind, ParentKind::Root) << "the mask-less group stays";
    // Split the lower one at the hips, and turn its lower part.
    const auto legs = h.splitSegment(*lower, 190, Dir::None, Dir::Left);
    ASSERT_TRUE(legs) << legs.error().message;
    EXPECT_EQ(h.current().segments.size(), 3u);
    ASSERT_TRUE(h.setSegmentDir(*legs, Dir::Right));
    EXPECT_TRUE(validate(h.current()));
    const auto outside = h.splitSegment(*legs, 100, Dir::None, Dir::None);
    ASSERT_FALSE(outside) << "the legs have no pixel above row 100";
    EXPECT_NE(outside.error().message.find("leaves nothing above"), std::string::npos)
        << outside.error().message;
    const auto again = h.splitSegment(-1, 50, Dir::None, Dir::None);
    ASSERT_FALSE(again);
    ASSERT_TRUE(h.undo());
    ASSERT_TRUE(h.undo());
    ASSERT_TRUE(h.undo());
    EXPECT_TRUE(h.current().segments.empty());
}

}  // namespace
}  // namespace puppet::annotation
