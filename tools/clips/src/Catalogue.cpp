// The authored clips: each a pose as a function of time over one loop.
//
// Gaits follow the usual sagittal joint-angle curves of human walking and running (thigh close
// to a sinusoid, knee with a small stance and a large swing flexion, arms swinging against the
// legs); the ground contact comes from the rig (the lowest heel, toe or supporting hand sits at
// the pose's `air` height), so the hips bob and the feet plant by themselves.

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include <puppet/clips/Authoring.hpp>
#include <puppet/motion/ClipBuilder.hpp>
#include <puppet/motion/Skeleton.hpp>

#include "Rig.hpp"

namespace puppet::clips {

namespace {

constexpr double kTau = 2 * std::numbers::pi;
constexpr double kFps = 30.0;
constexpr double kLegLength = 0.85;  // hip joint to sole, metres

double sinc(double phase) {
    return std::sin(kTau * phase);
}
double cosc(double phase) {
    return std::cos(kTau * phase);
}
double wrap01(double x) {
    return x - std::floor(x);
}
// Quintic smoothstep: 0 -> 1 with zero velocity and acceleration at both ends.
double smoother(double x) {
    x = std::clamp(x, 0.0, 1.0);
    return x * x * x * (x * (6 * x - 15) + 10);
}
// From a (before t0) to b (after t1).
double ramp(double t, double t0, double t1, double a, double b) {
    return a + (b - a) * smoother((t - t0) / (t1 - t0));
}
// 0 outside [t0, t1], rising to 1 and back, smoothly.
double bump(double t, double t0, double t1) {
    if (t <= t0 || t >= t1) {
        return 0;
    }
    const double u = (t - t0) / (t1 - t0);
    return 0.5 - 0.5 * std::cos(kTau * u);
}

struct Key {
    double t;  // phase in [0, 1)
    double v;
};

// Periodic cubic Hermite through the keys (tangents from the neighbours), phase in any range.
double spline(std::span<const Key> keys, double phase) {
    const double t = wrap01(phase);
    const auto n = static_cast<std::ptrdiff_t>(keys.size());
    // Key k of any loop: index modulo n, time shifted by whole loops.
    auto at = [&](std::ptrdiff_t k) {
        const std::ptrdiff_t loops = k >= 0 ? k / n : -((-k + n - 1) / n);
        const Key& key = keys[static_cast<std::size_t>(k - loops * n)];
        return Key{key.t + static_cast<double>(loops), key.v};
    };
    std::ptrdiff_t i = -1;  // the segment [key i, key i+1] holding t; -1: the previous loop's last
    for (std::ptrdiff_t k = 0; k < n; ++k) {
        if (keys[static_cast<std::size_t>(k)].t <= t) {
            i = k;
        }
    }
    const Key p0 = at(i - 1);
    const Key p1 = at(i);
    const Key p2 = at(i + 1);
    const Key p3 = at(i + 2);
    const double h = p2.t - p1.t;
    const double m1 = (p2.v - p0.v) / (p2.t - p0.t);
    const double m2 = (p3.v - p1.v) / (p3.t - p1.t);
    const double u = (t - p1.t) / h;
    const double u2 = u * u;
    const double u3 = u2 * u;
    return (2 * u3 - 3 * u2 + 1) * p1.v + (u3 - 2 * u2 + u) * h * m1 + (-2 * u3 + 3 * u2) * p2.v +
           (u3 - u2) * h * m2;
}

struct GaitStyle {
    double thighAmp = 22;  // thigh swing either side of its bias
    double thighBias = 4;
    double kneeScale = 1;  // on the walking knee curve
    double armAmp = 16;
    double elbow = 14;
    double elbowSwing = 12;
    double pitch = 3;
    double twist = 6;
    double sway = 0.02;  // hips side to side, metres
};

// Thigh swing in units of the amplitude (hip flexion of a gait cycle: forward at heel strike,
// furthest back at toe-off, forward again early in the swing).
constexpr std::array<Key, 6> kThigh = {
    {{0, 1.0}, {0.25, 0.0}, {0.5, -1.0}, {0.62, -0.55}, {0.75, 0.55}, {0.87, 1.12}}};
constexpr std::array<Key, 6> kWalkKnee = {
    {{0, 4}, {0.12, 17}, {0.4, 6}, {0.58, 32}, {0.72, 62}, {0.88, 24}}};
constexpr std::array<Key, 6> kWalkAnkle = {
    {{0, 2}, {0.08, -6}, {0.45, 9}, {0.6, -14}, {0.74, 4}, {0.9, 5}}};

// One gait cycle: phase 0 is the left heel strike.
void gait(Pose& p, double phase, const GaitStyle& s) {
    for (int side = 0; side < 2; ++side) {
        const double ph = phase + (side == 0 ? 0.0 : 0.5);
        LegPose& leg = side == 0 ? p.leftLeg : p.rightLeg;
        leg.flex = s.thighBias + s.thighAmp * spline(kThigh, ph);
        leg.knee = s.kneeScale * spline(kWalkKnee, ph);
        leg.ankle = spline(kWalkAnkle, ph);
        leg.abduct = 3;
        ArmPose& arm = side == 0 ? p.leftArm : p.rightArm;
        const double swing = -cosc(ph);  // the arm swings against its own leg
        arm.flex = s.armAmp * swing + 2;
        arm.abduct = 9;
        arm.elbow = s.elbow + s.elbowSwing * 0.5 * (1 + swing);
        arm.bendIn = 0.2;
    }
    p.pitch = s.pitch;
    p.spineTwist = -s.twist * cosc(phase);
    p.spineSide = 1.5 * sinc(2 * phase);
    p.neckTurn = 0.5 * s.twist * cosc(phase);
    p.x = s.sway * sinc(phase);
}

// Distance the hips travel per gait cycle (two steps) for a thigh swing amplitude.
double strideLength(double thighAmp) {
    return 4 * kLegLength * std::sin(thighAmp * std::numbers::pi / 180);
}

Pose standing() {
    Pose p;
    p.leftArm.abduct = 8;
    p.rightArm.abduct = 8;
    p.leftArm.elbow = 12;
    p.rightArm.elbow = 12;
    return p;
}

// Small steps in place (turning on the spot): `phase` runs one left-right step cycle.
void stepInPlace(Pose& p, double phase, double amount) {
    for (int side = 0; side < 2; ++side) {
        LegPose& leg = side == 0 ? p.leftLeg : p.rightLeg;
        const double lift = std::max(0.0, sinc(phase + (side == 0 ? 0.0 : 0.5)));
        leg.flex = 2 + 18 * amount * lift;
        leg.knee = 4 + 38 * amount * lift;
        leg.ankle = -6 * amount * lift;
    }
}

using PoseFn = std::function<Pose(double t)>;  // t in seconds, [0, period]

Pose walk(double t, double period) {
    Pose p = standing();
    const GaitStyle style;
    const double phase = t / period + 0.25;  // start mid-swing: chest square to the front
    gait(p, phase, style);
    p.z = strideLength(style.thighAmp) * (t / period);
    return p;
}

Pose run(double t, double period) {
    Pose p = standing();
    GaitStyle s;
    s.thighAmp = 34;
    s.thighBias = 10;
    s.kneeScale = 1.45;
    s.armAmp = 32;
    s.elbow = 80;
    s.elbowSwing = 15;
    s.pitch = 9;
    s.twist = 10;
    s.sway = 0.01;
    const double phase = t / period + 0.25;
    gait(p, phase, s);
    p.leftArm.bendIn = 0.4;
    p.rightArm.bendIn = 0.4;
    p.spineBend = 6;
    // A flight phase after each push-off, landing at the start of the loop and halfway.
    const double flight = std::max(0.0, sinc(2 * phase));
    p.air = 0.08 * flight * flight;
    p.z = 1.25 * strideLength(s.thighAmp) * (t / period);
    return p;
}

Pose wave(double t, double period) {
    Pose p = standing();
    const double phase = t / period;
    // The right hand waves above the shoulder, four times per loop, while the weight shifts.
    ArmPose& r = p.rightArm;
    r.abduct = 100 + 6 * sinc(phase);
    r.flex = 18;
    r.bendUp = 1;
    r.bendIn = 0.15;
    r.elbow = 80 + 28 * sinc(4 * phase);
    r.wrist = 10 + 12 * sinc(4 * phase);
    r.shrug = 8;
    p.leftArm.abduct = 7 + 2 * sinc(phase);
    p.leftArm.elbow = 14 + 4 * sinc(phase + 0.2);
    p.spineSide = 3 * sinc(phase);
    p.neckTilt = -6 + 4 * sinc(phase);
    p.neckNod = -4;
    p.x = 0.03 * sinc(phase);
    p.leftLeg.knee = 4 + 6 * std::max(0.0, sinc(phase + 0.5));
    p.rightLeg.knee = 4 + 6 * std::max(0.0, sinc(phase));
    p.leftLeg.abduct = 5;
    p.rightLeg.abduct = 5;
    return p;
}

constexpr std::array<Key, 9> kJumpCrouch = {{{0, 0},
                                             {0.12, 0},
                                             {0.3, 1},
                                             {0.38, 0.95},
                                             {0.47, 0},
                                             {0.69, 0},
                                             {0.76, 0.8},
                                             {0.86, 0.25},
                                             {0.95, 0}}};
constexpr std::array<Key, 8> kJumpArms = {
    {{0, 2}, {0.14, 2}, {0.32, -50}, {0.49, 150}, {0.6, 160}, {0.72, 40}, {0.84, -10}, {0.94, 2}}};

Pose jump(double t, double period) {
    Pose p = standing();
    const double u = t / period;
    // Crouch (0.12-0.3), push off (0.38-0.47), flight (0.47-0.69), land (0.69-0.8), recover.
    const double dip = std::max(0.0, spline(kJumpCrouch, u));
    const double tuck = bump(u, 0.47, 0.69);
    for (LegPose* leg : {&p.leftLeg, &p.rightLeg}) {
        leg->flex = 4 + 62 * dip + 45 * tuck;
        leg->knee = 4 + 100 * dip + 70 * tuck;
        leg->ankle = 26 * dip - 20 * tuck;
        leg->abduct = 5;
    }
    p.pitch = 28 * dip + 10 * tuck;
    p.spineBend = 14 * dip - 6 * tuck;
    p.neckNod = -18 * dip;
    // Arms swing back in the crouch and up through the flight.
    const double up = bump(u, 0.3, 0.78);
    for (ArmPose* arm : {&p.leftArm, &p.rightArm}) {
        arm->flex = spline(kJumpArms, u);
        arm->abduct = 10 + 40 * up;  // a V overhead at the top
        arm->elbow = 15 - 8 * up;
    }
    p.air = u > 0.47 && u < 0.69 ? 0.36 * std::sin(std::numbers::pi * (u - 0.47) / 0.22) : 0.0;
    return p;
}

Pose dance(double t, double period) {
    Pose p = standing();
    const double phase = t / period;
    // Two bars: step to the left, to the right, with the hips, arms overhead by turns and a
    // bounce on every beat.
    p.x = 0.14 * sinc(phase);
    const double beat = 0.5 - 0.5 * cosc(4 * phase);
    for (int side = 0; side < 2; ++side) {
        LegPose& leg = side == 0 ? p.leftLeg : p.rightLeg;
        const double lift = std::max(0.0, sinc(phase + (side == 0 ? 0.0 : 0.5)));
        leg.flex = 5 + 30 * lift;
        leg.knee = 10 + 14 * beat + 50 * lift;
        leg.abduct = 8 + 6 * lift;
        leg.ankle = -10 * lift;
        ArmPose& arm = side == 0 ? p.leftArm : p.rightArm;
        const double raise = 0.5 + 0.5 * sinc(phase + (side == 0 ? 0.25 : 0.75));
        arm.abduct = 30 + 130 * raise;
        arm.flex = 20 * (1 - raise);
        arm.elbow = 25 + 45 * (1 - raise) + 10 * beat;
        arm.bendUp = raise;
        arm.bendIn = 0.6;
        arm.wrist = 20;
    }
    p.spineSide = -8 * sinc(phase);
    p.spineTwist = 10 * sinc(2 * phase);
    p.neckNod = 6 * sinc(4 * phase);
    p.neckTilt = 8 * sinc(phase);
    p.roll = 4 * sinc(phase);
    return p;
}

Pose spin(double t, double period) {
    Pose p = standing();
    const double phase = t / period;
    p.yaw = 360 * phase;  // a full turn to the left, at an even pace so it loops seamlessly
    stepInPlace(p, 3 * phase, 0.8);
    for (ArmPose* arm : {&p.leftArm, &p.rightArm}) {
        arm->abduct = 82 + 6 * sinc(3 * phase);
        arm->elbow = 18;
        arm->bendUp = 0.3;
        arm->wrist = -5;
    }
    p.spineBend = -4;
    p.neckNod = -8;
    p.neckTurn = 14;
    return p;
}

Pose turnaround(double t, double period) {
    Pose p = standing();
    const double u = t / period;
    // Face away (0.08-0.4), look back over the shoulder, turn back to the front (0.58-0.9).
    p.yaw = ramp(u, 0.08, 0.4, 0, 180) - ramp(u, 0.58, 0.9, 0, 180);
    const double turning = bump(u, 0.06, 0.42) + bump(u, 0.56, 0.92);
    stepInPlace(p, 8 * u, turning);
    const double look = bump(u, 0.42, 0.58);
    p.neckTurn = 35 * look + 12 * (bump(u, 0.06, 0.42) - bump(u, 0.56, 0.92));
    p.spineTwist = 15 * look;
    p.leftArm.flex = 8 * turning * sinc(4 * u);
    p.rightArm.flex = -8 * turning * sinc(4 * u);
    p.leftArm.abduct = 10 + 8 * turning;
    p.rightArm.abduct = 10 + 8 * turning;
    return p;
}

Pose circleWalk(double t, double period) {
    Pose p = standing();
    constexpr int kCycles = 4;
    GaitStyle s;
    s.thighAmp = 20;
    const double phase = kCycles * t / period + 0.25;
    gait(p, phase, s);
    // Heading turns a full circle to the left; the hips follow the circle it implies.
    const double heading = kTau * t / period;
    const double radius = kCycles * strideLength(s.thighAmp) / kTau;
    const double sideSway = p.x;
    p.x = radius * (1 - std::cos(heading)) + sideSway * std::cos(heading);
    p.z = radius * std::sin(heading) - sideSway * std::sin(heading);
    p.yaw = heading * 180 / std::numbers::pi;
    p.roll = -3;  // lean into the turn
    return p;
}

Pose cartwheel(double t, double period) {
    Pose p = standing();
    const double u = t / period;
    // Arms go up (0-0.15), the body wheels over the hands to its left (0.18-0.78), lands and
    // the arms come down (0.8-1). Facing stays to the front: the turn is about the chest's normal.
    // Wheel progress at an even pace, eased in over 0.18-0.28 and out over 0.68-0.78.
    auto pace = [](double x) {
        return smoother((x - 0.18) / 0.1) - smoother((x - 0.68) / 0.1);
    };
    auto progress = [&](double x) {
        constexpr int kSteps = 400;
        double sum = 0;
        for (int i = 0; i < kSteps; ++i) {
            sum += pace(0.18 + (std::clamp(x, 0.18, 0.78) - 0.18) * (i + 0.5) / kSteps);
        }
        return sum * (std::clamp(x, 0.18, 0.78) - 0.18) / kSteps;
    };
    const double wheel = progress(u) / progress(1.0);
    const double armsUp = ramp(u, 0.0, 0.15, 0, 1) - ramp(u, 0.82, 1.0, 0, 1);
    const double split = bump(u, 0.16, 0.82);
    p.roll = -360 * wheel;
    p.x = 1.5 * wheel;
    p.handsOnGround = true;  // standing, the hands are far above the feet and do not count
    for (int side = 0; side < 2; ++side) {
        ArmPose& arm = side == 0 ? p.leftArm : p.rightArm;
        arm.abduct = 8 + 157 * armsUp;
        arm.elbow = 12 - 8 * armsUp;
        arm.wrist = -20 * armsUp;
        LegPose& leg = side == 0 ? p.leftLeg : p.rightLeg;
        leg.abduct = 3 + 42 * split;
        leg.knee = 3 + 10 * split;
        leg.ankle = -25 * split;
    }
    p.neckTilt = 12 * split;
    p.air = 0.02 * split;
    return p;
}

Pose jumpingJacks(double t, double period) {
    Pose p = standing();
    const double phase = t / period;
    const double open = 0.5 - 0.5 * cosc(phase);  // 0 closed at the start, 1 open halfway
    for (int side = 0; side < 2; ++side) {
        ArmPose& arm = side == 0 ? p.leftArm : p.rightArm;
        arm.abduct = 8 + 160 * open;
        arm.elbow = 12 + 10 * open;
        arm.bendUp = open;
        LegPose& leg = side == 0 ? p.leftLeg : p.rightLeg;
        leg.abduct = 3 + 15 * open;
        const double landing = bump(wrap01(2 * phase + 0.1), 0.0, 0.5);
        leg.knee = 6 + 24 * landing;
        leg.flex = 3 + 10 * landing;
        leg.ankle = 8 * landing;
    }
    // Two hops per cycle: out, then in.
    p.air = 0.08 * std::max(0.0, std::sin(2 * kTau * phase - 0.6));
    p.neckNod = -3;
    return p;
}

Pose skip(double t, double period) {
    Pose p = standing();
    const double phase = t / period + 0.25;
    GaitStyle s;
    s.thighAmp = 28;
    s.thighBias = 14;
    s.kneeScale = 1.35;
    s.armAmp = 42;
    s.elbow = 30;
    s.elbowSwing = 30;
    s.pitch = 2;
    gait(p, phase, s);
    // A hop on the stance leg in each step, with the swing knee high.
    for (int side = 0; side < 2; ++side) {
        LegPose& leg = side == 0 ? p.leftLeg : p.rightLeg;
        const double high = std::max(0.0, sinc(phase + (side == 0 ? 0.3 : 0.8)));
        leg.flex += 30 * high * high;
        leg.knee += 30 * high * high;
    }
    p.air = 0.12 * std::max(0.0, sinc(2 * phase + 0.15));
    p.z = 0.9 * strideLength(s.thighAmp) * (t / period);
    p.neckNod = -4;
    return p;
}

Pose march(double t, double period) {
    Pose p = standing();
    const double phase = t / period;
    for (int side = 0; side < 2; ++side) {
        const double ph = phase + (side == 0 ? 0.0 : 0.5);
        const double lift = std::max(0.0, sinc(ph));
        LegPose& leg = side == 0 ? p.leftLeg : p.rightLeg;
        leg.flex = 3 + 72 * lift;
        leg.knee = 4 + 86 * lift;
        leg.ankle = -12 * lift;
        ArmPose& arm = side == 0 ? p.leftArm : p.rightArm;
        arm.flex = -40 * sinc(ph) + 5;  // against the leg on its side
        arm.abduct = 10;
        arm.elbow = 85;
        arm.bendIn = 0.3;
        arm.wrist = 0;
    }
    p.spineBend = -3;
    p.neckNod = -6;
    p.spineTwist = 5 * sinc(phase);
    return p;
}

Pose idle(double t, double period) {
    Pose p = standing();
    const double phase = t / period;
    // Breathing, a slow weight shift and a look around.
    p.spineBend = 1.5 * sinc(3 * phase);
    p.leftArm.shrug = 2 * sinc(3 * phase);
    p.rightArm.shrug = 2 * sinc(3 * phase);
    p.x = 0.035 * sinc(phase);
    p.spineSide = -2.5 * sinc(phase);
    p.roll = 2 * sinc(phase);
    p.leftLeg.knee = 3 + 10 * std::max(0.0, -sinc(phase));
    p.rightLeg.knee = 3 + 10 * std::max(0.0, sinc(phase));
    p.neckTurn = 25 * sinc(phase + 0.1) * bump(wrap01(phase + 0.1), 0.0, 1.0);
    p.neckNod = -3 + 3 * sinc(2 * phase);
    p.leftArm.elbow = 14 + 4 * sinc(phase);
    p.rightArm.elbow = 14 - 4 * sinc(phase);
    p.leftArm.flex = 3 * sinc(phase);
    p.rightArm.flex = -3 * sinc(phase);
    return p;
}

struct Entry {
    ClipSpec spec;
    Pose (*pose)(double t, double period);
};

constexpr std::array<Entry, 13> kEntries = {{
    {{"walk", "a relaxed walk forward, 1.1 s per two steps", 1.1}, &walk},
    {{"run", "a run forward with a flight phase after each push-off", 0.8}, &run},
    {{"wave", "standing, waving the right hand above the shoulder", 2.0}, &wave},
    {{"jump", "crouch, swing the arms, jump 36 cm up and land", 2.0}, &jump},
    {{"dance", "side steps with the hips, arms overhead by turns, a bounce on each beat", 2.4},
     &dance},
    {{"spin", "a full 360-degree turn in place with the arms out", 2.0}, &spin},
    {{"turnaround", "turn around to face away, look back, turn back to the front", 4.0},
     &turnaround},
    {{"circle_walk", "walk a full circle to the left in four strides", 4.4}, &circleWalk},
    {{"cartwheel", "a side cartwheel to the figure's left over both hands", 2.8}, &cartwheel},
    {{"jumping_jacks", "jumping jacks: arms overhead and feet apart, and back", 1.0},
     &jumpingJacks},
    {{"skip", "skipping forward: a hop on each step, knees high", 1.2}, &skip},
    {{"march", "marching in place, knees high, elbows bent", 1.2}, &march},
    {{"idle", "standing: breathing, shifting the weight, looking around", 3.0}, &idle},
}};

const std::array<ClipSpec, kEntries.size()> kSpecs = [] {
    std::array<ClipSpec, kEntries.size()> specs{};
    for (std::size_t i = 0; i < kEntries.size(); ++i) {
        specs[i] = kEntries[i].spec;
    }
    return specs;
}();

}  // namespace

std::span<const ClipSpec> catalogue() {
    return kSpecs;
}

double rigHeight() {
    return Rig::height();
}

Result<Authored> author(std::string_view name) {
    const Entry* entry = nullptr;
    for (const Entry& e : kEntries) {
        if (e.spec.name == name) {
            entry = &e;
        }
    }
    if (entry == nullptr) {
        return fail(Errc::NotFound, "no authored clip named '" + std::string(name) + "'");
    }
    static const Rig rig;
    Authored out{rig.skeleton(), {}};
    const double period = entry->spec.period;
    const auto steps = static_cast<std::uint32_t>(std::lround(period * kFps));
    out.bvh.frameCount = steps + 1;  // the last frame closes the loop
    out.bvh.frameTime = period / steps;
    out.bvh.motion.resize(std::size_t{out.bvh.frameCount} * out.bvh.channelCount);
    for (std::uint32_t f = 0; f < out.bvh.frameCount; ++f) {
        const Pose pose = entry->pose(period * f / steps, period);
        const std::span<double> values(
            out.bvh.motion.data() + std::size_t{f} * out.bvh.channelCount, out.bvh.channelCount);
        const std::span<const double> previous =
            f == 0 ? std::span<const double>()
                   : std::span<const double>(values.data() - out.bvh.channelCount, values.size());
        rig.channels(pose, previous, values);
    }
    motion::MappingFile units;  // the rig is metres and +Y up by construction
    units.upAxis = 'Y';
    units.unitScale = 1.0;
    motion::BuildOptions options;
    options.mapping = &units;
    options.name = std::string(name);
    auto clip = motion::buildClip(out.bvh, options);
    if (!clip) {
        return fail(clip.error().code, std::string(name) + ": " + clip.error().message);
    }
    out.clip = std::move(*clip);
    out.clip.info.convention = "authored";
    out.clip.loops = true;
    return out;
}

}  // namespace puppet::clips
