#include <algorithm>
#include <cmath>

#include <puppet/motion/Sample.hpp>
#include <puppet/retarget/ClipSampling.hpp>

namespace puppet::retarget {

void sampleLooped(const motion::Clip& clip, const ClipBinding& binding, double seconds,
                  SampledPose& out) {
    double local = 0;
    double loops = 0;
    if (binding.duration > 0 && std::isfinite(seconds)) {
        loops = std::floor(seconds / binding.duration);
        local = seconds - loops * binding.duration;
        if (local >= binding.duration) {  // rounding at the very end of a loop
            local = 0;
            loops += 1;
        }
        local = std::max(local, 0.0);
    }
    motion::sample(clip, local, motion::Wrap::Clamp, out.points);
    out.loops = loops;
    out.rootUnwrapped =
        out.points[static_cast<std::size_t>(Joint::Hip)] + loops * binding.loopOffset;
}

void sampleOnce(const motion::Clip& clip, const ClipBinding& binding, double seconds,
                SampledPose& out) {
    const double local =
        std::isfinite(seconds) ? std::clamp(seconds, 0.0, std::max(binding.duration, 0.0)) : 0.0;
    motion::sample(clip, local, motion::Wrap::Clamp, out.points);
    out.loops = 0;
    out.rootUnwrapped = out.points[static_cast<std::size_t>(Joint::Hip)];
}

Status stepClip(Retargeter& retargeter, const motion::Clip& clip, const ClipBinding& binding,
                double seconds, const glm::dvec3& camera, SampledPose& scratch, Frame& out) {
    sampleLooped(clip, binding, seconds, scratch);
    return retargeter.step(binding, scratch.points, scratch.rootUnwrapped, camera, out);
}

}  // namespace puppet::retarget
