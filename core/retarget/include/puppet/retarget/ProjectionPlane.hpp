#pragma once

// Projection-plane optimization for one limb (paper section 3.3.4; spec section 4): the plane
// normal n on the unit sphere that keeps the limb's hinge axis out of the projection plane while
// staying close to the character plane and to the previous frame. All vectors are world vectors
// (metres or unit directions, Y-up). Pure functions: no state, no allocation, deterministic.

#include <glm/vec3.hpp>

namespace puppet::retarget {

struct PlaneParams {
    double sigma1 = 0.30;          // repeller width, rad (spec 4.5)
    double sigma2 = 0.70;          // attractor to the character-plane normal v_c, rad
    double sigma3 = 0.70;          // attractor to the previous normal v_p, rad per frame (60 fps)
    double earlyOut = 3.5 * 0.30;  // tau: |d_xt(v_c)| >= tau keeps v_c (spec 4.6), rad
    double relaxStep = 0.034906585039886591;  // 2 degrees: relaxation toward v_c per frame
    // sigma3 and relaxStep are per frame of this many seconds (spec 4.5: 60 fps). With
    // PlaneInput::dt > 0 they follow the real step: relaxStep * dt / frameTime, and sigma3^2 *
    // dt / frameTime (each frame a proximal step of gradient flow, whose step is sigma3^2).
    double frameTime = 1.0 / 60;
    double slewLimit = 0;  // > 0 turns on the optional slew limit of spec 4.7.5, rad
    double slewStep = 0.017453292519943295;  // 1 degree: step when the slew limit holds
    // Turn limit (ours, beyond the spec): the plane turns toward the optimum at most turnRate *
    // dt per step, unless a bone of the limb lies within flailCone of the normal's line, where
    // it goes to the optimum at once. Flailing must be avoided now; undoing dampening can take
    // a few frames, and a plane that turns fast shows as motion the skeleton does not make.
    // 0 turns it off; so does PlaneInput::dt = 0.
    double turnRate = 1.0471975511965976;      // 60 degrees per second
    double flailCone = 0.3490658503988659;     // 20 degrees
    int maxIterations = 30;                  // per start
    bool newton = true;  // 2x2 Newton step in the tangent plane (spec 4.7.2 "optional")
};

struct PlaneInput {
    glm::dvec3 upper{0.0};         // v_u: shoulder->elbow or hip->knee
    glm::dvec3 lower{0.0};         // v_l: elbow->hand or knee->ankle
    glm::dvec3 vc{0.0, 0.0, 1.0};  // character-plane normal, unit
    glm::dvec3 vp{0.0, 0.0, 1.0};  // previous frame's normal of this skeleton limb, unit
    double dt = 0;  // s since the previous frame: 0 = no turn limit, per-frame sigma3 and relax
};

enum class PlaneExit : unsigned char {
    Solved,         // multi-start descent ran
    Straight,       // early-out: the limb is straight (w_s < 1e-3 or v_u x v_l ~ 0)
    FarFromCircle,  // early-out: |d_xt(v_c)| >= tau
    SinglePlane,    // the optimization is off (ablation): n = v_c
};

struct PlaneSolution {
    glm::dvec3 n{0.0, 0.0, 1.0};  // unit, n . v_c > 0
    PlaneExit exit = PlaneExit::Solved;
    double energy = 0;    // E(n) (spec 4.4)
    double gradNorm = 0;  // |Riemannian gradient of E| at n
    int start = -1;       // winning start (0 v_p, 1 v_c, 2 +t_a, 3 -t_a), -1 on early-out
    int iterations = 0;   // summed over the starts
    bool limited = false;  // the turn limit held n short of the optimum
    glm::dvec3 optimum{0.0, 0.0, 1.0};  // the descent's n before the turn limit
};

// The cost of spec 4.4 with the corrected repeller and its Riemannian gradient at unit n.
struct PlaneEnergy {
    double value = 0;
    glm::dvec3 gradient{0.0};  // tangent at n
};
PlaneEnergy planeEnergy(const glm::dvec3& n, const PlaneInput& in, const PlaneParams& params);

// Straightness weight w_s = 1 - |cos| and cross-track distance d_xt(n) of spec 4.1.
double straightnessWeight(const glm::dvec3& upper, const glm::dvec3& lower);
double crossTrack(const glm::dvec3& n, const glm::dvec3& upper, const glm::dvec3& lower);
// Great-circle distance d_gc of two unit vectors, rad in [0, pi].
double sphereDistance(const glm::dvec3& a, const glm::dvec3& b);
// Rotates unit `from` toward unit `to` by at most `step` rad along their great circle.
glm::dvec3 slerpToward(const glm::dvec3& from, const glm::dvec3& to, double step);

// Spec 4.6-4.7: early-outs, then four starts of Riemannian descent, lowest energy wins.
PlaneSolution solvePlane(const PlaneInput& in, const PlaneParams& params);

// The in-plane basis of spec 3.5/4.8: (e1, e2) = Q(v_c -> n)(s, y), Q the minimal rotation.
struct PlaneBasis {
    glm::dvec3 e1{1.0, 0.0, 0.0};
    glm::dvec3 e2{0.0, 1.0, 0.0};
};
PlaneBasis planeBasis(const glm::dvec3& vc, const glm::dvec3& s, const glm::dvec3& n);

}  // namespace puppet::retarget
