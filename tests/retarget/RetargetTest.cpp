// The per-frame retargeter (spec 3; properties R1-R10 and the group part of R13 of spec 6) on
// synthetic skeletons: T-poses, turning and orbiting, random smooth motions.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <puppet/retarget/Retarget.hpp>
#include <puppet/retarget/ViewAngle.hpp>

#include "Synthetic.hpp"

namespace puppet::retarget {
namespace {

using glm::dvec2;
using glm::dvec3;
using testing::at;
using testing::PosePoints;

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180;

double circularDiff(double a, double b) {
    double d = std::fmod(a - b, 2 * kPi);
    if (d > kPi) {
        d -= 2 * kPi;
    }
    if (d < -kPi) {
        d += 2 * kPi;
    }
    return d;
}

struct Fixture {
    Figure figure = testing::testFigure();
    ClipBinding binding = *bindClip(testing::clipFrom({testing::tPose()}));
};

Frame stepPose(Retargeter& rt, const ClipBinding& b, const PosePoints& pose, const dvec3& camera) {
    Frame f;
    const Status st = rt.step(b, pose, pose[at(Joint::Hip)], camera, f);
    EXPECT_TRUE(st) << (st ? "" : st.error().message);
    return f;
}

// A camera orbiting the character's (predicted) root at `yaw` (0: on +Z), 4 m away, 1.2 m up.
dvec3 orbitCamera(const Retargeter& rt, const ClipBinding& b, const PosePoints& pose, double yaw,
                  double height = 1.2) {
    const dvec3 root = rt.predictRoot(b, pose[at(Joint::Hip)]);
    return dvec3(root.x + 4 * std::sin(yaw), height, root.z + 4 * std::cos(yaw));
}

// A random smooth motion of all limbs and the trunk, turning slowly, 60 fps.
std::vector<PosePoints> randomMotion(std::uint64_t seed, int frames, double turnRate = 0.4) {
    testing::Random rng(seed);
    double ph[12][3], fr[12][3];
    for (auto& b : ph) {
        for (double& x : b) {
            x = rng.uniform(0, 2 * kPi);
        }
    }
    for (auto& b : fr) {
        for (double& x : b) {
            x = rng.uniform(0.3, 1.5);
        }
    }
    const PosePoints rest = testing::tPose();
    std::vector<PosePoints> out;
    for (int i = 0; i < frames; ++i) {
        const double t = i / 60.0;
        const auto dir = [&](int b, dvec3 base) {
            return glm::normalize(base + dvec3(std::sin(fr[b][0] * t + ph[b][0]),
                                               std::sin(fr[b][1] * t + ph[b][1]),
                                               std::sin(fr[b][2] * t + ph[b][2])));
        };
        PosePoints p = rest;
        const dvec3 hips = p[at(Joint::Hip)];
        p[at(Joint::Torso)] = hips + 0.45 * dir(0, {0, 4, 0});
        p[at(Joint::Neck)] = hips + 0.6 * dir(1, {0, 5, 0});
        const dvec3 shift = p[at(Joint::Torso)] - rest[at(Joint::Torso)];
        for (Joint s : {Joint::LeftShoulder, Joint::RightShoulder}) {
            p[at(s)] = rest[at(s)] + shift;
        }
        testing::setChain(p, Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftHand,
                          dir(2, {1, 0, 0}), 0.3, dir(3, {1, 0, 0}), 0.27);
        testing::setChain(p, Joint::RightShoulder, Joint::RightElbow, Joint::RightHand,
                          dir(4, {-1, 0, 0}), 0.3, dir(5, {-1, 0, 0}), 0.27);
        testing::setChain(p, Joint::LeftHip, Joint::LeftKnee, Joint::LeftFoot, dir(6, {0, -2, 0}),
                          0.45, dir(7, {0, -2, 0}), 0.42);
        testing::setChain(p, Joint::RightHip, Joint::RightKnee, Joint::RightFoot,
                          dir(8, {0, -2, 0}), 0.45, dir(9, {0, -2, 0}), 0.42);
        out.push_back(testing::yawed(p, turnRate * t, hips));
    }
    return out;
}

TEST(ViewAngle, CanonicalTable) {
    const dvec3 r(0, 0, -1), s(1, 0, 0);  // s = r x y
    EXPECT_NEAR(viewAngle(r, r), 0, 1e-15);
    EXPECT_NEAR(viewAngle(r, -s), kPi / 2, 1e-15) << "facing screen-left";
    EXPECT_NEAR(viewAngle(r, -r), kPi, 1e-15) << "facing the camera";
    EXPECT_NEAR(viewAngle(r, s), 3 * kPi / 2, 1e-15) << "facing screen-right";
    EXPECT_EQ(viewAngle(r, glm::normalize(dvec3(1e-17, 0, -1))), 0.0) << "[0, 2 pi)";
}

TEST(ViewAngle, ExactIntervals) {
    EXPECT_TRUE(leftViewExact(0));
    EXPECT_TRUE(leftViewExact(kPi));
    EXPECT_FALSE(leftViewExact(std::nextafter(kPi, 4.0)));
    EXPECT_TRUE(backFacingExact(kPi / 2));
    EXPECT_FALSE(backFacingExact(std::nextafter(kPi / 2, 4.0)));
    EXPECT_TRUE(backFacingExact(3 * kPi / 2));
    EXPECT_FALSE(backFacingExact(std::nextafter(3 * kPi / 2, 0.0)));
}

TEST(ViewAngle, HysteresisHoldsUntilFiveDegreesPast) {
    const double h = 5 * kDeg;
    EXPECT_EQ(chooseView(kPi + 4.9 * kDeg, Dir::Left, h), Dir::Left);
    EXPECT_EQ(chooseView(kPi + 5.1 * kDeg, Dir::Left, h), Dir::Right);
    EXPECT_EQ(chooseView(kPi - 4.9 * kDeg, Dir::Right, h), Dir::Right);
    EXPECT_EQ(chooseView(kPi - 5.1 * kDeg, Dir::Right, h), Dir::Left);
    EXPECT_EQ(chooseView(2 * kPi - 4.9 * kDeg, Dir::Left, h), Dir::Left);
    EXPECT_EQ(chooseView(4.9 * kDeg, Dir::Right, h), Dir::Right);
    EXPECT_EQ(chooseView(5.1 * kDeg, Dir::Right, h), Dir::Left);
    EXPECT_TRUE(chooseBack(kPi / 2 + 4.9 * kDeg, true, h));
    EXPECT_FALSE(chooseBack(kPi / 2 + 5.1 * kDeg, true, h));
    EXPECT_FALSE(chooseBack(kPi / 2 - 4.9 * kDeg, false, h));
    EXPECT_TRUE(chooseBack(kPi / 2 - 5.1 * kDeg, false, h));
    EXPECT_TRUE(chooseBack(3 * kPi / 2 - 4.9 * kDeg, true, h));
    EXPECT_TRUE(chooseBack(3 * kPi / 2 + 5.1 * kDeg, false, h));
}

// R1: theta is equivariant to skeleton yaw and camera orbit, invariant to height and to a
// common translation.
TEST(Retarget, ThetaEquivariance) {
    Fixture fx;
    Options opt;
    opt.exact = true;
    for (int i = 0; i < 36; ++i) {
        const double phi = i * 17 * kDeg;
        {
            Retargeter rt(fx.figure, opt);
            const PosePoints pose =
                testing::yawed(testing::tPose(), phi, testing::tPose()[at(Joint::Hip)]);
            const Frame f = stepPose(rt, fx.binding, pose, orbitCamera(rt, fx.binding, pose, 0));
            EXPECT_NEAR(circularDiff(f.theta, kPi + phi), 0, 1e-9) << "skeleton yaw " << phi;
        }
        {
            Retargeter rt(fx.figure, opt);
            const PosePoints pose = testing::tPose();
            const Frame f = stepPose(rt, fx.binding, pose, orbitCamera(rt, fx.binding, pose, phi));
            EXPECT_NEAR(circularDiff(f.theta, kPi - phi), 0, 1e-9) << "camera orbit " << phi;
            Retargeter high(fx.figure, opt);
            const Frame g =
                stepPose(high, fx.binding, pose, orbitCamera(high, fx.binding, pose, phi, 7.5));
            EXPECT_NEAR(circularDiff(g.theta, f.theta), 0, 1e-12) << "camera height";
            // Everything moved together: start point, skeleton and camera.
            const dvec3 t(3.5, 0, -2.25);
            Retargeter moved(fx.figure, opt);
            moved.reset(t);
            const PosePoints mp = testing::translated(pose, t);
            const Frame h =
                stepPose(moved, fx.binding, mp, orbitCamera(moved, fx.binding, mp, phi));
            EXPECT_NEAR(circularDiff(h.theta, f.theta), 0, 1e-12) << "common translation";
            for (int j = 0; j < kJointCount; ++j) {
                EXPECT_NEAR(glm::length(h.joints[static_cast<std::size_t>(j)] -
                                        f.joints[static_cast<std::size_t>(j)]),
                            0, 1e-9);
            }
        }
    }
}

// R2: the character plane is vertical, unit and faces the camera.
TEST(Retarget, CharacterPlaneFacesTheCamera) {
    Fixture fx;
    Retargeter rt(fx.figure);
    testing::Random rng(3);
    const auto motion = randomMotion(5, 200);
    for (const auto& pose : motion) {
        const dvec3 cam(rng.uniform(-6, 6), rng.uniform(0, 3), rng.uniform(-6, 6));
        const Frame f = stepPose(rt, fx.binding, pose, cam);
        EXPECT_NEAR(glm::length(f.normal), 1, 1e-12);
        EXPECT_NEAR(f.normal.y, 0, 1e-15);
        EXPECT_NEAR(glm::length(f.normal + f.rootView), 0, 1e-15);
        const dvec3 toCam = cam - f.root;
        EXPECT_NEAR(glm::dot(glm::normalize(dvec3(toCam.x, 0, toCam.z)), f.normal), 1, 1e-12);
        EXPECT_NEAR(glm::dot(glm::cross(f.s, f.up), f.normal), 1, 1e-12)
            << "(s, y, v_c) right-handed";
    }
}

// R3: a full orbit around a static pose switches the view twice and the mapping twice, at the
// predicted angles; with hysteresis and a jittery camera, exactly once per boundary crossing.
TEST(Retarget, FullOrbitSwitchesTwiceEach) {
    Fixture fx;
    for (const bool exact : {true, false}) {
        Options opt;
        opt.exact = exact;
        Retargeter rt(fx.figure, opt);
        const PosePoints pose = testing::tPose();
        int viewSwitches = 0, flips = 0;
        Frame prev;
        for (int i = 0; i <= 3800; ++i) {
            // Orbit 380 degrees (theta goes pi -> -pi - 20 deg) with a +-3 degree wobble.
            const double wobble = exact ? 0.0 : 3 * kDeg * std::sin(i * 0.9);
            const double yaw = 2 * kPi * i / 3600.0 + wobble;
            const Frame f = stepPose(rt, fx.binding, pose, orbitCamera(rt, fx.binding, pose, yaw));
            if (exact) {
                EXPECT_EQ(f.view == Dir::Left, leftViewExact(f.theta));
                EXPECT_EQ(f.back, backFacingExact(f.theta));
                EXPECT_EQ(f.swapped, f.back);
            }
            if (i > 0) {
                if (f.view != prev.view) {
                    ++viewSwitches;
                    if (exact) {
                        const double d = std::min(std::abs(circularDiff(f.theta, 0)),
                                                  std::abs(circularDiff(f.theta, kPi)));
                        EXPECT_LT(d, 0.2 * kDeg) << "view switch at theta " << f.theta;
                    }
                }
                if (f.swapped != prev.swapped) {
                    ++flips;
                    if (exact) {
                        const double d = std::min(std::abs(circularDiff(f.theta, kPi / 2)),
                                                  std::abs(circularDiff(f.theta, 3 * kPi / 2)));
                        EXPECT_LT(d, 0.2 * kDeg) << "mapping flip at theta " << f.theta;
                    }
                    EXPECT_EQ(f.driver[at(Limb::LeftArm)],
                              f.swapped ? Limb::LeftArm : Limb::RightArm);
                }
            }
            prev = f;
        }
        // theta starts on the view boundary pi, crosses pi/2, 0, 3 pi/2 and pi, ending 20
        // degrees past pi.
        EXPECT_EQ(flips, 2) << (exact ? "exact" : "hysteresis");
        EXPECT_EQ(viewSwitches, 2) << (exact ? "exact" : "hysteresis");
    }
}

TEST(Retarget, HysteresisStopsFlickerFacingTheCamera) {
    Fixture fx;
    for (const bool exact : {true, false}) {
        Options opt;
        opt.exact = exact;
        Retargeter rt(fx.figure, opt);
        int switches = 0;
        Dir prev = Dir::Left;
        for (int i = 0; i < 600; ++i) {
            const PosePoints pose = testing::yawed(testing::tPose(), 4 * kDeg * std::sin(i * 0.1),
                                                   testing::tPose()[at(Joint::Hip)]);
            const Frame f = stepPose(rt, fx.binding, pose, orbitCamera(rt, fx.binding, pose, 0));
            switches += i > 0 && f.view != prev ? 1 : 0;
            prev = f.view;
        }
        if (exact) {
            EXPECT_GT(switches, 10);
        } else {
            EXPECT_EQ(switches, 0);
        }
    }
}

// R4: the skeleton arm on the screen's right drives the drawing-right arm.
TEST(Retarget, ScreenSideConsistency) {
    Fixture fx;
    Options opt;
    opt.exact = true;
    for (int i = 0; i < 360; ++i) {
        const double theta = i * kDeg + 0.5 * kDeg;
        if (std::abs(circularDiff(theta, kPi / 2)) <= kDeg ||
            std::abs(circularDiff(theta, 3 * kPi / 2)) <= kDeg) {
            continue;
        }
        Retargeter rt(fx.figure, opt);
        const PosePoints pose =
            testing::yawed(testing::tPose(), theta - kPi, testing::tPose()[at(Joint::Hip)]);
        const Frame f = stepPose(rt, fx.binding, pose, orbitCamera(rt, fx.binding, pose, 0));
        ASSERT_NEAR(circularDiff(f.theta, theta), 0, 1e-9);
        const Limb dr = f.driver[at(Limb::RightArm)], dl = f.driver[at(Limb::LeftArm)];
        const Joint shDr = dr == Limb::LeftArm ? Joint::LeftShoulder : Joint::RightShoulder;
        const Joint shDl = dl == Limb::LeftArm ? Joint::LeftShoulder : Joint::RightShoulder;
        EXPECT_GT(glm::dot(pose[at(shDr)], f.s), glm::dot(pose[at(shDl)], f.s))
            << "theta " << theta;
    }
    // Raising the skeleton's left arm raises the drawing-right arm facing the camera and the
    // drawing-left arm from behind.
    PosePoints raised = testing::tPose();
    testing::setChain(raised, Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftHand, {0.2, 1, 0},
                      0.3, {0.1, 1, 0}, 0.27);
    const auto drawnHandY = [&](const Frame& f, Limb drawingSide) {
        const auto& limbs = fx.figure.view(f.view).limbs;
        return f.joints[at(limbs[static_cast<std::size_t>(drawingSide)][2])].y;
    };
    for (const double theta : {kPi, 0.0}) {
        Retargeter rt(fx.figure, opt);
        const PosePoints pose = testing::yawed(raised, theta - kPi, raised[at(Joint::Hip)]);
        const Frame f = stepPose(rt, fx.binding, pose, orbitCamera(rt, fx.binding, pose, 0));
        const Limb up = theta == kPi ? Limb::RightArm : Limb::LeftArm;
        const Limb down = theta == kPi ? Limb::LeftArm : Limb::RightArm;
        EXPECT_GT(drawnHandY(f, up), drawnHandY(f, down) + 100) << "theta " << theta;
    }
}

// R5 and R6 (limbs and trunk) on a random smooth turning motion seen by an orbiting camera.
TEST(Retarget, BonesKeepTheirLengthsAndFollowTheProjectedDirection) {
    Fixture fx;
    for (const bool single : {false, true}) {
        Options opt;
        opt.singlePlane = single;
        Retargeter rt(fx.figure, opt);
        const auto motion = randomMotion(17, 900);
        int checked = 0, trunkChecked = 0;
        for (std::size_t i = 0; i < motion.size(); ++i) {
            const PosePoints& pose = motion[i];
            const dvec3 cam = orbitCamera(rt, fx.binding, pose, 0.3 * static_cast<double>(i) / 60);
            const Frame f = stepPose(rt, fx.binding, pose, cam);
            const FigureView& fv = fx.figure.view(f.view);
            // The angle between a drawn bone and the projection of its skeleton bone, rad.
            const auto angleTo = [](const dvec2& proj, const dvec2& c) {
                return std::atan2(proj.x * c.y - proj.y * c.x, glm::dot(proj, c));
            };
            // R6 for the trunk (spec 3.5): hip->torso follows Hips -> Spine top, torso->neck
            // follows Hips -> Neck (the predecessor's mapping, not Spine top -> Neck), both
            // projected on the character plane (s, y), s = r x y with r camera -> root, made here
            // from the camera rather than taken from the frame.
            const dvec3 toRoot = f.root - cam;
            const dvec3 r = glm::normalize(dvec3(toRoot.x, 0, toRoot.z));
            const dvec3 up(0, 1, 0);
            const dvec3 sx = glm::normalize(glm::cross(r, up));
            EXPECT_NEAR(glm::length(f.s - sx), 0, 1e-12);
            const std::array<std::array<Joint, 4>, 2> trunkBones{{
                {Joint::Hip, Joint::Torso, Joint::Hip, Joint::Torso},  // drawn a->b, skeleton a->b
                {Joint::Torso, Joint::Neck, Joint::Hip, Joint::Neck},
            }};
            for (const auto& [drawnA, drawnB, skelA, skelB] : trunkBones) {
                const dvec3 v = pose[at(skelB)] - pose[at(skelA)];
                const dvec2 proj(glm::dot(v, sx), glm::dot(v, up));
                if (glm::length(proj) < 1e-3 * glm::length(v)) {
                    continue;  // the angle guard keeps the previous angle
                }
                const dvec2 c = f.joints[at(drawnB)] - f.joints[at(drawnA)];
                EXPECT_LT(std::abs(angleTo(proj, c)), 1e-9)
                    << "trunk bone " << name(drawnB) << " frame " << i;
                ++trunkChecked;
            }
            for (int j = 1; j < kJointCount; ++j) {
                const auto ju = static_cast<std::size_t>(j);
                const auto p = static_cast<std::size_t>(kJointParent[ju]);
                EXPECT_NEAR(glm::length(f.joints[ju] - f.joints[p]), fv.boneLength[ju],
                            1e-9 * (1 + fv.boneLength[ju]))
                    << "bone " << name(static_cast<Joint>(j)) << " frame " << i;
            }
            // R6: each driven limb bone points along the projection of its skeleton bone.
            for (std::size_t x = 0; x < kLimbCount; ++x) {
                const auto& drawn = fv.limbs[x];
                const std::size_t y = at(f.driver[x]);
                static constexpr std::array<std::array<Joint, 3>, 4> skel{{
                    {Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftHand},
                    {Joint::RightShoulder, Joint::RightElbow, Joint::RightHand},
                    {Joint::LeftHip, Joint::LeftKnee, Joint::LeftFoot},
                    {Joint::RightHip, Joint::RightKnee, Joint::RightFoot},
                }};
                const PlaneBasis b = planeBasis(f.normal, f.s, f.limbNormal[x]);
                if (single) {
                    EXPECT_EQ(f.limbNormal[x], f.normal);
                }
                for (int k = 1; k <= 2; ++k) {
                    const auto ku = static_cast<std::size_t>(k);
                    const dvec3 v = pose[at(skel[y][ku])] - pose[at(skel[y][ku - 1])];
                    const dvec2 proj(glm::dot(v, b.e1), glm::dot(v, b.e2));
                    if (glm::length(proj) <= 1e-3 * glm::length(v)) {
                        continue;
                    }
                    const dvec2 c = f.joints[at(drawn[ku])] - f.joints[at(drawn[ku - 1])];
                    EXPECT_LT(std::abs(angleTo(proj, c)), 1e-9);
                    ++checked;
                }
            }
        }
        EXPECT_GT(checked, 6000);
        EXPECT_GT(trunkChecked, 1700) << "the trunk stands upright: the guard hardly ever holds";
    }
}

TEST(Retarget, InPlaneSkeletonKeepsItsAngles) {
    // R6: n = v_c and a skeleton in the character plane: the 2D angles are the 3D ones.
    Fixture fx;
    Options opt;
    opt.singlePlane = true;
    Retargeter rt(fx.figure, opt);
    PosePoints p = testing::tPose();
    testing::setChain(p, Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftHand, {1, 0.7, 0}, 0.3,
                      {0.2, 1, 0}, 0.27);
    testing::setChain(p, Joint::RightHip, Joint::RightKnee, Joint::RightFoot, {-0.4, -1, 0}, 0.45,
                      {0.3, -1, 0}, 0.42);
    p[at(Joint::Torso)] = p[at(Joint::Hip)] + dvec3(0.1, 0.45, 0);
    const Frame f = stepPose(rt, fx.binding, p, orbitCamera(rt, fx.binding, p, 0));
    const auto& limbs = fx.figure.view(f.view).limbs;
    const auto check = [&](Joint drawnA, Joint drawnB, Joint skelA, Joint skelB) {
        const dvec2 c = f.joints[at(drawnB)] - f.joints[at(drawnA)];
        const dvec3 v = p[at(skelB)] - p[at(skelA)];
        EXPECT_NEAR(std::atan2(c.y, c.x), std::atan2(v.y, v.x), 1e-12);
    };
    // Facing the camera, skeleton left drives drawing-right.
    check(limbs[1][0], limbs[1][1], Joint::LeftShoulder, Joint::LeftElbow);
    check(limbs[1][1], limbs[1][2], Joint::LeftElbow, Joint::LeftHand);
    check(limbs[2][0], limbs[2][1], Joint::RightHip, Joint::RightKnee);
    check(limbs[2][1], limbs[2][2], Joint::RightKnee, Joint::RightFoot);
    check(Joint::Hip, Joint::Torso, Joint::Hip, Joint::Torso);
}

// R7: the root follows the skeleton's root displacement scaled by k = L_char / L_skel.
TEST(Retarget, RootFollowsScaledRootVelocity) {
    Fixture fx;
    Retargeter rt(fx.figure);
    rt.reset({1, 0, 2});
    const double kappa = 1.0 / fx.figure.heightPx;
    const double k = kappa * fx.figure.legLengthPx / fx.binding.skeletonLegLength;
    Frame prev;
    for (int i = 0; i < 300; ++i) {
        const double t = i / 60.0;
        const PosePoints pose = testing::translated(
            testing::tPose(), {0.9 * t, 0.03 * std::sin(10 * t), 0.2 * std::sin(t)});
        const Frame f = stepPose(rt, fx.binding, pose, {0, 1, 6});
        EXPECT_DOUBLE_EQ(f.legRatio, k);
        if (i == 0) {
            EXPECT_NEAR(glm::length(f.root - dvec3(1, kappa * fx.figure.groundPx, 2)), 0, 1e-15)
                << "the lowest mask pixel touches the ground";
        } else {
            const dvec3 expected =
                k *
                (pose[at(Joint::Hip)] -
                 testing::translated(testing::tPose(),
                                     {0.9 * (t - 1 / 60.0), 0.03 * std::sin(10 * (t - 1 / 60.0)),
                                      0.2 * std::sin(t - 1 / 60.0)})[at(Joint::Hip)]);
            EXPECT_NEAR(glm::length(f.root - prev.root - expected), 0, 1e-12);
        }
        prev = f;
    }
    // A new clip starts where the character stands.
    rt.restartMotion();
    const Frame g = stepPose(rt, fx.binding, testing::tPose(), {0, 1, 6});
    EXPECT_EQ(g.root, prev.root);
}

// R8: each foot's side follows its knee, with the dead-band in production.
TEST(Retarget, FeetFollowTheKnee) {
    const FeetKey variants[4] = {{Dir::Left, Dir::Left},
                                 {Dir::Left, Dir::Right},
                                 {Dir::Right, Dir::Left},
                                 {Dir::Right, Dir::Right}};
    const Figure figure = testing::testFigure(variants);
    const ClipBinding binding = *bindClip(testing::clipFrom({testing::tPose()}));
    for (const bool exact : {true, false}) {
        Options opt;
        opt.exact = exact;
        opt.singlePlane = true;
        Retargeter rt(figure, opt);
        const double eps = exact ? 0 : std::sin(5 * kDeg);
        Dir prevSide[2] = {Dir::None, Dir::None};
        for (int i = 0; i < 400; ++i) {
            // Profile view (camera on +X): the legs bend forward and backward in the plane.
            const double b1 = 0.6 * std::sin(i * 0.05), b2 = 0.5 * std::sin(i * 0.031 + 1);
            PosePoints p = testing::tPose();
            testing::setChain(p, Joint::LeftHip, Joint::LeftKnee, Joint::LeftFoot,
                              {0, -1, std::sin(b1)}, 0.45, {0, -1, -std::sin(b1) * 0.3}, 0.42);
            testing::setChain(p, Joint::RightHip, Joint::RightKnee, Joint::RightFoot,
                              {0, -1, std::sin(b2)}, 0.45, {0, -1, -std::sin(b2)}, 0.42);
            const Frame f = stepPose(rt, binding, p, orbitCamera(rt, binding, p, kPi / 2));
            const auto& limbs = figure.view(f.view).limbs;
            for (std::size_t side = 0; side < 2; ++side) {
                const auto& leg = limbs[side == 0 ? 2 : 3];
                const dvec2 h = f.joints[at(leg[0])], kn = f.joints[at(leg[1])],
                            an = f.joints[at(leg[2])];
                const double sigma = (an - h).x * (kn - h).y - (an - h).y * (kn - h).x;
                const double scale = glm::length(an - h) * glm::length(kn - h);
                Dir expected = prevSide[side];
                if (sigma > eps * scale) {
                    expected = Dir::Right;
                } else if (sigma < -eps * scale) {
                    expected = Dir::Left;
                } else if (i == 0) {
                    expected = f.view;
                }
                EXPECT_EQ(f.feet[side], expected) << "frame " << i << " side " << side;
                prevSide[side] = f.feet[side];
            }
            const FeetKey& key = figure.view(f.view).variants[static_cast<std::size_t>(f.variant)];
            EXPECT_EQ(key.dl, f.feet[0]);
            EXPECT_EQ(key.dr, f.feet[1]);
        }
    }
}

// R9: mirroring the motion across span(r, y) (names swapped) mirrors theta and the drawing.
TEST(Retarget, MirrorMetamorphic) {
    Fixture fx;
    Options opt;
    opt.exact = true;
    Retargeter a(fx.figure, opt), b(fx.figure, opt);
    const auto motion = randomMotion(23, 600);
    const dvec3 camera(0, 1.2, 5);  // r = -Z: the mirror plane x = 0 contains r and y
    const auto swapJoint = [](std::size_t j) {
        const Joint sw[kJointCount] = {
            Joint::Root,         Joint::Hip,       Joint::Torso,     Joint::Neck,
            Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftHand,  Joint::RightShoulder,
            Joint::RightElbow,   Joint::RightHand, Joint::LeftHip,   Joint::LeftKnee,
            Joint::LeftFoot,     Joint::RightHip,  Joint::RightKnee, Joint::RightFoot};
        return at(sw[j]);
    };
    int sideFrames = 0;
    for (std::size_t i = 0; i < motion.size(); ++i) {
        const Frame f = stepPose(a, fx.binding, motion[i], camera);
        const Frame g = stepPose(b, fx.binding, testing::mirroredX(motion[i]), camera);
        EXPECT_NEAR(circularDiff(g.theta, 2 * kPi - f.theta), 0, 1e-9);
        if (std::abs(circularDiff(f.theta, 0)) > 1e-6 &&
            std::abs(circularDiff(f.theta, kPi)) > 1e-6) {
            EXPECT_NE(f.view, g.view);
            ++sideFrames;
        }
        EXPECT_EQ(f.back, g.back);
        for (std::size_t j = 0; j < kJointCount; ++j) {
            const dvec2 m = g.joints[swapJoint(j)];
            EXPECT_NEAR(m.x, -f.joints[j].x, 1e-7) << "frame " << i << " joint " << j;
            EXPECT_NEAR(m.y, f.joints[j].y, 1e-7) << "frame " << i << " joint " << j;
        }
    }
    EXPECT_GT(sideFrames, 500);
}

// R10: static input settles within 3 frames; identical input gives identical output.
TEST(Retarget, StaticPoseSettlesAndRunsAreBitwiseIdentical) {
    Fixture fx;
    PosePoints bentInPlane = testing::tPose();  // elbow bent in the character plane: early-out
    testing::setChain(bentInPlane, Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftHand,
                      {1, 0, 0}, 0.3, {0, 1, 0}, 0.27);
    PosePoints bentSlightly = testing::tPose();  // bend toward the camera below w*
    testing::setChain(bentSlightly, Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftHand,
                      {1, 0, 0}, 0.3, {1, 0, 0.6}, 0.27);
    for (const PosePoints& pose : {testing::tPose(), bentInPlane, bentSlightly}) {
        Retargeter rt(fx.figure);
        const dvec3 cam = orbitCamera(rt, fx.binding, pose, 0.4);
        std::vector<Frame> frames;
        for (int i = 0; i < 8; ++i) {
            frames.push_back(stepPose(rt, fx.binding, pose, cam));
        }
        for (std::size_t i = 3; i < frames.size(); ++i) {
            for (std::size_t y = 0; y < kLimbCount; ++y) {
                EXPECT_LT(glm::length(frames[i].plane[y].n - frames[i - 1].plane[y].n), 1e-9);
            }
            EXPECT_EQ(frames[i].joints, frames[i - 1].joints);
            EXPECT_EQ(frames[i].view, frames[i - 1].view);
            EXPECT_EQ(frames[i].variant, frames[i - 1].variant);
        }
    }
    // Bitwise determinism on a generic motion.
    const auto motion = randomMotion(31, 400);
    Retargeter a(fx.figure), b(fx.figure);
    for (std::size_t i = 0; i < motion.size(); ++i) {
        const double yaw = 0.7 * static_cast<double>(i) / 60;
        const Frame f =
            stepPose(a, fx.binding, motion[i], orbitCamera(a, fx.binding, motion[i], yaw));
        const Frame g =
            stepPose(b, fx.binding, motion[i], orbitCamera(b, fx.binding, motion[i], yaw));
        ASSERT_EQ(f.joints, g.joints);
        ASSERT_EQ(f.theta, g.theta);
        for (std::size_t y = 0; y < kLimbCount; ++y) {
            ASSERT_EQ(f.plane[y].n, g.plane[y].n);
        }
    }
}

// An elbow bent past the escape threshold: the optimum with v_p = n_prev is a proximal-point
// iteration, so n converges geometrically rather than within 3 frames (reported, see report).
TEST(Retarget, EscapedStaticPoseConvergesGeometrically) {
    Fixture fx;
    PosePoints pose = testing::tPose();
    testing::setChain(pose, Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftHand, {1, 0, 0}, 0.3,
                      {0, 0, 1}, 0.27);  // forearm toward the camera: bend 90 degrees
    Retargeter rt(fx.figure);
    const dvec3 cam = orbitCamera(rt, fx.binding, pose, 0);
    double prevStep = 1;
    int settled = -1;
    dvec3 prevN(0.0);
    for (int i = 0; i < 200 && settled < 0; ++i) {
        const Frame f = stepPose(rt, fx.binding, pose, cam);
        const dvec3 n = f.plane[at(Limb::LeftArm)].n;
        if (i > 0) {
            const double stepLen = glm::length(n - prevN);
            EXPECT_LE(stepLen, prevStep + 1e-12) << "monotone convergence, frame " << i;
            prevStep = stepLen;
            if (stepLen < 1e-9) {
                settled = i;
            }
        }
        EXPECT_GT(sphereDistance(n, f.normal), i > 0 ? 0.1 : 0.0) << "it escaped";
        prevN = n;
    }
    EXPECT_GT(settled, 0);
    RecordProperty("settled_after_frames", settled);
}

// The planes are carried with the character plane: a camera swinging round a still pose at
// 150 degrees per second (faster than the turn limit) leaves each limb's plane where it sits
// relative to the view, as with a still camera, instead of dragging behind.
TEST(Retarget, PlanesTurnWithTheCamera) {
    Fixture fx;
    PosePoints pose = testing::tPose();
    testing::setChain(pose, Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftHand, {1, 0, 0}, 0.3,
                      {0.3, 0, 1}, 0.27);  // forearm toward the camera: an escaped plane
    // The pose turns with the camera, so the view of it stays the same.
    Retargeter still(fx.figure);
    Retargeter swung(fx.figure);
    double maxDiff = 0;
    for (int i = 0; i < 240; ++i) {
        const double yaw = i < 60 ? 0.0 : 150 * kDeg * (i - 60) / 60.0;
        const PosePoints turned = testing::yawed(pose, yaw, pose[at(Joint::Hip)]);
        const Frame a = stepPose(still, fx.binding, pose, orbitCamera(still, fx.binding, pose, 0));
        const Frame b =
            stepPose(swung, fx.binding, turned, orbitCamera(swung, fx.binding, turned, yaw));
        const dvec3 na = a.plane[at(Limb::LeftArm)].n, nb = b.plane[at(Limb::LeftArm)].n;
        EXPECT_GT(glm::dot(nb, b.normal), 0.0) << "frame " << i;
        const double da = sphereDistance(na, a.normal), db = sphereDistance(nb, b.normal);
        maxDiff = std::max(maxDiff, std::abs(da - db));
        for (const Joint j : {Joint::LeftElbow, Joint::LeftHand}) {
            EXPECT_NEAR(glm::length(a.joints[at(j)] - b.joints[at(j)]), 0, 1e-6)
                << "frame " << i << ": the same drawing for the same view";
        }
    }
    EXPECT_LT(maxDiff, 1e-9);
}

// Spec 3.10's group depths, m toward the camera, by Group, computed from the pose alone:
// z_j = (X_j - X_Hips) . v_c; z_Trunk = 0; an arm group takes the hand of the skeleton arm
// mapped to it, a leg group the foot, with the mapping of spec 3.4 (facing the camera, `back`
// false: skeleton left -> drawing-right; from behind: skeleton left -> drawing-left).
std::array<double, kGroupCount> groupDepths(const PosePoints& pose, const dvec3& vc, bool back) {
    const auto z = [&](Joint j) {
        return glm::dot(pose[at(j)] - pose[at(Joint::Hip)], vc);
    };
    const Joint footDl = back ? Joint::LeftFoot : Joint::RightFoot;
    const Joint footDr = back ? Joint::RightFoot : Joint::LeftFoot;
    const Joint handDl = back ? Joint::LeftHand : Joint::RightHand;
    const Joint handDr = back ? Joint::RightHand : Joint::LeftHand;
    return {0.0, z(footDl), z(footDr), z(handDl), z(handDr)};  // Trunk, LegDL, LegDR, ArmDL, ArmDR
}

// R13, group part: far to near by depth along v_c, ties in the fixed order. The depths are made
// here from the pose and the camera (v_c points from the root to the camera), so a wrong joint,
// normal or limb mapping in the retargeter's own depths cannot go unseen.
TEST(Retarget, GroupOrderFollowsDepth) {
    Fixture fx;
    Retargeter rt(fx.figure);
    const auto motion = randomMotion(41, 600);
    int backFrames = 0, frontFrames = 0;
    for (std::size_t i = 0; i < motion.size(); ++i) {
        const double yaw = 1.1 * static_cast<double>(i) / 60;
        const Frame f =
            stepPose(rt, fx.binding, motion[i], orbitCamera(rt, fx.binding, motion[i], yaw));
        const dvec3 vc(std::sin(yaw), 0, std::cos(yaw));  // orbitCamera's ground direction
        // Hysteresis keeps B for 5 degrees past a boundary: away from them B is the spec's.
        const double off = std::min(std::abs(circularDiff(f.theta, kPi / 2)),
                                    std::abs(circularDiff(f.theta, 3 * kPi / 2)));
        if (off > 6 * kDeg) {
            EXPECT_EQ(f.back, backFacingExact(f.theta)) << "frame " << i;
        }
        (f.back ? backFrames : frontFrames) += 1;
        const auto depth = groupDepths(motion[i], vc, f.back);
        for (std::size_t g = 0; g < kGroupCount; ++g) {
            EXPECT_NEAR(f.order.depth[g], depth[g], 1e-12) << "group " << g << " frame " << i;
        }
        std::array<int, kGroupCount> pos{};
        for (int k = 0; k < kGroupCount; ++k) {
            pos[static_cast<std::size_t>(f.order.groups[static_cast<std::size_t>(k)])] = k;
        }
        for (std::size_t a = 0; a < kGroupCount; ++a) {
            for (std::size_t b = 0; b < kGroupCount; ++b) {
                if (std::abs(depth[a] - depth[b]) > 1e-6) {
                    EXPECT_EQ(pos[a] < pos[b], depth[a] < depth[b]);
                }
            }
        }
        for (int g = 1; g < kGroupCount; ++g) {
            const Limb x = groupLimb(static_cast<Group>(g));
            const double z = depth[static_cast<std::size_t>(g)];
            if (std::abs(z) > 1e-9) {
                EXPECT_EQ(f.order.proximalFirst[at(x)], z >= 0);
            }
        }
    }
    EXPECT_GT(backFrames, 100) << "the orbit sees the back";
    EXPECT_GT(frontFrames, 100) << "and the front";
    // A T-pose facing the camera has every depth 0: the fixed order.
    Retargeter flat(fx.figure);
    const PosePoints pose = testing::tPose();
    const Frame f = stepPose(flat, fx.binding, pose, orbitCamera(flat, fx.binding, pose, 0));
    const std::array<Group, kGroupCount> fixed{Group::Trunk, Group::LegDL, Group::LegDR,
                                               Group::ArmDL, Group::ArmDR};
    EXPECT_EQ(f.order.groups, fixed);
    // The arm reaching toward the camera is drawn last.
    PosePoints reach = testing::tPose();
    testing::setChain(reach, Joint::RightShoulder, Joint::RightElbow, Joint::RightHand, {0, 0, 1},
                      0.3, {0, 0, 1}, 0.27);
    Retargeter r2(fx.figure);
    const Frame g = stepPose(r2, fx.binding, reach, orbitCamera(r2, fx.binding, reach, 0));
    EXPECT_EQ(g.order.groups[kGroupCount - 1], Group::ArmDL) << "skeleton right -> drawing-left";
}

TEST(Retarget, NoViewDependenceKeepsTheFrontalPlane) {
    Fixture fx;
    Options opt;
    opt.viewDependent = false;
    Retargeter rt(fx.figure, opt);
    const PosePoints pose = testing::tPose();
    for (int i = 0; i < 360; i += 5) {
        const Frame f = stepPose(rt, fx.binding, pose, orbitCamera(rt, fx.binding, pose, i * kDeg));
        EXPECT_NEAR(glm::length(f.normal - dvec3(0, 0, 1)), 0, 1e-15);
        EXPECT_EQ(f.view, Dir::Left);
        EXPECT_FALSE(f.back);
        EXPECT_FALSE(f.swapped);
        EXPECT_EQ(f.driver[at(Limb::LeftArm)], Limb::RightArm);
        EXPECT_NEAR(circularDiff(f.theta, kPi - i * kDeg), 0, 1e-9) << "theta is still reported";
    }
}

TEST(Retarget, BadInputIsRefusedAndLeavesTheStateAlone) {
    Fixture fx;
    Retargeter a(fx.figure), b(fx.figure);
    const auto motion = randomMotion(51, 50);
    for (std::size_t i = 0; i < motion.size(); ++i) {
        if (i == 20) {
            PosePoints bad = motion[i];
            bad[at(Joint::LeftHand)].x = std::nan("");
            Frame junk;
            const Status st = a.step(fx.binding, bad, bad[at(Joint::Hip)], {0, 1, 4}, junk);
            ASSERT_FALSE(st);
            EXPECT_NE(st.error().message.find("non-finite"), std::string::npos);
            ASSERT_FALSE(a.step(fx.binding, motion[i], motion[i][at(Joint::Hip)],
                                {std::nan(""), 1, 4}, junk));
        }
        const Frame f = stepPose(a, fx.binding, motion[i], {0, 1, 4});
        const Frame g = stepPose(b, fx.binding, motion[i], {0, 1, 4});
        ASSERT_EQ(f.joints, g.joints);
    }
    // A camera straight above the character keeps the previous view direction.
    Retargeter c(fx.figure);
    const PosePoints pose = testing::tPose();
    const Frame f = stepPose(c, fx.binding, pose, orbitCamera(c, fx.binding, pose, 0.5));
    const Frame g = stepPose(c, fx.binding, pose,
                             c.predictRoot(fx.binding, pose[at(Joint::Hip)]) + dvec3(0, 3, 0));
    EXPECT_EQ(f.rootView, g.rootView);
    EXPECT_EQ(f.theta, g.theta);
}

TEST(Figure, RefusesBrokenFigures) {
    const FeetKey one[1] = {FeetKey{}};
    ViewSpec v;
    v.rest = testing::figureRest();
    v.limbs = testing::frontLimbs();
    v.variants = one;
    ASSERT_TRUE(makeFigure(v, v, 400, 170, 200));
    const auto expectError = [&](const ViewSpec& bad, double h, double leg, const char* what) {
        const auto r = makeFigure(v, bad, h, leg, 200);
        ASSERT_FALSE(r) << what;
        EXPECT_NE(r.error().message.find(what), std::string::npos) << r.error().message;
    };
    ViewSpec bad = v;
    bad.rest[at(Joint::LeftKnee)].x = std::nan("");
    expectError(bad, 400, 170, "left_knee is not finite");
    bad = v;
    bad.limbs[1] = bad.limbs[0];
    expectError(bad, 400, 170, "arm chains");
    bad = v;
    bad.limbs[2] = {Joint::LeftHip, Joint::LeftFoot, Joint::LeftKnee};
    expectError(bad, 400, 170, "leg chains");
    bad = v;
    bad.rest[at(Joint::RightHand)] = bad.rest[at(Joint::RightElbow)];
    expectError(bad, 400, 170, "right_hand has length 0");
    const FeetKey three[3] = {{Dir::Left, Dir::None}, {Dir::Right, Dir::None}, {}};
    bad = v;
    bad.variants = three;
    expectError(bad, 400, 170, "variants but its oriented feet need");
    const FeetKey two[2] = {{Dir::Left, Dir::Left}, {Dir::Right, Dir::Left}};
    bad = v;
    bad.variants = two;
    expectError(bad, 400, 170, "need 4");
    bad = v;
    bad.variants = {};
    expectError(bad, 400, 170, "1 to 4 mesh variants");
    expectError(v, 0, 170, "height");
    expectError(v, 400, -1, "leg length");
}

TEST(ClipBinding, RefusesBrokenClips) {
    motion::Clip empty;
    EXPECT_FALSE(bindClip(empty));
    auto clip = testing::clipFrom({testing::tPose(), testing::tPose()});
    clip.points.pop_back();
    auto r = bindClip(clip);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("expected 36"), std::string::npos) << r.error().message;
    clip = testing::clipFrom({testing::tPose(), testing::tPose()});
    clip.points[20].y = std::numeric_limits<float>::infinity();
    r = bindClip(clip);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("point 2 of frame 1"), std::string::npos) << r.error().message;
    clip = testing::clipFrom({testing::tPose()});
    clip.frameTime = 0;
    EXPECT_FALSE(bindClip(clip));
    PosePoints flat = testing::tPose();
    for (auto& q : flat) {
        q = dvec3(0, 1, 0);
    }
    EXPECT_FALSE(bindClip(testing::clipFrom({flat})));
}

TEST(ClipBinding, MeasuresLegsTurnsToesAndLoops) {
    PosePoints a = testing::tPose();
    PosePoints b = testing::translated(a, {2, 0.1, -1});
    const auto binding = *bindClip(testing::clipFrom({a, b}, 0.5));
    EXPECT_NEAR(binding.skeletonLegLength, 0.45 + 0.42, 1e-6);
    EXPECT_EQ(binding.forwardSign, 1);
    EXPECT_NEAR(glm::length(binding.loopOffset - dvec3(2, 0, -1)), 0, 1e-6) << "ground-projected";
    EXPECT_DOUBLE_EQ(binding.duration, 0.5);
    // A skeleton whose shoulder labels are swapped gets its forward fixed by the toes.
    PosePoints swapped = a;
    std::swap(swapped[at(Joint::LeftShoulder)], swapped[at(Joint::RightShoulder)]);
    EXPECT_EQ(bindClip(testing::clipFrom({swapped}))->forwardSign, -1);
}

}  // namespace
}  // namespace puppet::retarget
