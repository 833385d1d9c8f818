#include <puppet/base/Joints.hpp>

#include <gtest/gtest.h>

namespace puppet {
namespace {

TEST(Joints, NamesRoundTrip) {
    for (int i = 0; i < kJointCount; ++i) {
        const auto j = static_cast<Joint>(i);
        EXPECT_EQ(jointFromName(name(j)), j);
    }
    EXPECT_FALSE(jointFromName("tail"));
}

TEST(Joints, ParentsFormATreeRootedAtRoot) {
    EXPECT_FALSE(parent(Joint::Root));
    for (int i = 1; i < kJointCount; ++i) {
        const auto p = parent(static_cast<Joint>(i));
        ASSERT_TRUE(p);
        EXPECT_LT(index(*p), i) << "parents come before children";
    }
    EXPECT_EQ(parent(Joint::LeftHand), Joint::LeftElbow);
    EXPECT_EQ(parent(Joint::RightKnee), Joint::RightHip);
    EXPECT_EQ(parent(Joint::LeftShoulder), Joint::Torso);
}

TEST(Joints, DirectionsMirror) {
    EXPECT_EQ(opposite(Dir::Left), Dir::Right);
    EXPECT_EQ(opposite(Dir::Right), Dir::Left);
    EXPECT_EQ(opposite(Dir::None), Dir::None);
    EXPECT_EQ(dirFromName("right"), Dir::Right);
    EXPECT_FALSE(dirFromName("up"));
}

}  // namespace
}  // namespace puppet
