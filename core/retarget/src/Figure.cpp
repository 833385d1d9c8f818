#include <cmath>
#include <string>

#include <glm/geometric.hpp>

#include <puppet/retarget/Figure.hpp>

namespace puppet::retarget {
namespace {

bool finite(const glm::dvec2& v) {
    return std::isfinite(v.x) && std::isfinite(v.y);
}

bool sameChain(const std::array<Joint, 3>& c, Joint a, Joint b, Joint d) {
    return c[0] == a && c[1] == b && c[2] == d;
}

bool isArm(const std::array<Joint, 3>& c) {
    return sameChain(c, Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftHand) ||
           sameChain(c, Joint::RightShoulder, Joint::RightElbow, Joint::RightHand);
}

bool isLeg(const std::array<Joint, 3>& c) {
    return sameChain(c, Joint::LeftHip, Joint::LeftKnee, Joint::LeftFoot) ||
           sameChain(c, Joint::RightHip, Joint::RightKnee, Joint::RightFoot);
}

Result<FigureView> makeView(const ViewSpec& spec, const char* which) {
    const std::string where = std::string(which) + " view: ";
    FigureView v;
    v.rest = spec.rest;
    v.limbs = spec.limbs;
    for (int j = 0; j < kJointCount; ++j) {
        if (!finite(spec.rest[static_cast<std::size_t>(j)])) {
            return fail(
                Errc::InvalidArgument,
                where + "keypoint " + std::string(name(static_cast<Joint>(j))) + " is not finite");
        }
    }
    const auto& l = spec.limbs;
    const auto li = [](Limb x) {
        return static_cast<std::size_t>(x);
    };
    if (!isArm(l[li(Limb::LeftArm)]) || !isArm(l[li(Limb::RightArm)]) ||
        l[li(Limb::LeftArm)][0] == l[li(Limb::RightArm)][0]) {
        return fail(Errc::InvalidArgument,
                    where + "the arm chains must be the left_* and the right_* arm, one each");
    }
    if (!isLeg(l[li(Limb::LeftLeg)]) || !isLeg(l[li(Limb::RightLeg)]) ||
        l[li(Limb::LeftLeg)][0] == l[li(Limb::RightLeg)][0]) {
        return fail(Errc::InvalidArgument,
                    where + "the leg chains must be the left_* and the right_* leg, one each");
    }
    for (int j = 1; j < kJointCount; ++j) {
        const auto ju = static_cast<std::size_t>(j);
        const auto p = static_cast<std::size_t>(kJointParent[ju]);
        v.boneLength[ju] = glm::length(spec.rest[ju] - spec.rest[p]);
    }
    // Driven bones (spec 3.5) need a direction to show.
    for (Joint j : kDrivenBones) {
        if (!(v.boneLength[static_cast<std::size_t>(j)] > 1e-9)) {
            return fail(Errc::InvalidArgument,
                        where + "the bone ending at " + std::string(name(j)) + " has length 0");
        }
    }
    const glm::dvec2 neck = spec.rest[static_cast<std::size_t>(Joint::Neck)] -
                            spec.rest[static_cast<std::size_t>(Joint::Torso)];
    v.neckRestAngle = std::atan2(neck.y, neck.x);

    if (spec.variants.empty() || spec.variants.size() > kMaxVariants) {
        return fail(Errc::InvalidArgument, where + "needs 1 to 4 mesh variants, has " +
                                               std::to_string(spec.variants.size()));
    }
    v.variantCount = static_cast<int>(spec.variants.size());
    for (std::size_t i = 0; i < spec.variants.size(); ++i) {
        v.variants[i] = spec.variants[i];
        v.footOriented[0] = v.footOriented[0] || spec.variants[i].dl != Dir::None;
        v.footOriented[1] = v.footOriented[1] || spec.variants[i].dr != Dir::None;
    }
    const std::size_t expected = std::size_t{1}
                                 << ((v.footOriented[0] ? 1 : 0) + (v.footOriented[1] ? 1 : 0));
    if (spec.variants.size() != expected) {
        return fail(Errc::InvalidArgument, where + "has " + std::to_string(spec.variants.size()) +
                                               " mesh variants but its oriented feet need " +
                                               std::to_string(expected));
    }
    return v;
}

}  // namespace

Result<Figure> makeFigure(const ViewSpec& left, const ViewSpec& right, double heightPx,
                          double legLengthPx, double groundPx) {
    if (!(std::isfinite(heightPx) && heightPx > 0)) {
        return fail(Errc::InvalidArgument, "figure height must be positive");
    }
    if (!(std::isfinite(legLengthPx) && legLengthPx > 0)) {
        return fail(Errc::InvalidArgument, "figure leg length must be positive");
    }
    if (!std::isfinite(groundPx)) {
        return fail(Errc::InvalidArgument, "figure ground offset is not finite");
    }
    auto l = makeView(left, "left");
    if (!l) {
        return tl::unexpected(l.error());
    }
    auto r = makeView(right, "right");
    if (!r) {
        return tl::unexpected(r.error());
    }
    Figure f;
    f.views[0] = *l;
    f.views[1] = *r;
    f.heightPx = heightPx;
    f.legLengthPx = legLengthPx;
    f.groundPx = groundPx;
    return f;
}

}  // namespace puppet::retarget
