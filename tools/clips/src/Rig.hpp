#pragma once

// The authoring rig: a 22-joint human skeleton (Mixamo-style names), posed by a few angles per
// body part, turned into BVH channel values. Metres, +Y up, facing +Z; the figure's left is +X.
// Angles are in degrees. In each limb's own frame, elbows bend only toward the biceps (and in),
// knees only backward: the parametrization cannot bend a limb the wrong way.

#include <array>
#include <span>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include <puppet/motion/Bvh.hpp>

namespace puppet::clips {

struct ArmPose {
    double flex = 0;      // upper arm swung forward (negative: backward)
    double abduct = 8;    // upper arm raised sideways, away from the body (180: straight up)
    double elbow = 12;    // elbow flexion, >= 0
    double bendUp = 0;    // upper arm turned outward (0 .. 1 = 90 degrees): with the arm raised
                          // sideways the forearm then bends up instead of forward
    double bendIn = 0.3;  // the elbow's bend leans this much toward the body's middle
    double shrug = 0;     // clavicle raised
    double wrist = 5;     // hand flexed further in the forearm's bend direction
};

struct LegPose {
    double flex = 0;    // thigh swung forward (negative: backward)
    double abduct = 3;  // thigh spread sideways
    double knee = 3;    // knee flexion, >= 0 (the shin swings back)
    double ankle = 0;   // toes raised (negative: pointed)
};

struct Pose {
    double x = 0;  // hips over the ground plane, metres
    double z = 0;
    double air = 0;              // height of the lowest contact point above the ground, metres
    bool handsOnGround = false;  // hands count as contact points (cartwheels)
    double yaw = 0;              // heading, CCW seen from above
    double pitch = 0;            // hips leaning forward
    double roll = 0;             // hips rolling toward the figure's right (negative: left)
    double spineBend = 0;        // forward, spread over three spine joints
    double spineSide = 0;        // toward the figure's left
    double spineTwist = 0;       // chest turned to the left
    double neckNod = 0;          // head down
    double neckTilt = 0;         // head toward the figure's left
    double neckTurn = 0;         // head turned to the left
    ArmPose leftArm;
    ArmPose rightArm;
    LegPose leftLeg;
    LegPose rightLeg;
};

class Rig {
public:
    Rig();

    // The skeleton: nodes and channels, no frames.
    const motion::Bvh& skeleton() const { return skeleton_; }

    // Channel values of one frame (skeleton().channelCount of them). `previous` (same size, or
    // empty) keeps Euler angles continuous from the frame before.
    void channels(const Pose& pose, std::span<const double> previous, std::span<double> out) const;

    // World positions of every node for the pose (what forward kinematics of channels() gives).
    void positions(const Pose& pose, std::span<glm::dvec3> out) const;

    // Standing height: sole to the top of the head.
    static double height();

private:
    struct Solved {
        std::array<glm::dmat3, 32> rotation;  // world orientation per node
        std::array<glm::dvec3, 32> position;
    };
    Solved solve(const Pose& pose) const;

    motion::Bvh skeleton_;
};

}  // namespace puppet::clips
