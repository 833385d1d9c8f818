#include <algorithm>
#include <cmath>

#include <puppet/motion/Sample.hpp>

namespace puppet::motion {

double frameAt(const Clip& clip, double seconds, Wrap wrap) {
    if (clip.frameCount <= 1 || !(clip.frameTime > 0)) {
        return 0.0;
    }
    const double last = static_cast<double>(clip.frameCount - 1);
    // Clamp holds the last frame after the end, +infinity included; NaN (and any infinite
    // time, when repeating) is the start.
    if (std::isnan(seconds) || (wrap == Wrap::Repeat && !std::isfinite(seconds))) {
        seconds = 0.0;
    }
    double f = seconds / clip.frameTime;
    if (wrap == Wrap::Repeat) {
        f = std::fmod(f, last);
        if (f < 0) {
            f += last;
        }
        if (!(f < last)) {  // fmod rounding of a negative time
            f = 0.0;
        }
        return f;
    }
    return std::clamp(f, 0.0, last);
}

void sample(const Clip& clip, double seconds, Wrap wrap, std::span<glm::dvec3, kClipPoints> out) {
    if (clip.frameCount == 0 || clip.points.size() < std::size_t{clip.frameCount} * kClipPoints) {
        std::fill(out.begin(), out.end(), glm::dvec3(0.0));
        return;
    }
    const double f = frameAt(clip, seconds, wrap);
    const auto i0 = static_cast<std::uint32_t>(f);
    const std::uint32_t i1 = std::min(i0 + 1, clip.frameCount - 1);
    const double a = f - static_cast<double>(i0);
    const glm::vec3* p0 = clip.points.data() + std::size_t{i0} * kClipPoints;
    const glm::vec3* p1 = clip.points.data() + std::size_t{i1} * kClipPoints;
    for (std::size_t k = 0; k < kClipPoints; ++k) {
        const glm::dvec3 a0(p0[k]);
        out[k] = a0 + a * (glm::dvec3(p1[k]) - a0);
    }
}

}  // namespace puppet::motion
