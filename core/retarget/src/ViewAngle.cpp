#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>

#include <puppet/retarget/ViewAngle.hpp>

namespace puppet::retarget {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2 * std::numbers::pi;

}  // namespace

double viewAngle(const glm::dvec3& r, const glm::dvec3& f) {
    const double y = glm::cross(r, f).y;
    const double x = glm::dot(r, f);
    double theta = std::atan2(y, x);
    if (theta < 0) {
        theta += kTwoPi;
    }
    // atan2 of a tiny negative y gives -0 + 2 pi == 2 pi after rounding.
    return theta >= kTwoPi ? 0.0 : theta;
}

bool leftViewExact(double theta) {
    return theta >= 0 && theta <= kPi;
}

bool backFacingExact(double theta) {
    return theta <= kPi / 2 || theta >= 3 * kPi / 2;
}

Dir chooseView(double theta, Dir previous, double hysteresis) {
    if (previous == Dir::Left) {
        // Right only once theta is in (pi + h, 2 pi - h).
        return theta > kPi + hysteresis && theta < kTwoPi - hysteresis ? Dir::Right : Dir::Left;
    }
    if (previous == Dir::Right) {
        return theta > hysteresis && theta < kPi - hysteresis ? Dir::Left : Dir::Right;
    }
    return leftViewExact(theta) ? Dir::Left : Dir::Right;
}

bool chooseBack(double theta, bool previous, double hysteresis) {
    if (previous) {
        return !(theta > kPi / 2 + hysteresis && theta < 3 * kPi / 2 - hysteresis);
    }
    return theta < kPi / 2 - hysteresis || theta > 3 * kPi / 2 + hysteresis;
}

Limb skeletonLimbFor(Limb drawingSide, bool back) {
    if (back) {
        return drawingSide;
    }
    switch (drawingSide) {
        case Limb::LeftArm:
            return Limb::RightArm;
        case Limb::RightArm:
            return Limb::LeftArm;
        case Limb::LeftLeg:
            return Limb::RightLeg;
        case Limb::RightLeg:
            return Limb::LeftLeg;
    }
    return drawingSide;
}

}  // namespace puppet::retarget
