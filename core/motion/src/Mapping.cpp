#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <glm/mat3x3.hpp>

#include <puppet/base/BinaryIO.hpp>
#include <puppet/base/Text.hpp>
#include <puppet/motion/Skeleton.hpp>

namespace puppet::motion {

namespace {

constexpr std::array<std::string_view, 2> kToeNames = {"right_toe", "left_toe"};

// Slots of a naming convention: what each clip point is called, "|" between alternatives
// (first present wins), "{s}" for the side word.
enum Slot { kHips, kTorso, kNeck, kShoulder, kElbow, kHand, kUpLeg, kKnee, kFoot, kToe, kSlots };

struct Convention {
    std::string_view name;
    std::array<std::string_view, 2> side;       // left, right (matched case-insensitively)
    std::array<std::string_view, 3> signature;  // each present (left side), empty = unused
    std::array<std::string_view, kSlots> slots;
};

constexpr std::array<std::string_view, kSlots> kMixamoSlots = {"Hips",       "Spine2|Spine1|Spine",
                                                               "Neck",       "{s}Arm",
                                                               "{s}ForeArm", "{s}Hand",
                                                               "{s}UpLeg",   "{s}Leg",
                                                               "{s}Foot",    "{s}ToeBase"};

constexpr std::array<Convention, 13> kConventions = {{
    // The predecessor's skeleton (AnimatedDrawings fair1, also the fair-kids clips).
    {"fair",
     {"Left", "Right"},
     {"Spine3", "{s}HandEnd", ""},
     {"Hips", "Spine3", "Neck", "{s}Arm", "{s}ForeArm", "{s}Hand", "{s}UpLeg", "{s}Leg", "{s}Foot",
      "{s}ToeBase"}},
    // Rokoko Studio's Newton skeleton.
    {"rokoko",
     {"Left", "Right"},
     {"{s}Thigh", "{s}Shin", ""},
     {"Hips", "Spine4|Spine3|Spine2|Spine1", "Neck", "{s}Arm", "{s}ForeArm", "{s}Hand", "{s}Thigh",
      "{s}Shin", "{s}Foot", "{s}Toe"}},
    // Rokoko's Mixamo-compatible export (in-hand metacarpal joints).
    {"rokoko", {"Left", "Right"}, {"{s}InHandIndex", "{s}UpLeg", ""}, kMixamoSlots},
    // CMU conversions (cgspeed): MotionBuilder-friendly.
    {"cmu-motionbuilder",
     {"Left", "Right"},
     {"LHipJoint", "LowerBack", "{s}UpLeg"},
     {"Hips", "Spine1|Spine", "Neck", "{s}Arm", "{s}ForeArm", "{s}Hand", "{s}UpLeg", "{s}Leg",
      "{s}Foot", "{s}ToeBase"}},
    // CMU conversions: 3ds Max-friendly (Biovision-style names; Shoulder is the upper arm).
    {"cmu-3dsmax",
     {"Left", "Right"},
     {"LHipJoint", "{s}Collar", ""},
     {"Hips", "Chest2|Chest", "LowerNeck|Neck", "{s}Shoulder", "{s}Elbow", "{s}Wrist", "{s}Hip",
      "{s}Knee", "{s}Ankle", "{s}Toe"}},
    // CMU conversions: Daz-friendly, and Daz Genesis.
    {"cmu-daz",
     {"l", "r"},
     {"{s}Shldr|{s}ShldrBend", "{s}Thigh|{s}ThighBend", "{s}Shin"},
     {"hip", "chestUpper|chest", "neckLower|neck", "{s}ShldrBend|{s}Shldr",
      "{s}ForearmBend|{s}ForeArm", "{s}Hand", "{s}ThighBend|{s}Thigh", "{s}Shin", "{s}Foot",
      "{s}Toe"}},
    {"mixamo", {"Left", "Right"}, {"{s}UpLeg", "{s}ForeArm", ""}, kMixamoSlots},
    // MakeHuman's default skeleton.
    {"makehuman",
     {"L", "R"},
     {"upperarm01.{s}", "upperleg01.{s}", ""},
     {"root", "spine01", "neck01", "upperarm01.{s}", "lowerarm01.{s}", "wrist.{s}",
      "upperleg01.{s}", "lowerleg01.{s}", "foot.{s}", "toe1-1.{s}"}},
    // MakeHuman's game / MHX skeleton (Hips a sibling of the spine).
    {"makehuman",
     {"L", "R"},
     {"UpArm_{s}", "LoLeg_{s}", ""},
     {"Hips", "Spine3|Spine2|Spine1", "Neck", "UpArm_{s}", "LoArm_{s}", "Hand_{s}", "UpLeg_{s}",
      "LoLeg_{s}", "Foot_{s}", "Toe_{s}"}},
    // Biovision's own examples, both namings.
    {"biovision",
     {"Left", "Right"},
     {"{s}Collar|{s}UpArm", "", ""},
     {"Hips", "Chest2|Chest", "Neck", "{s}Shoulder|{s}UpArm", "{s}Elbow|{s}LowArm",
      "{s}Wrist|{s}Hand", "{s}Hip|{s}UpLeg", "{s}Knee|{s}LowLeg", "{s}Ankle|{s}Foot",
      "{s}Toe|{s}Toes"}},
    // CMU's ASF/AMC bone names.
    {"cmu-asf",
     {"l", "r"},
     {"{s}humerus", "{s}femur", ""},
     {"pelvis|root", "thorax|upperback", "lowerneck|neck|upperneck|head", "{s}humerus", "{s}radius",
      "{s}wrist|{s}hand", "{s}femur", "{s}tibia", "{s}foot", "{s}toes"}},
    // 3ds Max Character Studio Biped.
    {"3dsmax-biped",
     {"L", "R"},
     {"Bip01 {s} UpperArm|Bip001 {s} UpperArm", "", ""},
     {"Bip01 Pelvis|Bip001 Pelvis",
      "Bip01 Spine3|Bip01 Spine2|Bip01 Spine1|Bip001 Spine3|Bip001 Spine2|Bip001 Spine1",
      "Bip01 Neck|Bip001 Neck", "Bip01 {s} UpperArm|Bip001 {s} UpperArm",
      "Bip01 {s} Forearm|Bip001 {s} Forearm", "Bip01 {s} Hand|Bip001 {s} Hand",
      "Bip01 {s} Thigh|Bip001 {s} Thigh", "Bip01 {s} Calf|Bip001 {s} Calf",
      "Bip01 {s} Foot|Bip001 {s} Foot", "Bip01 {s} Toe0|Bip001 {s} Toe0"}},
    // Unreal Engine's mannequin.
    {"unreal",
     {"l", "r"},
     {"upperarm_{s}", "thigh_{s}", ""},
     {"pelvis", "spine_05|spine_03|spine_02|spine_01", "neck_01", "upperarm_{s}", "lowerarm_{s}",
      "hand_{s}", "thigh_{s}", "calf_{s}", "foot_{s}", "ball_{s}"}},
}};

constexpr std::array<std::string_view, 12> kConventionNames = {
    "fair",      "rokoko",    "cmu-motionbuilder", "cmu-3dsmax",   "cmu-daz", "mixamo",
    "makehuman", "biovision", "cmu-asf",           "3dsmax-biped", "unreal",  "topology"};

char lowerChar(char c) {
    return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c;
}

std::string lowered(std::string_view s) {
    std::string out(s);
    std::transform(out.begin(), out.end(), out.begin(), lowerChar);
    return out;
}

// The part after a namespace ("mixamorig:LeftArm" -> "LeftArm").
std::string_view stripNamespace(std::string_view s) {
    const auto colon = s.rfind(':');
    return colon == std::string_view::npos ? s : s.substr(colon + 1);
}

// Lower case without separators: "upperarm01.L" -> "upperarm01l", "Bip01 L Hand" -> "bip01lhand".
std::string normalized(std::string_view s) {
    std::string out;
    for (char c : stripNamespace(s)) {
        if (c != ' ' && c != '_' && c != '-' && c != '.') {
            out += lowerChar(c);
        }
    }
    return out;
}

// Joint lookup by exact, case-insensitive, then separator-insensitive name.
class NameIndex {
public:
    explicit NameIndex(const Bvh& bvh) {
        for (std::size_t i = 0; i < bvh.nodes.size(); ++i) {
            if (bvh.nodes[i].endSite) {
                continue;
            }
            const std::string_view n = stripNamespace(bvh.nodes[i].name);
            entries_.push_back({static_cast<int>(i), std::string(n), lowered(n), normalized(n)});
        }
    }

