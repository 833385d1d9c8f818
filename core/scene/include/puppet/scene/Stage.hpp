#pragma once

// The stage: several characters at once, seen by one camera, in one of two modes.
// - Story mode (paper figure 8b): a fixed orthographic camera facing the page; each character
//   plays over its own page with the figure inpainted out.
// - Stage mode: a backdrop, a floor (y = 0), a soft contact shadow under each character and a
//   moving camera (fixed yaw, orbit or scripted path, optionally following the characters).
// Each frame the stage advances every actor, computes the camera, fills the draw list with its
// own layers, then asks each actor (far to near) to append its commands. After the first frame
// at a given character count, frame() allocates nothing.

#include <cstdint>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include <puppet/base/Result.hpp>
#include <puppet/scene/Camera.hpp>
#include <puppet/scene/DrawList.hpp>

namespace puppet::scene {

enum class StageMode { Story, Stage };

// What an actor needs to draw itself into this frame.
struct FrameContext {
    double seconds = 0;
    StageMode mode = StageMode::Stage;
    Camera camera;                   // world, m (its position is the retargeting's C(t))
    glm::mat4 viewProjection{1.0f};  // world -> clip; a command's transform is this times the
                                     // actor's model -> world matrix
    int width = 0;                   // viewport, px
    int height = 0;
};

// Where an actor stands after advance(): world, m.
struct ActorPose {
    glm::dvec3 root{0.0};  // the character's root; its ground projection carries the shadow
    double height = 1.0;   // figure height, m (scales the shadow)
    double lift = 0.0;     // lowest point above the floor, m (a jump fades the shadow)
};

// The page a story-mode actor plays on: its texture and the rectangle it covers on the world
// plane z = 0 (x right, y up, m). The texture's top row is at worldMax.y.
struct StoryPage {
    TextureRef texture;
    glm::dvec2 worldMin{0.0};
    glm::dvec2 worldMax{0.0};
};

// One thing on the stage that draws itself (a character; a test's hand-made figure).
class Actor {
public:
    virtual ~Actor() = default;
    // Everything that does not depend on the camera (motion, root), for the time `seconds`.
    virtual Result<ActorPose> advance(double seconds) = 0;
    // Appends this frame's commands (its textures, transforms, vertices, indices, commands).
    virtual Status append(const FrameContext& frame, DrawList& out) = 0;
    // Story mode: the page this actor plays on, or nullptr.
    virtual const StoryPage* storyPage() const { return nullptr; }
    // The most append() adds in a frame (the Stage reserves the sum of its actors').
    virtual DrawSize drawSize() const { return {}; }
};

struct StageOptions {
    StageMode mode = StageMode::Stage;
    CameraRig camera;
    bool transparent = false;  // no backdrop, floor or shadows; clear to alpha 0
    bool floor = true;
    bool shadows = true;
    glm::vec4 storySurround{0.32f, 0.33f, 0.35f, 1.0f};  // story mode, around the page; linear
    double followSeconds = 0.6;  // follow camera: time constant of the smoothing
    // false: an actor that fails fails the frame (a tool should stop). true (the kiosk): the
    // actor is left out of that frame, its partial commands undone, and failures() says why.
    bool skipFailingActors = false;
};

// An actor left out of the last frame (StageOptions::skipFailingActors).
struct ActorFailure {
    const Actor* actor = nullptr;
    Error error;
};

class Stage {
public:
    explicit Stage(StageOptions options);  // builds the backdrop, floor and shadow textures
    Stage(const Stage&) = delete;
    Stage& operator=(const Stage&) = delete;

    // Borrowed: the actor must outlive the stage or be removed first.
    void add(Actor& actor);
    void remove(const Actor& actor);
    std::size_t actorCount() const { return actors_.size(); }

    // Fills `out` (cleared first) with the frame at `seconds` for a width x height viewport.
    // Times should not go backwards except to restart (the follow camera then snaps).
    Status frame(double seconds, int width, int height, DrawList& out);

    const Camera& camera() const { return camera_; }          // of the last frame
    const FrameContext& context() const { return context_; }  // of the last frame
    const StageOptions& options() const { return options_; }
    const std::vector<ActorFailure>& failures() const { return failures_; }  // of the last frame

    // A new camera from the next frame on, keeping the textures (nothing to upload again), the
    // actors and the follow camera's smoothing (no jump in what it follows).
    void setCamera(CameraRig camera);

    // Where character i of n starts on the floor: a row across the stage, 1.1 m apart,
    // with a slight arc toward the camera.
    static glm::dvec3 spot(std::size_t i, std::size_t n);

private:
    struct Slot {
        Actor* actor = nullptr;
        ActorPose pose;
        double depth = 0;             // along the camera's forward, m
        bool failed = false;          // left out of this frame
        std::int64_t shadowCmd = -1;  // its shadow's command in this frame's list, if drawn
    };
    struct Image {
        TextureRef ref;
        std::vector<std::uint8_t> pixels;
    };

    Status storyCamera(int width, int height);
    void appendBackdrop(DrawList& out) const;
    void appendFloor(DrawList& out) const;
    void appendShadow(const Slot& slot, DrawList& out) const;
    void appendPage(const StoryPage& page, DrawList& out) const;

    StageOptions options_;
    std::vector<Slot> actors_;
    std::vector<std::uint32_t> order_;
    DrawSize reserve_;  // the actors' drawSize() and the stage's own quads
    std::vector<ActorFailure> failures_;
    Image backdrop_, floor_, shadow_;
    Camera camera_;
    FrameContext context_;
    glm::dvec3 followed_{0.0};
    double lastSeconds_ = 0;
    bool started_ = false;
};

}  // namespace puppet::scene
