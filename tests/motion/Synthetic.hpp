#pragma once

// Synthetic humanoid BVH files for tests: one geometry (a 1.6 m figure in T-pose, Y-up, facing
// +Z, left at +X), written with any convention's joint names, in any unit and with Y or Z up,
// with a few frames in which knees and elbows bend (so the topology mapper has motion to read).

#include <array>
#include <string>
#include <vector>

namespace puppet::motion::testing {

// Joint names; "{s}" is replaced by side[0] (left) or side[1] (right).
struct Names {
    std::string convention;  // what mapByName should report
    std::array<std::string, 2> side = {"Left", "Right"};
    std::string hips = "Hips";
    std::vector<std::string> spine;  // hips -> chest; the last one is the torso
    std::vector<std::string> neck;   // chest -> head; the first one is the neck
    std::string head = "Head";
    std::string clavicle;
    std::string upperArm;
    std::string foreArm;
    std::string hand;
    std::array<std::string, 2> fingers;    // two finger joints under the hand
    std::array<std::string, 2> hipOffset;  // left, right helper joint at the hips ("" for none)
    std::string thigh;
    std::string shin;
    std::string foot;
    std::string toe;           // "" for no toe joint
    std::string expectedNeck;  // "" : neck.front()
};

struct Options {
    double unitsPerMetre = 100;  // 100: centimetres
    bool zUp = false;
    int frames = 12;
    double yawPerFrame = 0;    // degrees, about the up axis
    double startYaw = 0;       // degrees
    std::vector<double> yaws;  // per frame, instead of startYaw + yawPerFrame * frame
    bool crlf = false;
    bool endSites = true;
};

std::string syntheticBvh(const Names& names, const Options& options = {});

// Name sets of the conventions mapByName knows.
std::vector<Names> conventionNames();

// The expected source name of each clip point (16 joints, right toe, left toe; "" for none).
std::array<std::string, 18> expectedMapping(const Names& names);

}  // namespace puppet::motion::testing
