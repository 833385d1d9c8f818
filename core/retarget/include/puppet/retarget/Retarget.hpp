#pragma once

// View-dependent retargeting of a 3D skeleton onto a drawn figure (paper 3.3; spec 3, 4): per
// frame, from a sampled pose and a camera position, the character plane, the view angle, the view
// and limb mapping, the projection planes per limb, the 2D pose in character coordinates C, the
// feet sides with the mesh variant, and the render order of the body groups.
//
// Ownership: a Figure and a ClipBinding are shared read-only by many characters; a Retargeter is
// one character's small state (no heap memory of its own) and borrows its Figure for its whole
// lifetime. step() does not allocate.

#include <array>
#include <cstdint>
#include <span>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <puppet/base/Joints.hpp>
#include <puppet/base/Result.hpp>
#include <puppet/motion/Clip.hpp>
#include <puppet/retarget/Figure.hpp>
#include <puppet/retarget/ProjectionPlane.hpp>

namespace puppet::retarget {

inline constexpr double kDegree = 0.017453292519943295;
inline constexpr double kDisplayFrame = 1.0 / 60;  // s: one frame of the kiosk's display

struct Options {
    bool exact = false;                 // test mode: no hysteresis, no foot dead-band (spec 0, 3.4)
    bool singlePlane = false;           // ablation: every limb projected on the character plane
    bool viewDependent = true;          // false, ablation: the plane keeps the skeleton's frame-0
                                        // frontal orientation, Left view, front texture, no swap
    double hysteresis = 5 * kDegree;    // view and back-facing boundaries, rad
    double footDeadband = 5 * kDegree;  // epsilon = sin(this) of spec 3.6
    double figureHeightM = 1.0;         // kappa = figureHeightM / heightPx (m/px)
    PlaneParams planes;
};

// What a clip contributes, computed once per clip (spec 3.2, 3.3): shared by all characters.
struct ClipBinding {
    double skeletonLegLength = 0;  // L_skel, m, on frame 0
    double forwardSign = 1;        // -1 when the frontal-plane normal points against the toes
    glm::dvec3 root0{0.0};         // hips on frame 0, m
    glm::dvec3 loopOffset{0.0};    // ground-projected hips displacement over one loop, m
    double duration = 0;           // s
    double frameTime = 0;          // s
};
Result<ClipBinding> bindClip(const motion::Clip& clip);

enum class Group : std::uint8_t { Trunk, LegDL, LegDR, ArmDL, ArmDR };
inline constexpr int kGroupCount = 5;

// Limb groups: the drawing-side limb a group draws (Trunk has none).
constexpr Limb groupLimb(Group g) {
    return g == Group::LegDL   ? Limb::LeftLeg
           : g == Group::LegDR ? Limb::RightLeg
           : g == Group::ArmDL ? Limb::LeftArm
                               : Limb::RightArm;
}

// Spec 3.10: groups far to near, and inside a limb group which bone first.
struct RenderOrder {
    std::array<Group, kGroupCount> groups{Group::Trunk, Group::LegDL, Group::LegDR, Group::ArmDL,
                                          Group::ArmDR};
    std::array<double, kGroupCount> depth{};       // by Group, m toward the camera
    std::array<bool, kLimbCount> proximalFirst{};  // by drawing-side limb
};

struct Frame {
    std::uint64_t index = 0;  // steps since reset()
    double theta = 0;         // view angle, rad in [0, 2 pi)
    Dir view = Dir::Left;
    bool back = false;     // back texture, hide-on-back parts
    bool swapped = false;  // the limb mapping is swapped (back-facing)
    // Character plane (spec 3.2), world metres: a point c of C lies at root + kappa (c.x s + c.y
    // up).
    glm::dvec3 root{0.0};
    glm::dvec3 s{1.0, 0.0, 0.0};
    glm::dvec3 up{0.0, 1.0, 0.0};
    glm::dvec3 normal{0.0, 0.0, 1.0};              // v_c, toward the camera
    glm::dvec3 rootView{0.0, 0.0, -1.0};           // r, camera -> character, ground-projected
    glm::dvec3 forward{0.0, 0.0, 1.0};             // f, skeleton forward, ground-projected
    double kappa = 0;                              // m/px
    double legRatio = 0;                           // k = L_char / L_skel
    std::array<glm::dvec2, kJointCount> joints{};  // posed joints, C px of the chosen view
    std::array<Limb, kLimbCount> driver{};  // by drawing-side limb: the skeleton limb driving it
    std::array<glm::dvec3, kLimbCount> limbNormal{};  // by drawing-side limb: its plane normal
    std::array<PlaneSolution, kLimbCount> plane{};    // by skeleton limb
    std::array<Dir, 2> feet{Dir::Left, Dir::Left};    // drawing-left, drawing-right foot side
    int variant = 0;                                  // index into figure.view(view).variants
    RenderOrder order;
    std::array<double, motion::kClipPoints> depth{};  // (X_j - X_hips) . v_c, m
};

using Pose = std::span<const glm::dvec3, motion::kClipPoints>;

class Retargeter {
public:
    // Borrows `figure` (it must outlive this object).
    explicit Retargeter(const Figure& figure, const Options& options = {});

    // The next step is a first frame; `start` is the character's start point on the ground, m.
    void reset(const glm::dvec3& start = glm::dvec3(0.0));
    // Keeps position, view and plane history, but the next step moves the root by 0: call it
    // when a new clip starts playing.
    void restartMotion() { rootContinues_ = false; }

    // One frame: `pose` as sampled from the clip bound in `binding` (kClipPoints world points),
    // `rootUnwrapped` the hips position continued across loops (see ClipSampling.hpp), `camera`
    // the camera position, world metres, `dt` the seconds shown since the previous step (the
    // projection planes' turn limit, PlaneParams::turnRate; 0 turns it off for this step).
    // Fails without touching the state on non-finite input.
    Status step(const ClipBinding& binding, Pose pose, const glm::dvec3& rootUnwrapped,
                const glm::dvec3& camera, Frame& out, double dt = kDisplayFrame);

    // Where step() would put the character root for this root position (for cameras that
    // follow the character).
    glm::dvec3 predictRoot(const ClipBinding& binding, const glm::dvec3& rootUnwrapped) const;

    const Figure& figure() const { return *figure_; }
    const Options& options() const { return options_; }
    std::uint64_t frames() const { return index_; }

private:
    double kappa() const;

    const Figure* figure_;
    Options options_;
    // Per-character state (spec 3.11): small, fixed size.
    bool started_ = false;
    bool rootContinues_ = false;
    std::uint64_t index_ = 0;
    glm::dvec3 start_{0.0};
    glm::dvec3 root_{0.0};
    glm::dvec3 prevRootUnwrapped_{0.0};
    glm::dvec3 r_{0.0, 0.0, -1.0};
    glm::dvec3 f_{0.0, 0.0, 1.0};
    glm::dvec3 fixedNormal_{0.0, 0.0, 1.0};
    Dir view_ = Dir::Left;
    bool back_ = false;
    std::array<glm::dvec3, kLimbCount> n_{};       // by skeleton limb (spec 4.8)
    glm::dvec3 vc_{0.0, 0.0, 1.0};                 // the character-plane normal n_ was made for
    std::array<double, kJointCount> alphaPrev_{};  // by skeleton distal joint
    std::array<bool, kJointCount> hasAlphaPrev_{};
    std::array<Dir, 2> feet_{Dir::Left, Dir::Left};  // drawing-left, drawing-right foot
};

}  // namespace puppet::retarget
