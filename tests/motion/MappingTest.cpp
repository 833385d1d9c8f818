#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include <puppet/motion/Skeleton.hpp>

#include "Synthetic.hpp"

namespace puppet::motion {
namespace {

// "J" and the index, without operator+ on literals (g++ 12 warns falsely there).
std::string jointLabel(std::size_t i) {
    char buf[24];
    std::snprintf(buf, sizeof buf, "J%zu", i);
    return buf;
}

using testing::conventionNames;
using testing::expectedMapping;
using testing::Names;
using testing::syntheticBvh;

Bvh parse(const std::string& text) {
    auto b = parseBvh(text);
    EXPECT_TRUE(b) << (b ? "" : b.error().message);
    return b ? *b : Bvh{};
}

std::string nameOf(const Bvh& b, int node) {
    return node < 0 ? "" : b.nodes[static_cast<std::size_t>(node)].name;
}

// Every joint renamed J<index>, so only the shape is left.
Bvh anonymous(Bvh b) {
    for (std::size_t i = 0; i < b.nodes.size(); ++i) {
        b.nodes[i].name = jointLabel(i);
    }
    return b;
}

TEST(Mapping, EachConventionByName) {
    for (const Names& n : conventionNames()) {
        SCOPED_TRACE(n.convention + " " + n.upperArm);
        const Bvh b = parse(syntheticBvh(n));
        auto m = mapByName(b);
        ASSERT_TRUE(m) << m.error().message;
        EXPECT_EQ(m->convention, n.convention);
        const auto want = expectedMapping(n);
        for (int p = 0; p < kClipPoints; ++p) {
            EXPECT_EQ(nameOf(b, m->nodes[static_cast<std::size_t>(p)]),
                      want[static_cast<std::size_t>(p)])
                << clipPointName(p);
        }
        EXPECT_TRUE(validate(b, *m));
    }
}

TEST(Mapping, EachConventionByTopologyOnceTheNamesAreGone) {
    for (const Names& n : conventionNames()) {
        SCOPED_TRACE(n.convention + " " + n.upperArm);
        const Bvh named = parse(syntheticBvh(n));
        const Bvh b = anonymous(named);
        EXPECT_FALSE(mapByName(b));
        auto m = mapByTopology(b, samplePoses(b));
        ASSERT_TRUE(m) << m.error().message;
        EXPECT_EQ(m->convention, "topology");
        const auto want = expectedMapping(n);
        for (int p = 0; p < kClipPoints; ++p) {
            EXPECT_EQ(nameOf(named, m->nodes[static_cast<std::size_t>(p)]),
                      want[static_cast<std::size_t>(p)])
                << clipPointName(p);
        }
    }
}

TEST(Mapping, TopologyTellsSidesByGeometryWhateverTheNames) {
    // Swap every Left and Right in the names: the shape still says which side is which.
    Names n = conventionNames().front();
    n.side = {"Right", "Left"};
    const Bvh b = parse(syntheticBvh(n));
    auto m = mapByTopology(b, samplePoses(b));
    ASSERT_TRUE(m) << m.error().message;
    EXPECT_EQ(nameOf(b, m->nodes[static_cast<std::size_t>(index(Joint::LeftHand))]), "RightHand");
    EXPECT_EQ(nameOf(b, m->nodes[static_cast<std::size_t>(index(Joint::RightFoot))]), "LeftFoot");
    // Facing another way (turned 130 degrees, Z-up, inches) changes nothing.
    testing::Options o;
    o.startYaw = 130;
    o.zUp = true;
    o.unitsPerMetre = 1 / 0.0254;
    const Bvh turned = anonymous(parse(syntheticBvh(conventionNames().front(), o)));
    const Bvh straight = anonymous(parse(syntheticBvh(conventionNames().front())));
    EXPECT_EQ(mapByTopology(turned, samplePoses(turned))->nodes,
              mapByTopology(straight, samplePoses(straight))->nodes);
}

TEST(Mapping, MapSkeletonFallsBackToTopology) {
    const Bvh b = anonymous(parse(syntheticBvh(conventionNames().front())));
    auto m = mapSkeleton(b);
    ASSERT_TRUE(m) << m.error().message;
    EXPECT_EQ(m->convention, "topology");
}

TEST(Mapping, ANonHumanoidIsRefusedWithTheReason) {
    // A snake: one long chain.
    std::string snake =
        "HIERARCHY\nROOT s0\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation "
        "Xrotation Yrotation\n";
    for (int i = 1; i < 10; ++i) {
        snake += "JOINT s" + std::to_string(i) +
                 "\n{\nOFFSET 0 0 10\nCHANNELS 3 Zrotation Xrotation Yrotation\n";
    }
    for (int i = 1; i < 10; ++i) {
        snake += "}\n";
    }
    snake += "}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0 0 0 0";
    for (int i = 0; i < 27; ++i) {
        snake += " 0";
    }
    snake += "\n";
    const Bvh b = parse(snake);
    auto m = mapSkeleton(b);
    ASSERT_FALSE(m);
    EXPECT_EQ(m.error().code, Errc::NotFound);
    EXPECT_NE(m.error().message.find("cannot map the skeleton onto the 16 drawing joints"),
              std::string::npos)
        << m.error().message;
    EXPECT_NE(m.error().message.find("no head, two arms and two legs"), std::string::npos)
        << m.error().message;
    EXPECT_NE(m.error().message.find("mapping file"), std::string::npos) << m.error().message;
}

TEST(Mapping, AQuadrupedIsRefused) {
    // Four legs, a neck with a head and a tail on one spine: not a head and two arms on a chest.
    const std::string leg =
        "{\nOFFSET 0 -30 0\nCHANNELS 3 Zrotation Xrotation Yrotation\nJOINT {n}1\n{\nOFFSET 0 -30 "
        "0\n"
        "CHANNELS 3 Zrotation Xrotation Yrotation\nEnd Site\n{\nOFFSET 0 -5 5\n}\n}\n}\n";
    auto legNamed = [&](const std::string& n) {
        std::string s = leg;
        s.replace(s.find("{n}"), 3, n);
        return "JOINT " + n + "\n" + s;
    };
    std::string pig =
        "HIERARCHY\nROOT pelvis\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition "
        "Zrotation Xrotation Yrotation\n" +
        legNamed("a") + legNamed("b") +
        "JOINT tail\n{\nOFFSET 0 0 -30\nCHANNELS 3 Zrotation Xrotation Yrotation\nEnd "
        "Site\n{\nOFFSET 0 0 -30\n}\n}\n" +
        "JOINT back\n{\nOFFSET 0 0 60\nCHANNELS 3 Zrotation Xrotation Yrotation\n" + legNamed("c") +
        legNamed("d") +
        "JOINT neck\n{\nOFFSET 0 10 20\nCHANNELS 3 Zrotation Xrotation Yrotation\nEnd "
        "Site\n{\nOFFSET 0 10 20\n}\n}\n}\n}\n";
    int joints = 0;
    for (std::size_t at = pig.find("CHANNELS 3"); at != std::string::npos;
         at = pig.find("CHANNELS 3", at + 1)) {
        ++joints;
    }
    pig += "MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0 0 0 0";
    for (int i = 0; i < joints * 3; ++i) {
        pig += " 0";
    }
    pig += "\n";
    const Bvh b = parse(pig);
    EXPECT_FALSE(mapSkeleton(b));
}

TEST(Mapping, MappingFileParses) {
    auto f = parseMappingFile(
        "# comment\nversion: 1\nleft_hand: LeftWrist  # the wrist\n"
        "right_toe: none\nup: -z\nunit_scale: 0.0254\nneck: \"Neck 1\"\n\n");
    ASSERT_TRUE(f) << f.error().message;
    EXPECT_EQ(f->names[static_cast<std::size_t>(index(Joint::LeftHand))], "LeftWrist");
    EXPECT_EQ(f->names[kRightToe], "none");
    EXPECT_EQ(f->names[static_cast<std::size_t>(index(Joint::Neck))], "Neck 1");
    EXPECT_EQ(f->upAxis, 'Z');
    EXPECT_TRUE(f->upNegative);
    EXPECT_DOUBLE_EQ(f->unitScale, 0.0254);
    EXPECT_TRUE(f->names[static_cast<std::size_t>(index(Joint::Torso))].empty());
}

TEST(Mapping, MappingFileErrorsNameTheLine) {
    auto expectError = [](const std::string& text, const std::string& message) {
        auto f = parseMappingFile(text);
        ASSERT_FALSE(f) << text;
        EXPECT_EQ(f.error().code, Errc::ParseError);
        EXPECT_EQ(f.error().message, message);
    };
    expectError("torso: Chest\nelbow: LeftForeArm\n",
                "line 2: unknown key 'elbow' (expected a drawing joint name, right_toe, left_toe, "
                "up, unit_scale or "
                "version)");
    expectError("\n\ntorso Chest\n", "line 3: expected 'key: value', got 'torso Chest'");
    expectError("up: w\n", "line 1: up must be x, y or z (optionally signed), got 'w'");
    expectError("unit_scale: -1\n",
                "line 1: unit_scale must be a positive number of metres per unit, got '-1'");
    expectError("unit_scale: nan\n",
                "line 1: unit_scale must be a positive number of metres per unit, got 'nan'");
    expectError("version: 2\n", "line 1: mapping file version 2 is not supported (1)");
    expectError("neck:\n", "line 1: no BVH joint name for neck");
}

TEST(Mapping, MappingFileOverridesAndChecks) {
    const Names n = conventionNames().front();  // fair
    const Bvh b = parse(syntheticBvh(n));
    // One joint overridden, the others found by name.
    auto f = parseMappingFile("torso: Spine2\nleft_toe: none\n");
    ASSERT_TRUE(f);
    auto m = mapSkeleton(b, &*f);
    ASSERT_TRUE(m) << m.error().message;
    EXPECT_EQ(m->convention, "mapping-file");
    EXPECT_EQ(nameOf(b, m->nodes[static_cast<std::size_t>(index(Joint::Torso))]), "Spine2");
    EXPECT_EQ(m->nodes[kLeftToe], -1);
    EXPECT_EQ(nameOf(b, m->nodes[static_cast<std::size_t>(index(Joint::LeftElbow))]),
              "LeftForeArm");
    // "root" alone sets "hip" too.
    f = parseMappingFile("root: Spine\n");
    m = mapSkeleton(b, &*f);
    ASSERT_TRUE(m) << m.error().message;
    EXPECT_EQ(m->nodes[0], m->nodes[1]);
    // A name the BVH does not have.
    f = parseMappingFile("left_hand: LeftPaw\n");
    m = mapSkeleton(b, &*f);
    ASSERT_FALSE(m);
    EXPECT_EQ(m.error().message,
              "the mapping file names LeftPaw for left_hand but the BVH has no joint of that name");
    // One joint for two drawing joints.
    f = parseMappingFile("left_hand: RightHand\n");
    m = mapSkeleton(b, &*f);
    ASSERT_FALSE(m);
    EXPECT_EQ(
        m.error().message,
        "the mapping file gives an unusable mapping: right_hand and left_hand are both RightHand");
    // A hand that does not hang below its elbow.
    f = parseMappingFile("left_hand: LeftShoulder\n");
    m = mapSkeleton(b, &*f);
    ASSERT_FALSE(m);
    EXPECT_EQ(m.error().message,
              "the mapping file gives an unusable mapping: left_hand (LeftShoulder) does not "
              "hang below left_elbow (LeftForeArm)");
    // A complete file maps a skeleton that neither names nor shape could.
    const Bvh anon = anonymous(b);
    std::string full;
    const auto want = expectedMapping(n);
    for (int p = 0; p < kClipPoints; ++p) {
        const int node = b.find(want[static_cast<std::size_t>(p)]);
        full += std::string(clipPointName(p)) + ": " +
                (node < 0 ? std::string("none") : jointLabel(static_cast<std::size_t>(node))) +
                "\n";
    }
    f = parseMappingFile(full);
    ASSERT_TRUE(f) << f.error().message;
    m = mapSkeleton(anon, &*f);
    ASSERT_TRUE(m) << m.error().message;
    for (int p = 0; p < kClipPoints; ++p) {
        EXPECT_EQ(nameOf(b, m->nodes[static_cast<std::size_t>(p)]),
                  want[static_cast<std::size_t>(p)]);
    }
}

// A headless skeleton: the chest k carries the head as an End Site beside the two arms, and no
// joint is named after any convention.
std::string headlessChestBvh() {
    std::string t =
        "HIERARCHY\nROOT p\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition "
        "Zposition Zrotation Xrotation Yrotation\n";
    int channels = 6;
    const auto joint = [&](const std::string& name, const std::string& offset) {
        t += "JOINT " + name + "\n{\nOFFSET " + offset +
             "\nCHANNELS 3 Zrotation Xrotation "
             "Yrotation\n";
        channels += 3;
    };
    const auto endSite = [&](const std::string& offset) {
        t += "End Site\n{\nOFFSET " + offset + "\n}\n";
    };
    const auto chain = [&](const char* a, const char* b, const char* c, const std::string& o1,
                           const std::string& o2, const std::string& end) {
        joint(a, o1);
        joint(b, o2);
        joint(c, o2);
        endSite(end);
        t += "}\n}\n}\n";
    };
    chain("al", "bl", "cl", "10 -5 0", "0 -40 0", "0 -5 5");
    chain("ar", "br", "cr", "-10 -5 0", "0 -40 0", "0 -5 5");
    joint("s", "0 20 0");
    joint("k", "0 20 0");
    endSite("0 25 0");
    chain("ul", "fl", "hl", "10 0 0", "25 0 0", "8 0 0");
    chain("ur", "fr", "hr", "-10 0 0", "-25 0 0", "-8 0 0");
    t += "}\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.0333333\n";
    for (int i = 0; i < channels; ++i) {
        t += i == 0 ? "0" : " 0";
    }
    return t + "\n";
}

TEST(Mapping, AChestThatIsALimbEndIsNoTorsoAndAMappingFileMapsIt) {
    // The chest counted as a limb end (its End Site) above the hands: the head's chain from the
    // torso was the torso alone, and its second joint was read past the end.
    const Bvh b = parse(headlessChestBvh());
    ASSERT_EQ(b.jointCount(), 15);
    auto t = mapByTopology(b, samplePoses(b));
    if (t) {  // if shape finds a map at all, its neck lies between the torso and a head
        const int torso = t->nodes[static_cast<std::size_t>(index(Joint::Torso))];
        const int neck = t->nodes[static_cast<std::size_t>(index(Joint::Neck))];
        EXPECT_NE(neck, torso);
        EXPECT_TRUE(validate(b, *t)) << validate(b, *t).error().message;
    } else {
        EXPECT_EQ(t.error().code, Errc::NotFound) << t.error().message;
    }
    // The documented remedy: a mapping file. "root" alone sets "hip" too, also when nothing
    // else can be found automatically.
    auto f = parseMappingFile(
        "root: p\ntorso: s\nneck: k\nright_shoulder: ur\nright_elbow: fr\nright_hand: hr\n"
        "left_shoulder: ul\nleft_elbow: fl\nleft_hand: hl\nright_hip: ar\nright_knee: br\n"
        "right_foot: cr\nleft_hip: al\nleft_knee: bl\nleft_foot: cl\n");
    ASSERT_TRUE(f) << f.error().message;
    auto m = mapSkeleton(b, &*f);
    ASSERT_TRUE(m) << m.error().message;
    EXPECT_EQ(m->convention, "mapping-file");
    EXPECT_EQ(nameOf(b, m->nodes[static_cast<std::size_t>(index(Joint::Hip))]), "p");
    EXPECT_EQ(nameOf(b, m->nodes[static_cast<std::size_t>(index(Joint::Neck))]), "k");
}

TEST(Mapping, ValidateRefusesBrokenMaps) {
    const Bvh b = parse(syntheticBvh(conventionNames().front()));
    auto m = mapByName(b);
    ASSERT_TRUE(m);
    SkeletonMap bad = *m;
    bad.nodes[1] = bad.nodes[2];
    EXPECT_FALSE(validate(b, bad));
    bad = *m;
    bad.nodes[static_cast<std::size_t>(index(Joint::LeftHand))] =
        bad.nodes[static_cast<std::size_t>(index(Joint::RightHand))];
    EXPECT_FALSE(validate(b, bad));
    bad = *m;
    bad.nodes[static_cast<std::size_t>(index(Joint::LeftFoot))] = -1;
    EXPECT_FALSE(validate(b, bad));
    bad = *m;
    bad.nodes[static_cast<std::size_t>(index(Joint::Neck))] = static_cast<int>(b.nodes.size());
    EXPECT_FALSE(validate(b, bad));
}

}  // namespace
}  // namespace puppet::motion
