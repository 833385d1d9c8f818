#pragma once

// The demo drawing as a character for golden tests: an exact annotation made from what
// tools/demo knows about its own drawing (silhouette, head, face parts, joints), so the goldens
// do not move when drawing understanding improves. Plus standing clips built by hand.

#include <memory>
#include <optional>

#include <puppet/annotation/Annotation.hpp>
#include <puppet/base/Result.hpp>
#include <puppet/motion/Clip.hpp>
#include <puppet/rig/Rig.hpp>
#include <puppet/scene/CharacterModel.hpp>

namespace puppet::testing {

// Part ids of the demo annotation (DrawCmd::id of a part is its id + 1).
inline constexpr int kHeadSegment = 1, kBodySegment = 2;
inline constexpr int kEyeDL = 10, kEyeDR = 11, kPupilDL = 12, kPupilDR = 13, kMouth = 14,
                     kNose = 15;

struct DemoRig {
    annotation::Annotation annotation;
    rig::Rig rig;
    std::optional<scene::CharacterModel> model;
};

// Built once per process (about a second); page width 566 px.
Result<const DemoRig*> demoRig();

// Two identical frames of a person standing at the origin facing +Z, arms out and down like
// the drawing's; raiseLeftArm: the skeleton's own left arm straight up.
motion::Clip standingClip(bool raiseLeftArm = false);

}  // namespace puppet::testing