    int find(std::string_view wanted) const {
        for (const auto& e : entries_) {
            if (e.exact == wanted) {
                return e.node;
            }
        }
        const std::string low = lowered(wanted);
        for (const auto& e : entries_) {
            if (e.lower == low) {
                return e.node;
            }
        }
        const std::string norm = normalized(wanted);
        int found = -1;
        for (const auto& e : entries_) {
            // Helper joints ("__UpLeg_L" beside "UpLeg_L") lose to the plain name.
            if (e.norm == norm && (found < 0 || e.exact.front() != '_')) {
                found = e.node;
                if (e.exact.front() != '_') {
                    break;
                }
            }
        }
        return found;
    }

    // First present of "a|b|c" with "{s}" replaced by the side word.
    int findAny(std::string_view alternatives, std::string_view side) const {
        while (!alternatives.empty()) {
            const auto bar = alternatives.find('|');
            std::string name(alternatives.substr(0, bar));
            if (const auto at = name.find("{s}"); at != std::string::npos) {
                name.replace(at, 3, side);
            }
            if (const int i = find(name); i >= 0) {
                return i;
            }
            if (bar == std::string_view::npos) {
                break;
            }
            alternatives.remove_prefix(bar + 1);
        }
        return -1;
    }

private:
    struct Entry {
        int node;
        std::string exact;
        std::string lower;
        std::string norm;
    };
    std::vector<Entry> entries_;
};

bool isAncestor(const Bvh& bvh, int ancestor, int node) {
    for (int i = node; i >= 0; i = bvh.nodes[static_cast<std::size_t>(i)].parent) {
        if (i == ancestor) {
            return true;
        }
    }
    return false;
}

std::string nodeName(const Bvh& bvh, int i) {
    return i < 0 ? std::string("(none)") : bvh.nodes[static_cast<std::size_t>(i)].name;
}

// Clip points of a (slot, side) pair; side 0 left, 1 right.
struct SlotPoint {
    Slot slot;
    int side;  // -1: no side
    int point;
};

constexpr std::array<SlotPoint, kClipPoints> kSlotPoints = {{
    {kHips, -1, index(Joint::Root)},
    {kHips, -1, index(Joint::Hip)},
    {kTorso, -1, index(Joint::Torso)},
    {kNeck, -1, index(Joint::Neck)},
    {kShoulder, 1, index(Joint::RightShoulder)},
    {kElbow, 1, index(Joint::RightElbow)},
    {kHand, 1, index(Joint::RightHand)},
    {kShoulder, 0, index(Joint::LeftShoulder)},
    {kElbow, 0, index(Joint::LeftElbow)},
    {kHand, 0, index(Joint::LeftHand)},
    {kUpLeg, 1, index(Joint::RightHip)},
    {kKnee, 1, index(Joint::RightKnee)},
    {kFoot, 1, index(Joint::RightFoot)},
    {kUpLeg, 0, index(Joint::LeftHip)},
    {kKnee, 0, index(Joint::LeftKnee)},
    {kFoot, 0, index(Joint::LeftFoot)},
    {kToe, 1, kRightToe},
    {kToe, 0, kLeftToe},
}};

Result<SkeletonMap> tryConvention(const Bvh& bvh, const NameIndex& names, const Convention& c) {
    for (std::string_view sig : c.signature) {
        if (!sig.empty() && names.findAny(sig, c.side[0]) < 0) {
            return fail(Errc::NotFound, "no " + std::string(sig));
        }
    }
    SkeletonMap map;
    map.convention = std::string(c.name);
    for (const SlotPoint& sp : kSlotPoints) {
        const std::string_view side =
            sp.side < 0 ? std::string_view() : c.side[static_cast<std::size_t>(sp.side)];
        const int node = names.findAny(c.slots[sp.slot], side);
        if (node < 0 && sp.slot != kToe) {
            return fail(Errc::NotFound, std::string(c.name) + ": no joint for " +
                                            std::string(clipPointName(sp.point)));
        }
        map.nodes[static_cast<std::size_t>(sp.point)] = node;
    }
    // A toe must hang below its own ankle.
    for (int side = 0; side < 2; ++side) {
        const int toe = map.nodes[side == 0 ? kLeftToe : kRightToe];
        const int ankle = map.nodes[static_cast<std::size_t>(
            index(side == 0 ? Joint::LeftFoot : Joint::RightFoot))];
        if (toe >= 0 && !isAncestor(bvh, ankle, toe)) {
            map.nodes[side == 0 ? kLeftToe : kRightToe] = -1;
        }
    }
    if (auto s = validate(bvh, map); !s) {
        return tl::unexpected(s.error());
    }
    return map;
}

}  // namespace

std::string_view clipPointName(int point) {
    if (point >= 0 && point < kJointCount) {
        return kJointNames[static_cast<std::size_t>(point)];
    }
    if (point == kRightToe || point == kLeftToe) {
        return kToeNames[static_cast<std::size_t>(point - kJointCount)];
    }
    return "?";
}

std::span<const std::string_view> knownConventions() {
    return kConventionNames;
}

Status validate(const Bvh& bvh, const SkeletonMap& map) {
    const auto n = static_cast<int>(bvh.nodes.size());
    for (int p = 0; p < kClipPoints; ++p) {
        const int node = map.nodes[static_cast<std::size_t>(p)];
        const bool toe = p == kRightToe || p == kLeftToe;
        if (node < (toe ? -1 : 0) || node >= n) {
            return fail(Errc::InvalidArgument, std::string(clipPointName(p)) + " is not mapped");
        }
        if (node >= 0 && bvh.nodes[static_cast<std::size_t>(node)].endSite) {
            return fail(Errc::InvalidArgument,
                        std::string(clipPointName(p)) + " is mapped to an End Site");
        }
    }
    const auto at = [&](Joint j) {
        return map.nodes[static_cast<std::size_t>(index(j))];
    };
    if (at(Joint::Root) != at(Joint::Hip)) {
        return fail(Errc::InvalidArgument, "root and hip must be the same joint (the hips)");
    }
    for (int p = 1; p < kClipPoints; ++p) {
        for (int q = p + 1; q < kClipPoints; ++q) {
            const int a = map.nodes[static_cast<std::size_t>(p)];
            if (a >= 0 && a == map.nodes[static_cast<std::size_t>(q)]) {
                return fail(Errc::InvalidArgument, std::string(clipPointName(p)) + " and " +
                                                       std::string(clipPointName(q)) +
                                                       " are both " + nodeName(bvh, a));
            }
        }
    }
    const std::array<std::array<Joint, 3>, 4> chains = {{
        {Joint::RightShoulder, Joint::RightElbow, Joint::RightHand},
        {Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftHand},
        {Joint::RightHip, Joint::RightKnee, Joint::RightFoot},
        {Joint::LeftHip, Joint::LeftKnee, Joint::LeftFoot},
    }};
    for (const auto& chain : chains) {
        for (int k = 0; k < 2; ++k) {
            if (!isAncestor(bvh, at(chain[static_cast<std::size_t>(k)]),
                            at(chain[static_cast<std::size_t>(k + 1)]))) {
                return fail(Errc::InvalidArgument,
                            std::string(name(chain[static_cast<std::size_t>(k + 1)])) + " (" +
                                nodeName(bvh, at(chain[static_cast<std::size_t>(k + 1)])) +
                                ") does not hang below " +
                                std::string(name(chain[static_cast<std::size_t>(k)])) + " (" +
                                nodeName(bvh, at(chain[static_cast<std::size_t>(k)])) + ")");
            }
        }
    }
    return {};
}

PoseSamples samplePoses(const Bvh& bvh, std::uint32_t maxSamples) {
    PoseSamples out;
    out.nodeCount = bvh.nodes.size();
    const std::uint32_t n = std::max<std::uint32_t>(
        1, std::min(bvh.frameCount, std::max<std::uint32_t>(1, maxSamples)));
    for (std::uint32_t k = 0; k < n; ++k) {
        const auto f =
            n == 1
                ? 0u
                : static_cast<std::uint32_t>((std::uint64_t{k} * (bvh.frameCount - 1)) / (n - 1));
        out.frames.push_back(f);
    }
    out.positions.resize(out.frames.size() * out.nodeCount);
    std::vector<glm::dmat3> orientations(out.nodeCount);
    for (std::size_t k = 0; k < out.frames.size(); ++k) {
        forwardKinematics(
            bvh, out.frames[k],
            std::span<glm::dvec3>(out.positions).subspan(k * out.nodeCount, out.nodeCount),
            orientations);
    }
    return out;
}

Result<SkeletonMap> mapByName(const Bvh& bvh) {
    const NameIndex names(bvh);
    std::string reasons;
    for (const Convention& c : kConventions) {
        auto m = tryConvention(bvh, names, c);
        if (m) {
            return m;
        }
    }
    return fail(Errc::NotFound, "the joint names follow no known convention (" +
                                    std::to_string(kConventions.size()) + " tried)");
}

Result<MappingFile> parseMappingFile(std::string_view text) {
    MappingFile file;
    std::uint32_t line = 0;
    while (!text.empty()) {
        ++line;
        const auto nl = text.find('\n');
        std::string_view row = text.substr(0, nl);
        text.remove_prefix(nl == std::string_view::npos ? text.size() : nl + 1);
        if (const auto hash = row.find('#'); hash != std::string_view::npos) {
            row = row.substr(0, hash);
        }
        row = trim(row);
        if (row.empty()) {
            continue;
        }
        const auto colon = row.find(':');
        if (colon == std::string_view::npos) {
            return fail(Errc::ParseError, "line " + std::to_string(line) +
                                              ": expected 'key: value', got '" + std::string(row) +
                                              "'");
        }
        const std::string key = lowered(trim(row.substr(0, colon)));
        std::string_view value = trim(row.substr(colon + 1));
        if (value.size() >= 2 && (value.front() == '"' || value.front() == '\'') &&
            value.back() == value.front()) {
            value = value.substr(1, value.size() - 2);
        }
        const auto bad = [&](const std::string& what) {
            return fail(Errc::ParseError, "line " + std::to_string(line) + ": " + what);
        };
        if (key == "version") {
            if (value != "1") {
                return bad("mapping file version " + std::string(value) + " is not supported (1)");
            }
            continue;
        }
        if (key == "up") {
            std::string v = lowered(value);
            bool negative = false;
            if (!v.empty() && (v.front() == '-' || v.front() == '+')) {
                negative = v.front() == '-';
                v.erase(0, 1);
            }
            if (v != "x" && v != "y" && v != "z") {
                return bad("up must be x, y or z (optionally signed), got '" + std::string(value) +
                           "'");
            }
            file.upAxis = static_cast<char>(v[0] - 'a' + 'A');
            file.upNegative = negative;
            continue;
        }
        if (key == "unit_scale") {
            double s = 0;
            if (!parseFinite(value, s) || s <= 0) {
                return bad("unit_scale must be a positive number of metres per unit, got '" +
                           std::string(value) + "'");
            }
            file.unitScale = s;
            continue;
        }
        int point = -1;
        for (int p = 0; p < kClipPoints; ++p) {
            if (key == clipPointName(p)) {
                point = p;
            }
        }
        if (point < 0) {
            return bad("unknown key '" + key +
                       "' (expected a drawing joint name, right_toe, left_toe, up, unit_scale or "
                       "version)");
        }
        if (value.empty()) {
            return bad("no BVH joint name for " + key);
        }
        file.names[static_cast<std::size_t>(point)] = std::string(value);
    }
    return file;
}

Result<MappingFile> loadMappingFile(const std::filesystem::path& path) {
    auto bytes = bin::readFile(path, 1u << 20);
    if (!bytes) {
        return tl::unexpected(bytes.error());
    }
    auto file = parseMappingFile(
        std::string_view(reinterpret_cast<const char*>(bytes->data()), bytes->size()));
    if (!file) {
        return fail(file.error().code, path.string() + ": " + file.error().message);
    }
    file->source = path.string();
    return file;
}

Result<SkeletonMap> mapSkeleton(const Bvh& bvh, const MappingFile* file) {
    Result<SkeletonMap> automatic = mapByName(bvh);
    if (!automatic) {
        automatic = mapByTopology(bvh, samplePoses(bvh));
        if (!automatic) {
            automatic = fail(Errc::NotFound,
                             "cannot map the skeleton onto the 16 drawing joints: its joint names "
                             "follow no known convention, and by topology: " +
                                 automatic.error().message +
                                 " (a mapping file can say which joint is which)");
        }
    }
    if (file == nullptr) {
        return automatic;
    }
    SkeletonMap map;
    bool complete = true;
    bool any = false;
    const auto& names = file->names;
    const auto root = static_cast<std::size_t>(index(Joint::Root));
    const auto hip = static_cast<std::size_t>(index(Joint::Hip));
    for (int p = 0; p < kClipPoints; ++p) {
        const auto up = static_cast<std::size_t>(p);
        const std::string& wanted = names[up];
        const bool toe = p == kRightToe || p == kLeftToe;
        // "root" alone or "hip" alone sets both (below).
        const bool paired =
            (up == root && !names[hip].empty()) || (up == hip && !names[root].empty());
        if (wanted.empty()) {
            if (paired) {
                continue;
            }
            if (automatic) {
                map.nodes[static_cast<std::size_t>(p)] =
                    automatic->nodes[static_cast<std::size_t>(p)];
            } else if (toe) {
                map.nodes[static_cast<std::size_t>(p)] = -1;
            } else {
                complete = false;
            }
            continue;
        }
        any = true;
        if (toe && lowered(wanted) == "none") {
            map.nodes[static_cast<std::size_t>(p)] = -1;
            continue;
        }
        const int node = bvh.find(wanted);
        if (node < 0) {
            return fail(Errc::NotFound, "the mapping file names " + wanted + " for " +
                                            std::string(clipPointName(p)) +
                                            " but the BVH has no joint of that name");
        }
        map.nodes[static_cast<std::size_t>(p)] = node;
    }
    if (!names[root].empty() && names[hip].empty()) {
        map.nodes[hip] = map.nodes[root];
    } else if (names[root].empty() && !names[hip].empty()) {
        map.nodes[root] = map.nodes[hip];
    }
    if (!complete) {
        return fail(Errc::NotFound,
                    "the mapping file leaves joints out and they cannot be found "
                    "automatically: " +
                        automatic.error().message);
    }
    map.convention = any ? "mapping-file" : (automatic ? automatic->convention : "mapping-file");
    if (auto s = validate(bvh, map); !s) {
        return fail(Errc::InvalidArgument,
                    "the mapping file gives an unusable mapping: " + s.error().message);
    }
    return map;
}

}  // namespace puppet::motion
