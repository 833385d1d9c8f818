#include <algorithm>
#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>

#include <puppet/motion/ClipBuilder.hpp>

namespace puppet::motion {

namespace {

constexpr double kDegrees = 180.0 / std::numbers::pi;

// Standing height from bone lengths, adult proportions (Drillis and Contini): hip joint to
// ankle 0.49 H, hip joint to neck base 0.29 H. The larger of the two estimates is taken, as
// some skeletons shorten the trunk (CMU's conversions drop the thorax) and children have
// shorter legs.
constexpr double kHeightPerLeg = 1.0 / 0.49;
constexpr double kHeightPerLegAndTrunk = 1.0 / 0.78;

struct Unit {
    const char* name;
    double metres;
};
constexpr std::array<Unit, 6> kUnits = {{
    {"m", 1.0},
    {"dm", 0.1},
    {"cm", 0.01},
    {"mm", 0.001},
    {"in", 0.0254},
    {"cmu", 0.0254 / 0.45},  // CMU's ASF length unit, which its BVH conversions keep
}};

const char* preferredUnit(const std::string& convention) {
    if (convention == "fair") {
        return "in";
    }
    if (convention.starts_with("cmu-") && convention != "cmu-asf") {
        return "cmu";
    }
    if (convention == "makehuman") {
        return "dm";
    }
    if (convention == "rokoko" || convention == "mixamo" || convention == "unreal") {
        return "cm";
    }
    return "";
}

// The rotation taking the source's up (axis, sign) to +Y, as a function on vectors.
glm::dvec3 toYUp(const glm::dvec3& v, char axis, bool negative) {
    switch (axis) {
        case 'X':
            return negative ? glm::dvec3(v.y, -v.x, v.z) : glm::dvec3(-v.y, v.x, v.z);
        case 'Z':
            return negative ? glm::dvec3(v.x, -v.z, v.y) : glm::dvec3(v.x, v.z, -v.y);
        default:
            return negative ? glm::dvec3(v.x, -v.y, -v.z) : v;
    }
}

glm::dvec3 ground(const glm::dvec3& v) {
    return {v.x, 0.0, v.z};
}

template <class Vec>
Vec point(std::span<const Vec> frame, Joint j) {
    return frame[static_cast<std::size_t>(index(j))];
}

// Facing of the hips in a Y-up frame: normal of the plane (left hip, right hip, torso) on the
// ground; when the trunk lies flat, the hip line turned a quarter; nullopt when both vanish.
std::optional<glm::dvec3> hipsFacing(const glm::dvec3& leftHip, const glm::dvec3& rightHip,
                                     const glm::dvec3& hips, const glm::dvec3& torso) {
    const glm::dvec3 across = leftHip - rightHip;
    const glm::dvec3 rise = torso - hips;
    const double scale = glm::length(across) * glm::length(rise);
    glm::dvec3 f = ground(glm::cross(across, rise));
    if (scale > 0 && glm::length(f) > 0.3 * scale) {
        return glm::normalize(f);
    }
    f = ground(glm::cross(across, glm::dvec3(0, 1, 0)));
    if (glm::length(f) > 0.3 * glm::length(across) && glm::length(across) > 0) {
        return glm::normalize(f);
    }
    return std::nullopt;
}

}  // namespace

double detectUnitScale(double heightInUnits, const std::string& convention, std::string& unitName) {
    const std::string preferred = preferredUnit(convention);
    double best = 1e300;
    std::size_t pick = 0;
    if (heightInUnits > 0 && std::isfinite(heightInUnits)) {
        for (std::size_t k = 0; k < kUnits.size(); ++k) {
            // Distance in log space from a 1.45 m human; the convention's unit gets a head start.
            double cost = std::abs(std::log(heightInUnits * kUnits[k].metres / 1.45));
            if (preferred == kUnits[k].name) {
                cost -= 0.35;
            }
            if (cost < best) {
                best = cost;
                pick = k;
            }
        }
    }
    unitName.assign(kUnits[pick].name);
    return kUnits[pick].metres;
}

Turn measureTurn(const Clip& clip) {
    Turn turn;
    std::optional<double> previous;
    double total = 0;
    for (std::uint32_t f = 0; f < clip.frameCount; ++f) {
        const auto p = clip.frame(f);
        const auto v = [&](Joint j) {
            return glm::dvec3(point(p, j));
        };
        const auto facing =
            hipsFacing(v(Joint::LeftHip), v(Joint::RightHip), v(Joint::Hip), v(Joint::Torso));
        if (!facing) {
            continue;
        }
        const double yaw = std::atan2(facing->x, facing->z) * kDegrees;
        if (previous) {
            double d = yaw - *previous;
            d -= 360.0 * std::round(d / 360.0);
            total += d;
            if (std::abs(total) > std::abs(turn.furthest)) {
                turn.furthest = total;
            }
        }
        previous = yaw;
    }
    turn.net = total;
    return turn;
}

Result<Clip> buildClip(const Bvh& bvh, const BuildOptions& options) {
    if (bvh.nodes.empty() || bvh.frameCount == 0 ||
        bvh.motion.size() != std::size_t{bvh.frameCount} * bvh.channelCount ||
        !(bvh.frameTime > 0)) {
        return fail(Errc::InvalidArgument, "the BVH has no frames or inconsistent counts");
    }
    auto map = mapSkeleton(bvh, options.mapping);
    if (!map) {
        return tl::unexpected(map.error());
    }
    Clip clip;
    clip.frameTime = bvh.frameTime;
    clip.frameCount = bvh.frameCount;
    ClipInfo& info = clip.info;
    info.name = options.name;
    info.convention = map->convention;
    info.sourceJoints = bvh.jointCount();
    info.sourceEndSites = bvh.endSiteCount();
    info.sourceChannels = static_cast<int>(bvh.channelCount);
    for (int j = 0; j < kJointCount; ++j) {
        info.mapping[static_cast<std::size_t>(j)] =
            bvh.nodes[static_cast<std::size_t>(map->nodes[static_cast<std::size_t>(j)])].name;
    }
    clip.hasToes = map->nodes[kRightToe] >= 0 && map->nodes[kLeftToe] >= 0;
    if (clip.hasToes) {
        info.toeMapping = {bvh.nodes[static_cast<std::size_t>(map->nodes[kRightToe])].name,
                           bvh.nodes[static_cast<std::size_t>(map->nodes[kLeftToe])].name};
    }

    // Source positions of the clip points, every frame.
    std::vector<glm::dvec3> raw(std::size_t{clip.frameCount} * kClipPoints);
    {
        std::vector<glm::dvec3> positions(bvh.nodes.size());
        std::vector<glm::dmat3> orientations(bvh.nodes.size());
        for (std::uint32_t f = 0; f < clip.frameCount; ++f) {
            forwardKinematics(bvh, f, positions, orientations);
            for (int k = 0; k < kClipPoints; ++k) {
                int node = map->nodes[static_cast<std::size_t>(k)];
                if (!clip.hasToes && (k == kRightToe || k == kLeftToe)) {
                    node = map->nodes[static_cast<std::size_t>(
                        index(k == kRightToe ? Joint::RightFoot : Joint::LeftFoot))];
                }
                raw[std::size_t{f} * kClipPoints + static_cast<std::size_t>(k)] =
                    positions[static_cast<std::size_t>(node)];
            }
        }
    }
    const auto rawFrame = [&](std::uint32_t f) {
        return std::span<const glm::dvec3>(raw).subspan(std::size_t{f} * kClipPoints, kClipPoints);
    };

    // Up axis: where neck and hips point from the ankles, on average over the clip.
    if (options.mapping != nullptr && options.mapping->upAxis != 0) {
        info.upAxis = options.mapping->upAxis;
        info.upNegative = options.mapping->upNegative;
    } else {
        glm::dvec3 sum(0.0);
        for (std::uint32_t f = 0; f < clip.frameCount; ++f) {
            const auto p = rawFrame(f);
            const glm::dvec3 ankles =
                0.5 * (point(p, Joint::LeftFoot) + point(p, Joint::RightFoot));
            for (const glm::dvec3& v :
                 {point(p, Joint::Neck) - point(p, Joint::Hip), point(p, Joint::Hip) - ankles}) {
                if (glm::length(v) > 0) {
                    sum += glm::normalize(v);
                }
            }
        }
        int axis = 1;
        for (int a = 0; a < 3; ++a) {
            if (std::abs(sum[a]) > std::abs(sum[axis])) {
                axis = a;
            }
        }
        info.upAxis = static_cast<char>('X' + axis);
        info.upNegative = sum[axis] < 0;
    }

    // Height from bone lengths at frame 0 (independent of the pose), then the unit.
    {
        const auto p = rawFrame(0);
        const auto d = [&](Joint a, Joint b) {
            return glm::length(point(p, a) - point(p, b));
        };
        const double leg =
            0.5 * (d(Joint::LeftHip, Joint::LeftKnee) + d(Joint::LeftKnee, Joint::LeftFoot) +
                   d(Joint::RightHip, Joint::RightKnee) + d(Joint::RightKnee, Joint::RightFoot));
        const double trunk = d(Joint::Hip, Joint::Torso) + d(Joint::Torso, Joint::Neck);
        const double height = std::max(leg * kHeightPerLeg, (leg + trunk) * kHeightPerLegAndTrunk);
        if (options.mapping != nullptr && options.mapping->unitScale > 0) {
            info.unitScale = options.mapping->unitScale;
            info.unitName = "custom";
            for (const Unit& u : kUnits) {
                if (std::abs(u.metres - info.unitScale) < 1e-9 * u.metres) {
                    info.unitName = u.name;
                }
            }
        } else {
            info.unitScale = detectUnitScale(height, info.convention, info.unitName);
        }
        info.heightMetres = height * info.unitScale;
        if (!(leg > 0) || !std::isfinite(height)) {
            return fail(Errc::InvalidArgument, "the legs of the mapped skeleton have no length");
        }
    }
    for (auto& v : raw) {
        v = toYUp(v, info.upAxis, info.upNegative) * info.unitScale;
    }

    // Facing at frame 0: the chest normal on the ground, checked against the toes.
    const auto first = rawFrame(0);
    glm::dvec3 facing =
        ground(glm::cross(point(first, Joint::LeftShoulder) - point(first, Joint::Hip),
                          point(first, Joint::RightShoulder) - point(first, Joint::Hip)));
    if (glm::length(facing) <
        1e-3 * glm::length(point(first, Joint::LeftShoulder) - point(first, Joint::RightShoulder)) *
            glm::length(point(first, Joint::Torso) - point(first, Joint::Hip))) {
        facing = ground(glm::cross(point(first, Joint::LeftHip) - point(first, Joint::RightHip),
                                   glm::dvec3(0, 1, 0)));
    }
    if (clip.hasToes) {
        const glm::dvec3 toes = ground(first[kLeftToe] - point(first, Joint::LeftFoot) +
                                       first[kRightToe] - point(first, Joint::RightFoot));
        if (glm::dot(toes, facing) < 0) {
            facing = -facing;
        }
    }
    const double yaw = glm::length(facing) > 0 ? std::atan2(facing.x, facing.z) : 0.0;
    const double c = std::cos(-yaw);
    const double s = std::sin(-yaw);
    const glm::dvec3 hips0 = point(first, Joint::Hip);
    const glm::dvec3 origin(c * hips0.x + s * hips0.z, 0.0, -s * hips0.x + c * hips0.z);
    double floor = 1e300;
    for (int k : {index(Joint::LeftFoot), index(Joint::RightFoot), kLeftToe, kRightToe}) {
        floor = std::min(floor, first[static_cast<std::size_t>(k)].y);
    }
    clip.points.resize(raw.size());
    // Positions a float cannot hold (absurd offsets in a finite BVH) are refused here: the
    // conversion itself would be undefined.
    constexpr double kMaxMetres = 1e6;
    for (std::size_t i = 0; i < raw.size(); ++i) {
        const glm::dvec3& v = raw[i];
        const glm::dvec3 turned(c * v.x + s * v.z, v.y, -s * v.x + c * v.z);
        const glm::dvec3 p = turned - origin - glm::dvec3(0, floor, 0);
        if (!(std::abs(p.x) < kMaxMetres && std::abs(p.y) < kMaxMetres &&
              std::abs(p.z) < kMaxMetres)) {
            return fail(Errc::InvalidArgument,
                        "a joint lies " + std::to_string(glm::length(p)) + " m away in frame " +
                            std::to_string(i / kClipPoints) +
                            ": the BVH's offsets or units are not plausible");
        }
        clip.points[i] = glm::vec3(p);
    }
    const Turn turn = measureTurn(clip);
    info.turnDegrees = turn.net;
    info.maxTurnDegrees = turn.furthest;
    return clip;
}

}  // namespace puppet::motion
