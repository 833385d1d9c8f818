#include "Synthetic.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

namespace puppet::motion::testing {

namespace {

enum class Kind { Root, Plain, Thigh, Shin, UpperArm, ForeArm };

struct Spec {
    std::string name;
    int parent;
    double x, y, z;  // offset, metres, Y-up
    Kind kind;
    int side;  // 0 left, 1 right, -1 none
    bool endSite;
};

std::string sided(std::string pattern, const Names& n, int side) {
    const auto at = pattern.find("{s}");
    if (at != std::string::npos && side >= 0) {
        pattern.replace(at, 3, n.side[static_cast<std::size_t>(side)]);
    }
    return pattern;
}

std::vector<Spec> skeleton(const Names& n) {
    std::vector<Spec> s;
    auto add = [&](std::string name, int parent, double x, double y, double z, Kind k, int side) {
        s.push_back({std::move(name), parent, x, y, z, k, side, false});
        return static_cast<int>(s.size() - 1);
    };
    auto end = [&](int parent, double x, double y, double z) {
        s.push_back({"", parent, x, y, z, Kind::Plain, -1, true});
    };
    const int hips = add(n.hips, -1, 0, 0, 0, Kind::Root, -1);
    // Spine: hips to the chest 0.42 m up.
    int parent = hips;
    const auto count = static_cast<double>(n.spine.size());
    for (std::size_t i = 0; i < n.spine.size(); ++i) {
        const double dy = i == 0 ? 0.08 : 0.34 / (count - 1);
        parent = add(n.spine[i], parent, 0, n.spine.size() == 1 ? 0.42 : dy, 0, Kind::Plain, -1);
    }
    const int chest = parent;
    int neck = chest;
    for (std::size_t i = 0; i < n.neck.size(); ++i) {
        neck = add(n.neck[i], neck, 0, i == 0 ? 0.06 : 0.05, 0, Kind::Plain, -1);
    }
    const int head = add(n.head, neck, 0, 0.07, 0.01, Kind::Plain, -1);
    end(head, 0, 0.16, 0);
    for (int side = 0; side < 2; ++side) {
        const double sx = side == 0 ? 1.0 : -1.0;
        const int clav =
            add(sided(n.clavicle, n, side), chest, 0.03 * sx, 0.04, 0, Kind::Plain, side);
        const int upper =
            add(sided(n.upperArm, n, side), clav, 0.15 * sx, 0, 0, Kind::UpperArm, side);
        const int fore =
            add(sided(n.foreArm, n, side), upper, 0.28 * sx, 0, 0, Kind::ForeArm, side);
        const int hand = add(sided(n.hand, n, side), fore, 0.25 * sx, 0, 0, Kind::Plain, side);
        const int f1 =
            add(sided(n.fingers[0], n, side), hand, 0.08 * sx, 0, 0.01, Kind::Plain, side);
        end(f1, 0.05 * sx, 0, 0);
        const int f2 =
            add(sided(n.fingers[1], n, side), hand, 0.03 * sx, 0, 0.04, Kind::Plain, side);
        end(f2, 0.03 * sx, 0, 0.02);
    }
    for (int side = 0; side < 2; ++side) {
        const double sx = side == 0 ? 1.0 : -1.0;
        int top = hips;
        if (!n.hipOffset[static_cast<std::size_t>(side)].empty()) {
            top =
                add(n.hipOffset[static_cast<std::size_t>(side)], hips, 0, 0, 0, Kind::Plain, side);
        }
        const int thigh = add(sided(n.thigh, n, side), top, 0.09 * sx, -0.07, 0, Kind::Thigh, side);
        const int shin = add(sided(n.shin, n, side), thigh, 0, -0.42, 0, Kind::Shin, side);
        const int foot = add(sided(n.foot, n, side), shin, 0, -0.40, 0, Kind::Plain, side);
        if (n.toe.empty()) {
            end(foot, 0, -0.04, 0.13);
        } else {
            const int toe = add(sided(n.toe, n, side), foot, 0, -0.04, 0.13, Kind::Plain, side);
            end(toe, 0, 0, 0.05);
        }
    }
    return s;
}

void appendNumber(std::string& out, double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, " %.6f", std::abs(v) < 5e-7 ? 0.0 : v);
    out += buf;
}

}  // namespace

