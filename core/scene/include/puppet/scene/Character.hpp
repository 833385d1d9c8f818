#pragma once

// One character on the stage (spine-cpp's Skeleton): a small per-instance state over a shared
// CharacterModel and a shared clip. Each frame (spec 3.11): retarget -> choose the mesh variant
// -> two-step ARAP into a preallocated buffer -> part-region transforms riding on the deformed
// mesh -> triangles and parts in render order -> commands appended to a DrawList. Nothing is
// allocated per frame once the DrawList has warmed up.
//
// Ownership: borrows the model and the clip (and its binding); they must outlive the character.

#include <cstdint>
#include <span>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <puppet/base/Result.hpp>
#include <puppet/deform/Arap.hpp>
#include <puppet/motion/Clip.hpp>
#include <puppet/retarget/ClipSampling.hpp>
#include <puppet/retarget/Retarget.hpp>
#include <puppet/scene/CharacterModel.hpp>
#include <puppet/scene/DrawList.hpp>
#include <puppet/scene/Stage.hpp>

namespace puppet::scene {

// DrawCmd::id of a character's commands: body groups kBodyId + Group, parts partId + 1.
inline constexpr std::uint32_t kBodyId = 0x10000;

struct CharacterOptions {
    retarget::Options retarget;
    glm::dvec3 start{0.0};   // start point on the floor, world m
    double clipOffset = 0;   // s added to the stage time before sampling the clip
    double timeScale = 1.0;  // playback speed
};

// A part layer's state in the current frame (spec 3.9).
struct PartState {
    bool visible = true;
    glm::dmat3 map{1.0};               // M_k: rest C -> transformed rest C
    glm::dvec2 anchor{0.0};            // a_k' = M_k(a_k), rest C
    int triangle = -1;                 // rest triangle tau carrying the layer
    glm::dvec2 attach{0.0};            // D: the anchor on the deformed mesh, C
    double rotation = 0;               // R_tau: rotation of tau's deformation, rad
    glm::dmat2 linear{1.0};            // R_tau L_k
    int group = 0;                     // retarget::Group owning tau
    std::array<glm::dvec2, 4> quad{};  // layer texture corners, deformed C (textured layers)
};

class Character : public Actor {
public:
    // Allocates every per-frame buffer for the largest mesh of the model.
    Character(const CharacterModel& model, const CharacterOptions& options = {});

    // Plays `clip` from stage time `startSeconds` on; `binding` = retarget::bindClip(clip).
    void play(const motion::Clip& clip, const retarget::ClipBinding& binding,
              double startSeconds = 0);
    void reset();  // back to the start point, no history

    // Actor: samples the motion for `seconds` (camera-independent).
    Result<ActorPose> advance(double seconds) override;
    // Actor: update(frame.camera.position) then appendTo(out, frame.viewProjection).
    Status append(const FrameContext& frame, DrawList& out) override;
    const StoryPage* storyPage() const override;
    DrawSize drawSize() const override;

    // The per-frame pipeline for the pose of the last advance(), seen from `camera` (world m).
    Status update(const glm::dvec3& camera);
    // Appends this character's textures, one transform (C -> world -> clip), vertices, indices
    // and commands: body groups far to near, each followed by its parts (enclosed parts with a
    // stencil write of their reference first).
    Status appendTo(DrawList& out, const glm::mat4& viewProjection) const;

    const retarget::Frame& frame() const { return frame_; }
    std::span<const glm::dvec2> vertices() const {  // deformed mesh of the current variant, C
        return std::span<const glm::dvec2>(deformed_).first(vertexCount_);
    }
    std::span<const std::uint32_t> triangleOrder() const {  // its triangles in draw order
        return std::span<const std::uint32_t>(order_).first(triangleCount_);
    }
    // Offsets into triangleOrder() where each group (in frame().order.groups order) starts.
    const std::array<std::uint32_t, retarget::kGroupCount + 1>& groupStarts() const {
        return groupStart_;
    }
    std::span<const PartState> parts() const {
        return std::span<const PartState>(parts_).first(partCount_);
    }
    const rig::View& view() const { return model_->rig().view(frame_.view); }
    const rig::Variant& variant() const {
        return view().variants[static_cast<std::size_t>(frame_.variant)];
    }
    // Model matrix: C px -> world m (x = root + kappa (c.x s + c.y y)).
    glm::dmat4 modelMatrix() const;
    const CharacterModel& model() const { return *model_; }

private:
    void updateParts();

    const CharacterModel* model_;
    CharacterOptions options_;
    retarget::Retargeter retargeter_;
    const motion::Clip* clip_ = nullptr;
    const retarget::ClipBinding* binding_ = nullptr;
    double playStart_ = 0;
    retarget::SampledPose pose_;
    bool havePose_ = false;
    double poseSeconds_ = 0;     // stage time of the last advance()
    double steppedSeconds_ = 0;  // stage time of the pose the retargeter last stepped to
    retarget::Frame frame_;
    bool haveFrame_ = false;
    deform::ArapScratch scratch_;
    std::vector<glm::dvec2> targets_;   // ARAP handle targets
    std::vector<glm::dvec2> deformed_;  // #V of the largest variant
    std::vector<std::uint32_t> order_;  // #F of the largest variant
    std::size_t vertexCount_ = 0, triangleCount_ = 0;
    std::array<std::uint32_t, retarget::kGroupCount + 1> groupStart_{};
    std::vector<PartState> parts_;
    std::size_t partCount_ = 0;
    StoryPage page_;
    bool hasPage_ = false;
};

}  // namespace puppet::scene
