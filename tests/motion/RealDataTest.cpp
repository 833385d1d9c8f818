// Every BVH file of the shared test data: it loads with the counts its text declares, maps onto
// the 16 drawing joints, and builds a normalized clip. Skips when the data folder is absent.

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <puppet/motion/Bvh.hpp>
#include <puppet/motion/ClipBuilder.hpp>
#include <puppet/motion/Skeleton.hpp>
#include <puppet/testing/TestData.hpp>

namespace puppet::motion {
namespace {

// "J" and the index, without operator+ on literals (g++ 12 warns falsely there).
std::string jointLabel(std::size_t i) {
    char buf[24];
    std::snprintf(buf, sizeof buf, "J%zu", i);
    return buf;
}

namespace fs = std::filesystem;

std::vector<fs::path> allBvh(const fs::path& root) {
    std::vector<fs::path> out;
    for (const auto& e : fs::recursive_directory_iterator(root)) {
        if (e.is_regular_file() && e.path().extension() == ".bvh") {
            out.push_back(e.path());
        }
    }
    std::sort(out.begin(), out.end());
    return out;
}

std::string readText(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

// Counted from the text independently of the parser: ROOT/JOINT lines and the Frames: line.
struct Declared {
    int joints = 0;
    int endSites = 0;
    long frames = -1;
};
Declared declared(const std::string& text) {
    Declared d;
    std::istringstream in(text);
    std::string line;
    const std::regex joint(R"(^\s*(ROOT|JOINT)\b)");
    const std::regex end(R"(^\s*End\s+Site)");
    const std::regex frames(R"(^\s*Frames:\s*([0-9]+))");
    std::smatch m;
    while (std::getline(in, line)) {
        if (std::regex_search(line, joint)) {
            ++d.joints;
        } else if (std::regex_search(line, end)) {
            ++d.endSites;
        } else if (d.frames < 0 && std::regex_search(line, m, frames)) {
            d.frames = std::stol(m[1]);
        }
    }
    return d;
}

struct Expect {
    const char* convention;
    char up;
    const char* unit;
};
// By file name: what each source is.
const std::map<std::string, Expect>& expectations() {
    static const std::map<std::string, Expect> e = [] {
        std::map<std::string, Expect> m;
        for (const char* f : {"dab", "jumping", "wave_hello", "zombie", "5yr_old_jumping",
                              "5yr_old_walking", "8yr_old_silly_walk", "8yr_old_skipping",
                              "8yr_old_walk", "8yr_old_wave_hello", "cmu_1006_dance_ballet",
                              "cmu_1006_jump_rope", "cmu_1006_wave_hello_3", "cmu_new_walk_sway"}) {
            m[f] = {"fair", 'Z', "in"};
        }
        for (const char* f : {"jumping_jacks", "94_01", "cmu_01_01"}) {
            m[f] = {"cmu-3dsmax", 'Y', "cmu"};
        }
        m["05_20-mb"] = {"cmu-motionbuilder", 'Y', "cmu"};
        m["cmu_new3_cartwheel_clean"] = {"cmu-asf", 'Z', "in"};
        for (const char* f : {"jesse_dance", "jumping_in_place_2", "two_hand_wave", "walking_2"}) {
            m[f] = {"rokoko", 'Y', "cm"};
        }
        for (const char* f : {"tpose", "walk1", "zombieWalk1"}) {
            m[f] = {"makehuman", 'Z', "dm"};
        }
        for (const char* f : {"query_4_1", "walk_speed_variation"}) {
            m[f] = {"cmu-asf", 'Y', "cm"};
        }
        return m;
    }();
    return e;
}

TEST(RealData, EveryBvhLoadsMapsAndBuilds) {
    PUPPET_REQUIRE_DATA(dir, ".");
    const auto files = allBvh(dir);
    ASSERT_GE(files.size(), 28u);
    for (const auto& path : files) {
        SCOPED_TRACE(path.string());
        const std::string text = readText(path);
        const Declared want = declared(text);
        auto bvh = parseBvh(text);
        ASSERT_TRUE(bvh) << bvh.error().message;
        EXPECT_EQ(bvh->jointCount(), want.joints);
        EXPECT_EQ(bvh->endSiteCount(), want.endSites);
        EXPECT_EQ(static_cast<long>(bvh->frameCount), want.frames);
        EXPECT_EQ(bvh->motion.size(), std::size_t{bvh->frameCount} * bvh->channelCount);

        auto map = mapSkeleton(*bvh);
        ASSERT_TRUE(map) << map.error().message;
        EXPECT_TRUE(validate(*bvh, *map));
        for (int j = 0; j < kJointCount; ++j) {
            EXPECT_GE(map->nodes[static_cast<std::size_t>(j)], 0);
        }

        BuildOptions options;
        options.name = path.stem().string();
        auto clip = buildClip(*bvh, options);
        ASSERT_TRUE(clip) << clip.error().message;
        const auto& e = expectations().at(path.stem().string());
        EXPECT_EQ(clip->info.convention, e.convention);
        EXPECT_EQ(clip->info.upAxis, e.up);
        EXPECT_FALSE(clip->info.upNegative);
        EXPECT_EQ(clip->info.unitName, e.unit);
        EXPECT_GE(clip->info.heightMetres, 0.95);
        EXPECT_LE(clip->info.heightMetres, 2.0);
        EXPECT_EQ(clip->info.sourceJoints, want.joints);
        EXPECT_DOUBLE_EQ(clip->frameTime, bvh->frameTime);

        // Normalized frame 0: hips above the origin, standing on y = 0, upright, facing +Z.
        const auto f0 = clip->frame(0);
        const auto p = [&](Joint j) {
            return f0[static_cast<std::size_t>(index(j))];
        };
        EXPECT_NEAR(p(Joint::Hip).x, 0, 1e-4);
        EXPECT_NEAR(p(Joint::Hip).z, 0, 1e-4);
        float lowest = 1e9f;
        for (int k : {index(Joint::LeftFoot), index(Joint::RightFoot), kLeftToe, kRightToe}) {
            lowest = std::min(lowest, f0[static_cast<std::size_t>(k)].y);
        }
        EXPECT_NEAR(lowest, 0, 1e-4);
        EXPECT_GT(p(Joint::Neck).y,
                  p(Joint::Hip).y + 0.15f);  // CMU's conversions have a short trunk
        EXPECT_GT(p(Joint::Hip).y, 0.35f);
        glm::vec3 n = glm::cross(p(Joint::LeftShoulder) - p(Joint::Hip),
                                 p(Joint::RightShoulder) - p(Joint::Hip));
        n.y = 0;
        EXPECT_GT(glm::normalize(n).z, 0.99f);
    }
}

TEST(RealData, PortOfThePredecessorsBvhTest) {
    // AnimatedDrawings tests/test_bvh.py: zombie.bvh has 34 nodes (27 joints and 7 End Sites),
    // 779 frames and a frame time of 0.0333333.
    PUPPET_REQUIRE_DATA(path, "animated-drawings/bvh/fair1/zombie.bvh");
    auto b = loadBvh(path);
    ASSERT_TRUE(b) << b.error().message;
    EXPECT_EQ(b->nodes.size(), 34u);
    EXPECT_EQ(b->jointCount(), 27);
    EXPECT_EQ(b->endSiteCount(), 7);
    EXPECT_EQ(b->frameCount, 779u);
    EXPECT_DOUBLE_EQ(b->frameTime, 0.0333333);
    EXPECT_EQ(b->nodes[0].name, "Hips");
    EXPECT_EQ(b->channelCount, 84u);
    // Frame 0's root position is its first three values, and bones keep their lengths.
    std::vector<glm::dvec3> pos(b->nodes.size());
    std::vector<glm::dmat3> rot(b->nodes.size());
    for (std::uint32_t f : {0u, 400u, 778u}) {
        forwardKinematics(*b, f, pos, rot);
        if (f == 0) {
            EXPECT_NEAR(pos[0].x, 0.1081, 1e-9);
            EXPECT_NEAR(pos[0].y, -113.8641, 1e-9);
            EXPECT_NEAR(pos[0].z, 24.4236, 1e-9);
        }
        for (std::size_t i = 1; i < b->nodes.size(); ++i) {
            EXPECT_NEAR(glm::distance(pos[i], pos[static_cast<std::size_t>(b->nodes[i].parent)]),
                        glm::length(b->nodes[i].offset), 1e-9);
        }
    }
}

TEST(RealData, TurnsMatchWhatTheDataReadmeSays) {
    PUPPET_REQUIRE_DATA(dir, "motion");
    auto turn = [&](const char* relative) {
        auto b = loadBvh(dir / relative);
        EXPECT_TRUE(b) << relative;
        auto c = buildClip(*b);
        EXPECT_TRUE(c) << relative;
        return c ? c->info : ClipInfo{};
    };
    // "94_01 turns about 700 degrees"
    EXPECT_NEAR(std::abs(turn("cmu/94_01.bvh").turnDegrees), 700, 40);
    // "01_01 turns 180 and back"
    const ClipInfo back = turn("cmu/cmu_01_01.bvh");
    EXPECT_LT(std::abs(back.turnDegrees), 40);
    EXPECT_NEAR(std::abs(back.maxTurnDegrees), 180, 30);
    // "walking clips include turning around (about 350 degrees)"
    EXPECT_NEAR(std::abs(turn("fair-kids/5yr_old_walking.bvh").turnDegrees), 350, 30);
    EXPECT_NEAR(std::abs(turn("fair-kids/8yr_old_walk.bvh").turnDegrees), 350, 30);
    // Waving in place barely turns.
    EXPECT_LT(std::abs(turn("fair-kids/8yr_old_wave_hello.bvh").turnDegrees), 20);
}

TEST(RealData, TopologyAgreesWithNamesOnEveryClipWithMotion) {
    PUPPET_REQUIRE_DATA(dir, ".");
    for (const auto& path : allBvh(dir)) {
        SCOPED_TRACE(path.string());
        auto b = loadBvh(path);
        ASSERT_TRUE(b);
        if (b->frameCount < 2) {
            continue;  // a single still pose cannot tell twist joints from straight elbows
        }
        auto named = mapByName(*b);
        ASSERT_TRUE(named);
        Bvh anon = *b;
        for (std::size_t i = 0; i < anon.nodes.size(); ++i) {
            anon.nodes[i].name = jointLabel(i);
        }
        auto topo = mapByTopology(anon, samplePoses(anon));
        ASSERT_TRUE(topo) << topo.error().message;
        for (int j = 0; j < kJointCount; ++j) {
            EXPECT_EQ(
                b->nodes[static_cast<std::size_t>(topo->nodes[static_cast<std::size_t>(j)])].name,
                b->nodes[static_cast<std::size_t>(named->nodes[static_cast<std::size_t>(j)])].name)
                << kJointNames[static_cast<std::size_t>(j)];
        }
    }
}

TEST(RealData, DamagedCopiesOfARealFileAreRefused) {
    PUPPET_REQUIRE_DATA(path, "animated-drawings/bvh/fair1/dab.bvh");
    const std::string text = readText(path);
    const std::regex withLine("^line [0-9]+: ");
    auto refused = [&](const std::string& bad) {
        auto r = parseBvh(bad);
        ASSERT_FALSE(r);
        EXPECT_TRUE(std::regex_search(r.error().message, withLine)) << r.error().message;
    };
    for (std::size_t n : {0ul, 10ul, 500ul, 4000ul, 20000ul, text.size() / 2, text.size() - 100}) {
        refused(text.substr(0, n));
    }
    refused(std::regex_replace(text, std::regex("Frames:.*"), "Frames: 99999999999"));
    refused(std::regex_replace(text, std::regex("CHANNELS 3"), "CHANNELS 9"));
    refused(std::regex_replace(text, std::regex("OFFSET[^\n]*"), "OFFSET nan 1 2",
                               std::regex_constants::format_first_only));
    refused(std::regex_replace(text, std::regex("Frames: 339"), "Frames: 340"));
    refused(std::regex_replace(text, std::regex("Frames: 339"), "Frames: 338"));
}

}  // namespace
}  // namespace puppet::motion