std::string syntheticBvh(const Names& names, const Options& o) {
    const auto s = skeleton(names);
    const std::string nl = o.crlf ? "\r\n" : "\n";
    const double u = o.unitsPerMetre;
    auto place = [&](double x, double y, double z, std::string& out) {
        if (o.zUp) {
            appendNumber(out, x * u);
            appendNumber(out, -z * u);
            appendNumber(out, y * u);
        } else {
            appendNumber(out, x * u);
            appendNumber(out, y * u);
            appendNumber(out, z * u);
        }
    };
    const std::string rotations =
        o.zUp ? "Yrotation Xrotation Zrotation" : "Zrotation Xrotation Yrotation";
    std::string out = "HIERARCHY" + nl;
    // Depth-first: nodes are stored parent first, siblings in order; write recursively.
    std::vector<std::vector<int>> kids(s.size());
    for (std::size_t i = 1; i < s.size(); ++i) {
        kids[static_cast<std::size_t>(s[i].parent)].push_back(static_cast<int>(i));
    }
    std::vector<int> order;  // joints in file order, for the motion columns
    auto write = [&](auto&& self, int i, int depth) -> void {
        const Spec& n = s[static_cast<std::size_t>(i)];
        const std::string in(static_cast<std::size_t>(depth), '\t');
        if (n.endSite && !o.endSites) {
            return;
        }
        out +=
            in +
            (n.endSite ? std::string("End Site") : (n.parent < 0 ? "ROOT " : "JOINT ") + n.name) +
            nl;
        out += in + "{" + nl + in + "\tOFFSET";
        place(n.x, n.y, n.z, out);
        out += nl;
        if (!n.endSite) {
            order.push_back(i);
            out +=
                in + "\tCHANNELS " +
                (n.parent < 0 ? "6 Xposition Yposition Zposition " + rotations : "3 " + rotations) +
                nl;
        }
        for (int k : kids[static_cast<std::size_t>(i)]) {
            self(self, k, depth + 1);
        }
        out += in + "}" + nl;
    };
    write(write, 0, 0);
    out +=
        "MOTION" + nl + "Frames: " + std::to_string(o.frames) + nl + "Frame Time: 0.0333333" + nl;
    for (int f = 0; f < o.frames; ++f) {
        const double t = o.frames > 1 ? static_cast<double>(f) / (o.frames - 1) : 0.0;
        const double bend = std::pow(std::sin(std::numbers::pi * 2 * t), 2);
        std::string line;
        for (int i : order) {
            const Spec& n = s[static_cast<std::size_t>(i)];
            double rz = 0;
            double rx = 0;
            double ry = 0;
            switch (n.kind) {
                case Kind::Root: {
                    // Walking 0.3 m along the direction the figure starts facing.
                    const double a = o.startYaw * std::numbers::pi / 180;
                    place(0.3 * t * std::sin(a), 0.95, 0.3 * t * std::cos(a), line);
                    ry = o.yaws.empty() ? o.startYaw + o.yawPerFrame * f
                                        : o.yaws[static_cast<std::size_t>(f)];
                    break;
                }
                case Kind::Thigh:
                    rx = (n.side == 0 ? -25.0 : 25.0) * std::sin(2 * std::numbers::pi * t);
                    break;
                case Kind::Shin:
                    rx = 60 * bend + 5;
                    break;
                case Kind::UpperArm:
                    rz = (n.side == 0 ? -1.0 : 1.0) * (60 + 20 * bend);
                    break;
                case Kind::ForeArm:
                    ry = (n.side == 0 ? -1.0 : 1.0) * (10 + 50 * bend);
                    break;
                case Kind::Plain:
                    break;
            }
            if (o.zUp) {
                appendNumber(line, -rz);
                appendNumber(line, rx);
                appendNumber(line, ry);
            } else {
                appendNumber(line, rz);
                appendNumber(line, rx);
                appendNumber(line, ry);
            }
        }
        out += line.substr(1) + nl;
    }
    return out;
}

