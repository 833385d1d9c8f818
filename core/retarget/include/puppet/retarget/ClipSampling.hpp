#pragma once

// Looping playback of a clip for the retargeter: the pose wraps modulo the clip's duration while
// the hips keep going, each loop adding the clip's ground-projected hips displacement, so the
// character's root never jumps back at a loop (spec 3.2).

#include <array>

#include <glm/vec3.hpp>

#include <puppet/base/Result.hpp>
#include <puppet/motion/Clip.hpp>
#include <puppet/retarget/Retarget.hpp>

namespace puppet::retarget {

struct SampledPose {
    std::array<glm::dvec3, motion::kClipPoints> points{};  // world metres, Y-up
    glm::dvec3 rootUnwrapped{0.0};                         // hips continued across loops
    double loops = 0;                                      // whole loops before `seconds`
};

// `seconds` may be any time (negative too); `binding` must come from bindClip(clip). A loop
// closes on the clip's last frame: at `duration` the pose is the next loop's first one.
void sampleLooped(const motion::Clip& clip, const ClipBinding& binding, double seconds,
                  SampledPose& out);

// One pass through the clip, as a listing of its frames needs: `seconds` is clamped to
// [0, duration] and `loops` is 0, so the last frame shows the clip's own last pose.
void sampleOnce(const motion::Clip& clip, const ClipBinding& binding, double seconds,
                SampledPose& out);

// sampleLooped() then Retargeter::step(); `scratch` is caller-owned working memory.
Status stepClip(Retargeter& retargeter, const motion::Clip& clip, const ClipBinding& binding,
                double seconds, const glm::dvec3& camera, SampledPose& scratch, Frame& out);

}  // namespace puppet::retarget
