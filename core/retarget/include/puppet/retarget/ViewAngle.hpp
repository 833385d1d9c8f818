#pragma once

// View angle, view choice, back-facing and limb mapping (paper 3.3.1-3.3.2; spec 3.3-3.4).
// World vectors are metres / unit directions, +Y up.

#include <glm/vec3.hpp>

#include <puppet/base/Joints.hpp>

namespace puppet::retarget {

// theta = atan2(y . (r x f), r . f) mod 2 pi, in [0, 2 pi): the CCW rotation about +Y taking
// the root-view vector r (camera -> character, ground-projected, unit) to the skeleton-forward
// vector f (ground-projected, unit). pi: facing the camera; pi/2: facing screen-left.
double viewAngle(const glm::dvec3& r, const glm::dvec3& f);

// Exact predicates (test mode): Left view iff theta in [0, pi]; back-facing iff theta in
// [0, pi/2] or [3 pi/2, 2 pi).
bool leftViewExact(double theta);
bool backFacingExact(double theta);

// Production decisions with hysteresis h (rad): the previous decision holds until theta is more
// than h inside the other interval (spec 3.4).
Dir chooseView(double theta, Dir previous, double hysteresis);
bool chooseBack(double theta, bool previous, double hysteresis);

// Which skeleton limb drives each drawing-side limb (indexed by Limb: LeftArm = drawing-left
// arm, ...). Facing the camera: skeleton Left -> drawing-right; back-facing: swapped.
Limb skeletonLimbFor(Limb drawingSide, bool back);

}  // namespace puppet::retarget