std::vector<Names> conventionNames() {
    std::vector<Names> all;
    {
        Names n;
        n.convention = "fair";
        n.spine = {"Spine", "Spine1", "Spine2", "Spine3"};
        n.neck = {"Neck"};
        n.clavicle = "{s}Shoulder";
        n.upperArm = "{s}Arm";
        n.foreArm = "{s}ForeArm";
        n.hand = "{s}Hand";
        n.fingers = {"{s}HandEnd", "{s}HandThumb1"};
        n.thigh = "{s}UpLeg";
        n.shin = "{s}Leg";
        n.foot = "{s}Foot";
        n.toe = "{s}ToeBase";
        all.push_back(n);
        n.convention = "mixamo";
        n.spine = {"Spine", "Spine1", "Spine2"};
        n.fingers = {"{s}HandIndex1", "{s}HandThumb1"};
        all.push_back(n);
        Names m = n;  // Mixamo's own export: every name in the mixamorig namespace
        m.hips = "mixamorig:Hips";
        for (auto* v : {&m.spine, &m.neck}) {
            for (auto& x : *v) {
                x = "mixamorig:" + x;
            }
        }
        for (auto* x : {&m.head, &m.clavicle, &m.upperArm, &m.foreArm, &m.hand, &m.fingers[0],
                        &m.fingers[1], &m.thigh, &m.shin, &m.foot, &m.toe}) {
            *x = "mixamorig:" + *x;
        }
        all.push_back(m);
        n.convention = "rokoko";
        n.fingers = {"{s}InHandIndex", "{s}HandThumb1"};
        all.push_back(n);
        n.spine = {"Spine1", "Spine2", "Spine3", "Spine4"};
        n.fingers = {"{s}Finger2Metacarpal", "{s}Finger1Metacarpal"};
        n.thigh = "{s}Thigh";
        n.shin = "{s}Shin";
        n.toe = "{s}Toe";
        all.push_back(n);
    }
    {
        Names n;
        n.convention = "cmu-motionbuilder";
        n.hipOffset = {"LHipJoint", "RHipJoint"};
        n.spine = {"LowerBack", "Spine", "Spine1"};
        n.neck = {"Neck", "Neck1"};
        n.clavicle = "{s}Shoulder";
        n.upperArm = "{s}Arm";
        n.foreArm = "{s}ForeArm";
        n.hand = "{s}Hand";
        n.fingers = {"{s}FingerBase", "{s}Thumb"};
        n.thigh = "{s}UpLeg";
        n.shin = "{s}Leg";
        n.foot = "{s}Foot";
        n.toe = "{s}ToeBase";
        all.push_back(n);
        n.convention = "cmu-3dsmax";
        n.spine = {"lowerback", "Chest", "Chest2"};
        n.neck = {"lowerneck", "Neck"};
        n.clavicle = "{s}Collar";
        n.upperArm = "{s}Shoulder";
        n.foreArm = "{s}Elbow";
        n.hand = "{s}Wrist";
        n.fingers = {"{s}Fingers", "{s}Thumb"};
        n.thigh = "{s}Hip";
        n.shin = "{s}Knee";
        n.foot = "{s}Ankle";
        n.toe = "{s}Toe";
        all.push_back(n);
        n.convention = "biovision";
        n.hipOffset = {"", ""};
        n.spine = {"Chest"};
        n.neck = {"Neck"};
        n.toe = "";
        all.push_back(n);
        n.upperArm = "{s}UpArm";
        n.foreArm = "{s}LowArm";
        n.hand = "{s}Hand";
        n.thigh = "{s}UpLeg";
        n.shin = "{s}LowLeg";
        n.foot = "{s}Foot";
        all.push_back(n);
    }
    {
        Names n;
        n.convention = "cmu-daz";
        n.side = {"l", "r"};
        n.hips = "hip";
        n.spine = {"abdomen", "chest"};
        n.neck = {"neck"};
        n.head = "head";
        n.clavicle = "{s}Collar";
        n.upperArm = "{s}Shldr";
        n.foreArm = "{s}ForeArm";
        n.hand = "{s}Hand";
        n.fingers = {"{s}Index1", "{s}Thumb1"};
        n.hipOffset = {"lButtock", "rButtock"};
        n.thigh = "{s}Thigh";
        n.shin = "{s}Shin";
        n.foot = "{s}Foot";
        n.toe = "";
        all.push_back(n);
        n.spine = {"abdomenLower", "abdomenUpper", "chestLower", "chestUpper"};
        n.neck = {"neckLower", "neckUpper"};
        n.upperArm = "{s}ShldrBend";
        n.foreArm = "{s}ForearmBend";
        n.hipOffset = {"pelvis", ""};
        n.thigh = "{s}ThighBend";
        n.toe = "{s}Toe";
        all.push_back(n);
    }
    {
        Names n;
        n.convention = "makehuman";
        n.side = {"L", "R"};
        n.hips = "root";
        n.spine = {"spine05", "spine04", "spine03", "spine02", "spine01"};
        n.neck = {"neck01", "neck02", "neck03"};
        n.head = "head";
        n.clavicle = "clavicle.{s}";
        n.upperArm = "upperarm01.{s}";
        n.foreArm = "lowerarm01.{s}";
        n.hand = "wrist.{s}";
        n.fingers = {"finger3-1.{s}", "finger1-1.{s}"};
        n.hipOffset = {"pelvis.L", "pelvis.R"};
        n.thigh = "upperleg01.{s}";
        n.shin = "lowerleg01.{s}";
        n.foot = "foot.{s}";
        n.toe = "toe1-1.{s}";
        all.push_back(n);
        n.hips = "Hips";
        n.spine = {"Spine1", "Spine2", "Spine3"};
        n.neck = {"Neck"};
        n.head = "Head";
        n.clavicle = "Clavicle_{s}";
        n.upperArm = "UpArm_{s}";
        n.foreArm = "LoArm_{s}";
        n.hand = "Hand_{s}";
        n.fingers = {"Index1_{s}", "Thumb1_{s}"};
        n.hipOffset = {"__UpLeg_L", "__UpLeg_R"};
        n.thigh = "UpLeg_{s}";
        n.shin = "LoLeg_{s}";
        n.foot = "Foot_{s}";
        n.toe = "Toe_{s}";
        all.push_back(n);
    }
    {
        Names n;
        n.convention = "cmu-asf";
        n.side = {"l", "r"};
        n.hips = "root";
        n.hipOffset = {"lhipjoint", "rhipjoint"};
        n.spine = {"lowerback", "upperback", "thorax"};
        n.neck = {"lowerneck", "upperneck"};
        n.head = "head";
        n.clavicle = "{s}clavicle";
        n.upperArm = "{s}humerus";
        n.foreArm = "{s}radius";
        n.hand = "{s}wrist";
        n.fingers = {"{s}hand", "{s}thumb"};
        n.thigh = "{s}femur";
        n.shin = "{s}tibia";
        n.foot = "{s}foot";
        n.toe = "{s}toes";
        all.push_back(n);
    }
    {
        Names n;
        n.convention = "3dsmax-biped";
        n.side = {"L", "R"};
        n.hips = "Bip01 Pelvis";
        n.spine = {"Bip01 Spine", "Bip01 Spine1", "Bip01 Spine2"};
        n.neck = {"Bip01 Neck"};
        n.head = "Bip01 Head";
        n.clavicle = "Bip01 {s} Clavicle";
        n.upperArm = "Bip01 {s} UpperArm";
        n.foreArm = "Bip01 {s} Forearm";
        n.hand = "Bip01 {s} Hand";
        n.fingers = {"Bip01 {s} Finger1", "Bip01 {s} Finger0"};
        n.thigh = "Bip01 {s} Thigh";
        n.shin = "Bip01 {s} Calf";
        n.foot = "Bip01 {s} Foot";
        n.toe = "Bip01 {s} Toe0";
        all.push_back(n);
    }
    {
        Names n;
        n.convention = "unreal";
        n.side = {"l", "r"};
        n.hips = "pelvis";
        n.spine = {"spine_01", "spine_02", "spine_03"};
        n.neck = {"neck_01"};
        n.head = "head";
        n.clavicle = "clavicle_{s}";
        n.upperArm = "upperarm_{s}";
        n.foreArm = "lowerarm_{s}";
        n.hand = "hand_{s}";
        n.fingers = {"index_01_{s}", "thumb_01_{s}"};
        n.thigh = "thigh_{s}";
        n.shin = "calf_{s}";
        n.foot = "foot_{s}";
        n.toe = "ball_{s}";
        all.push_back(n);
    }
    return all;
}

std::array<std::string, 18> expectedMapping(const Names& n) {
    std::array<std::string, 18> m;
    m[0] = n.hips;
    m[1] = n.hips;
    m[2] = n.spine.back();
    m[3] = n.expectedNeck.empty() ? n.neck.front() : n.expectedNeck;
    for (int side = 0; side < 2; ++side) {
        // Joint order: right arm 4-6, left arm 7-9, right leg 10-12, left leg 13-15.
        const std::size_t arm = side == 0 ? 7 : 4;
        const std::size_t leg = side == 0 ? 13 : 10;
        m[arm] = sided(n.upperArm, n, side);
        m[arm + 1] = sided(n.foreArm, n, side);
        m[arm + 2] = sided(n.hand, n, side);
        m[leg] = sided(n.thigh, n, side);
        m[leg + 1] = sided(n.shin, n, side);
        m[leg + 2] = sided(n.foot, n, side);
        m[side == 0 ? 17 : 16] = n.toe.empty() ? "" : sided(n.toe, n, side);
    }
    return m;
}

}  // namespace puppet::motion::testing
