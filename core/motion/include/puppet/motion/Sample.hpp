#pragma once

// Sampling a clip at a time: the only motion work the frame loop does. No allocation.

#include <span>

#include <glm/vec3.hpp>

#include <puppet/motion/Clip.hpp>

namespace puppet::motion {

enum class Wrap {
    Clamp,   // before 0 holds the first frame, after the end holds the last
    Repeat,  // time wraps modulo the duration (the pose jumps back at each loop)
};

// Pose at `seconds`, linearly interpolated between the two nearest frames.
// `out` receives kClipPoints world positions (metres, +Y up).
void sample(const Clip& clip, double seconds, Wrap wrap, std::span<glm::dvec3, kClipPoints> out);

// The frame index sample() would start interpolating from (for loop detection by callers).
double frameAt(const Clip& clip, double seconds, Wrap wrap);

}  // namespace puppet::motion
