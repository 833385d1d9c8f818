#include <cmath>
#include <string>

#include <glm/geometric.hpp>

#include <puppet/retarget/Retarget.hpp>
#include <puppet/retarget/ViewAngle.hpp>

namespace puppet::retarget {
namespace {

using glm::dvec2;
using glm::dvec3;

constexpr dvec3 kUp{0.0, 1.0, 0.0};

constexpr std::size_t at(Joint j) {
    return static_cast<std::size_t>(j);
}
constexpr std::size_t at(Limb l) {
    return static_cast<std::size_t>(l);
}

// The skeleton's limb chains in clip points (anatomical sides).
constexpr std::array<std::array<Joint, 3>, kLimbCount> kSkeletonLimbs{{
    {Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftHand},
    {Joint::RightShoulder, Joint::RightElbow, Joint::RightHand},
    {Joint::LeftHip, Joint::LeftKnee, Joint::LeftFoot},
    {Joint::RightHip, Joint::RightKnee, Joint::RightFoot},
}};

bool finite(const dvec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

dvec3 ground(const dvec3& v) {
    return {v.x, 0.0, v.z};
}

dvec2 unit(double a) {
    return {std::cos(a), std::sin(a)};
}

dvec2 rotate(const dvec2& v, double a) {
    const double c = std::cos(a), s = std::sin(a);
    return {c * v.x - s * v.y, s * v.x + c * v.y};
}

double cross2(const dvec2& a, const dvec2& b) {
    return a.x * b.y - a.y * b.x;
}

double legLength(std::span<const glm::vec3> p) {
    const auto len = [&](Joint a, Joint b) {
        return glm::length(dvec3(p[at(a)]) - dvec3(p[at(b)]));
    };
    return 0.5 * (len(Joint::LeftHip, Joint::LeftKnee) + len(Joint::LeftKnee, Joint::LeftFoot) +
                  len(Joint::RightHip, Joint::RightKnee) + len(Joint::RightKnee, Joint::RightFoot));
}

// Ground-projected normal of the frontal plane (shoulders and hips, spec 3.3), unnormalized,
// or the pelvis fallback when the trunk lies down; zero when both degenerate.
template <class P>
dvec3 frontalNormal(const P& p) {
    const dvec3 hips = dvec3(p[at(Joint::Hip)]);
    const dvec3 c = glm::cross(dvec3(p[at(Joint::LeftShoulder)]) - hips,
                               dvec3(p[at(Joint::RightShoulder)]) - hips);
    const dvec3 g = ground(c);
    const double cl = glm::length(c);
    if (cl > 0 && glm::length(g) >= 1e-3 * cl) {
        return g;
    }
    const dvec3 pelvis = dvec3(p[at(Joint::LeftHip)]) - dvec3(p[at(Joint::RightHip)]);
    const dvec3 gp = ground(glm::cross(pelvis, kUp));
    const double pl = glm::length(pelvis);
    if (pl > 0 && glm::length(gp) >= 1e-3 * pl) {
        return gp;
    }
    return dvec3(0.0);
}

// The minimal rotation taking unit `from` to unit `to` (Rodrigues); opposite vectors turn half
// way round the vertical, which is right for character-plane normals (they are horizontal).
struct Rotation {
    dvec3 axis{kUp};
    double cos = 1, sin = 0;
    dvec3 operator()(const dvec3& v) const {
        return v * cos + glm::cross(axis, v) * sin + axis * (glm::dot(axis, v) * (1.0 - cos));
    }
};
Rotation carryRotation(const dvec3& from, const dvec3& to) {
    const dvec3 axis = glm::cross(from, to);
    const double sin = glm::length(axis), cos = glm::dot(from, to);
    if (sin < 1e-12) {
        return {kUp, cos >= 0 ? 1.0 : -1.0, 0.0};
    }
    return {axis / sin, cos, sin};
}

}  // namespace

Result<ClipBinding> bindClip(const motion::Clip& clip) {
    if (clip.frameCount < 1) {
        return fail(Errc::InvalidArgument, "clip has no frames");
    }
    if (clip.points.size() != std::size_t{clip.frameCount} * motion::kClipPoints) {
        return fail(Errc::InvalidArgument,
                    "clip holds " + std::to_string(clip.points.size()) + " points, expected " +
                        std::to_string(std::size_t{clip.frameCount} * motion::kClipPoints));
    }
    if (!(std::isfinite(clip.frameTime) && clip.frameTime > 0)) {
        return fail(Errc::InvalidArgument, "clip frame time must be positive");
    }
    for (std::size_t i = 0; i < clip.points.size(); ++i) {
        const glm::vec3& q = clip.points[i];
        if (!(std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z))) {
            return fail(Errc::InvalidArgument,
                        "clip point " + std::to_string(i % motion::kClipPoints) + " of frame " +
                            std::to_string(i / motion::kClipPoints) + " is not finite");
        }
    }
    ClipBinding b;
    const auto first = clip.frame(0);
    const auto last = clip.frame(clip.frameCount - 1);
    b.skeletonLegLength = legLength(first);
    if (!(b.skeletonLegLength > 1e-6)) {
        return fail(Errc::InvalidArgument, "clip's legs have zero length on frame 0");
    }
    if (clip.hasToes) {
        const dvec3 f0 = frontalNormal(first);
        const dvec3 toes =
            ground(dvec3(first[motion::kLeftToe]) + dvec3(first[motion::kRightToe]) -
                   dvec3(first[at(Joint::LeftFoot)]) - dvec3(first[at(Joint::RightFoot)]));
        if (glm::length(toes) > 1e-6 && glm::dot(f0, toes) < 0) {
            b.forwardSign = -1;
        }
    }
    b.root0 = dvec3(first[at(Joint::Hip)]);
    b.loopOffset = ground(dvec3(last[at(Joint::Hip)]) - b.root0);
    b.duration = clip.duration();
    b.frameTime = clip.frameTime;
    return b;
}

Retargeter::Retargeter(const Figure& figure, const Options& options)
    : figure_(&figure), options_(options) {
    reset();
}

void Retargeter::reset(const dvec3& start) {
    started_ = false;
    rootContinues_ = false;
    index_ = 0;
    start_ = start;
    root_ = start;
    prevRootUnwrapped_ = dvec3(0.0);
    r_ = dvec3(0, 0, -1);
    f_ = dvec3(0, 0, 1);
    fixedNormal_ = dvec3(0, 0, 1);
    view_ = Dir::Left;
    back_ = false;
    n_.fill(dvec3(0, 0, 1));
    vc_ = dvec3(0, 0, 1);
    alphaPrev_.fill(0.0);
    hasAlphaPrev_.fill(false);
    feet_ = {Dir::Left, Dir::Left};
}

double Retargeter::kappa() const {
    return options_.figureHeightM / figure_->heightPx;
}

dvec3 Retargeter::predictRoot(const ClipBinding& binding, const dvec3& rootUnwrapped) const {
    const double k = kappa() * figure_->legLengthPx / binding.skeletonLegLength;
    if (!started_) {
        return start_ + kUp * (kappa() * figure_->groundPx);
    }
    return rootContinues_ ? root_ + k * (rootUnwrapped - prevRootUnwrapped_) : root_;
}

Status Retargeter::step(const ClipBinding& binding, Pose pose, const dvec3& rootUnwrapped,
                        const dvec3& camera, Frame& out, double dt) {
    for (const dvec3& p : pose) {
        if (!finite(p)) {
            return fail(Errc::InvalidArgument, "pose has a non-finite joint position");
        }
    }
    if (!finite(rootUnwrapped) || !finite(camera)) {
        return fail(Errc::InvalidArgument, "root or camera position is not finite");
    }
    if (!(dt >= 0) || !std::isfinite(dt)) {
        return fail(Errc::InvalidArgument, "step time is negative or not finite");
    }
    if (!(binding.skeletonLegLength > 0)) {
        return fail(Errc::InvalidArgument, "clip binding has no skeleton leg length");
    }
    const Figure& fig = *figure_;
    const bool first = !started_;
    const double kap = kappa();
    const double k = kap * fig.legLengthPx / binding.skeletonLegLength;

    // Spec 3.2: the root follows the skeleton's root velocity scaled by k.
    root_ = predictRoot(binding, rootUnwrapped);
    prevRootUnwrapped_ = rootUnwrapped;
    rootContinues_ = true;

    // Spec 3.3: skeleton forward, with the frame-0 toe check and the degenerate fallbacks.
    const dvec3 fn = frontalNormal(pose) * binding.forwardSign;
    const double fl = glm::length(fn);
    if (fl > 0) {
        f_ = fn / fl;
    }
    if (first) {
        fixedNormal_ = f_;
    }
    const dvec3 rv = ground(root_ - camera);
    const double rl = glm::length(rv);
    if (rl >= 1e-6) {
        r_ = rv / rl;
    } else if (first) {
        r_ = -f_;  // camera straight above on the first frame: as if in front
    }
    const dvec3 vc = options_.viewDependent ? -r_ : fixedNormal_;
    const dvec3 s = glm::normalize(glm::cross(-vc, kUp));
    const double theta = viewAngle(r_, f_);

    // Spec 3.4: view, back-facing and mapping.
    if (!options_.viewDependent) {
        view_ = Dir::Left;
        back_ = false;
    } else if (options_.exact || first) {
        view_ = leftViewExact(theta) ? Dir::Left : Dir::Right;
        back_ = backFacingExact(theta);
    } else {
        view_ = chooseView(theta, view_, options_.hysteresis);
        back_ = chooseBack(theta, back_, options_.hysteresis);
    }
    const FigureView& fv = fig.view(view_);

    out.index = index_;
    out.theta = theta;
    out.view = view_;
    out.back = back_;
    out.swapped = back_;
    out.root = root_;
    out.s = s;
    out.up = kUp;
    out.normal = vc;
    out.rootView = r_;
    out.forward = f_;
    out.kappa = kap;
    out.legRatio = k;
    for (int x = 0; x < kLimbCount; ++x) {
        out.driver[static_cast<std::size_t>(x)] = skeletonLimbFor(static_cast<Limb>(x), back_);
    }

    // Spec 4: one projection plane per skeleton limb, its history kept by skeleton limb. The
    // history is carried with the character plane (ours: the spec's v_p is last frame's n as
    // it was): a camera moving round the character turns every plane with the view, so the
    // v_p attractor and the turn limit hold a plane still relative to what is seen, and a fast
    // camera does not leave the planes behind.
    const auto carry = carryRotation(vc_, vc);
    vc_ = vc;
    for (std::size_t y = 0; y < kLimbCount; ++y) {
        const auto& chain = kSkeletonLimbs[y];
        if (options_.singlePlane) {
            out.plane[y] = PlaneSolution{};
            out.plane[y].n = vc;
            out.plane[y].exit = PlaneExit::SinglePlane;
        } else {
            PlaneInput in;
            in.upper = pose[at(chain[1])] - pose[at(chain[0])];
            in.lower = pose[at(chain[2])] - pose[at(chain[1])];
            in.vc = vc;
            in.vp = first ? vc : glm::normalize(carry(n_[y]));
            in.dt = first ? 0.0 : dt;
            out.plane[y] = solvePlane(in, options_.planes);
        }
        n_[y] = out.plane[y].n;
    }

    // Spec 3.5: bone angles in their planes, then forward kinematics in C with drawn lengths.
    const auto angleOf = [&](const dvec3& v, const PlaneBasis& b, Joint skeletonJoint,
                             double restAngle) {
        const dvec2 p(glm::dot(v, b.e1), glm::dot(v, b.e2));
        const auto ji = at(skeletonJoint);
        double a;
        if (glm::length(p) >= 1e-3 * glm::length(v) && glm::length(p) > 0) {
            a = std::atan2(p.y, p.x);
        } else {
            a = hasAlphaPrev_[ji] ? alphaPrev_[ji] : restAngle;
        }
        alphaPrev_[ji] = a;
        hasAlphaPrev_[ji] = true;
        return a;
    };
    const auto restAngle = [&](Joint j) {
        const dvec2 d = fv.rest[at(j)] - fv.rest[static_cast<std::size_t>(kJointParent[at(j)])];
        return std::atan2(d.y, d.x);
    };
    auto& c = out.joints;
    const PlaneBasis trunk{s, kUp};
    const dvec3 hips = pose[at(Joint::Hip)];
    const double aTorso =
        angleOf(pose[at(Joint::Torso)] - hips, trunk, Joint::Torso, restAngle(Joint::Torso));
    const double aNeck =
        angleOf(pose[at(Joint::Neck)] - hips, trunk, Joint::Neck, restAngle(Joint::Neck));
    const dvec2 rootRest = fv.rest[at(Joint::Root)];
    c[at(Joint::Root)] = dvec2(0.0);
    c[at(Joint::Hip)] = fv.rest[at(Joint::Hip)] - rootRest;
    c[at(Joint::Torso)] = c[at(Joint::Hip)] + fv.boneLength[at(Joint::Torso)] * unit(aTorso);
    c[at(Joint::Neck)] = c[at(Joint::Torso)] + fv.boneLength[at(Joint::Neck)] * unit(aNeck);
    const double rhoT = aNeck - fv.neckRestAngle;
    for (Joint sh : {Joint::LeftShoulder, Joint::RightShoulder}) {
        c[at(sh)] = c[at(Joint::Torso)] + rotate(fv.rest[at(sh)] - fv.rest[at(Joint::Torso)], rhoT);
    }
    for (Joint h : {Joint::LeftHip, Joint::RightHip}) {
        c[at(h)] = fv.rest[at(h)] - rootRest;
    }
    for (std::size_t x = 0; x < kLimbCount; ++x) {
        const auto& drawn = fv.limbs[x];
        const std::size_t y = at(out.driver[x]);
        const auto& skel = kSkeletonLimbs[y];
        out.limbNormal[x] = out.plane[y].n;
        const PlaneBasis b = planeBasis(vc, s, out.plane[y].n);
        const double a1 =
            angleOf(pose[at(skel[1])] - pose[at(skel[0])], b, skel[1], restAngle(drawn[1]));
        const double a2 =
            angleOf(pose[at(skel[2])] - pose[at(skel[1])], b, skel[2], restAngle(drawn[2]));
        c[at(drawn[1])] = c[at(drawn[0])] + fv.boneLength[at(drawn[1])] * unit(a1);
        c[at(drawn[2])] = c[at(drawn[1])] + fv.boneLength[at(drawn[2])] * unit(a2);
    }

    // Spec 3.6: each foot's side follows its knee; spec 3.7: the variant with those feet.
    const double eps = options_.exact ? 0.0 : std::sin(options_.footDeadband);
    for (std::size_t side = 0; side < 2; ++side) {
        const auto& leg = fv.limbs[side == 0 ? at(Limb::LeftLeg) : at(Limb::RightLeg)];
        const dvec2 h = c[at(leg[0])], kn = c[at(leg[1])], an = c[at(leg[2])];
        const double sigma = cross2(an - h, kn - h);
        const double threshold = eps * glm::length(an - h) * glm::length(kn - h);
        if (first) {
            feet_[side] = view_;
        }
        if (sigma > threshold) {
            feet_[side] = Dir::Right;
        } else if (sigma < -threshold) {
            feet_[side] = Dir::Left;
        }
    }
    out.feet = feet_;
    out.variant = 0;
    for (int i = 0; i < fv.variantCount; ++i) {
        const FeetKey& key = fv.variants[static_cast<std::size_t>(i)];
        if ((key.dl == Dir::None || key.dl == feet_[0]) &&
            (key.dr == Dir::None || key.dr == feet_[1])) {
            out.variant = i;
            break;
        }
    }

    // Spec 3.10: depths along v_c, groups far to near.
    for (std::size_t j = 0; j < motion::kClipPoints; ++j) {
        out.depth[j] = glm::dot(pose[j] - hips, vc);
    }
    RenderOrder& order = out.order;
    order.depth[0] = 0;
    for (int g = 1; g < kGroupCount; ++g) {
        const auto group = static_cast<Group>(g);
        const Limb x = groupLimb(group);
        const auto& skel = kSkeletonLimbs[at(out.driver[at(x)])];
        const double z = out.depth[at(skel[2])];
        order.depth[static_cast<std::size_t>(g)] = z;
        order.proximalFirst[at(x)] = z >= 0;
    }
    // Repeatedly take, among the groups no other remaining group is strictly (> 1e-6) behind,
    // the first in the fixed order [Trunk, LegDL, LegDR, ArmDL, ArmDR].
    std::array<bool, kGroupCount> taken{};
    for (std::size_t slot = 0; slot < kGroupCount; ++slot) {
        for (std::size_t g = 0; g < kGroupCount; ++g) {
            if (taken[g]) {
                continue;
            }
            bool blocked = false;
            for (std::size_t o = 0; o < kGroupCount && !blocked; ++o) {
                blocked = !taken[o] && order.depth[o] < order.depth[g] - 1e-6;
            }
            if (!blocked) {
                order.groups[slot] = static_cast<Group>(g);
                taken[g] = true;
                break;
            }
        }
    }

    started_ = true;
    ++index_;
    return {};
}

}  // namespace puppet::retarget
