#pragma once

// The clips Paper Puppet ships, authored here from procedures and keyframes (no captured data).
// Each clip is posed on one human rig (1.61 m; bones in Drillis and Contini proportions), turned
// into a BVH skeleton with rotation channels, and built into a runtime Clip by the same builder
// that imports captured BVH files. Every clip loops: its last frame repeats its first (up to
// the hips' travel on the ground and whole turns).

#include <span>
#include <string>
#include <string_view>

#include <puppet/base/Result.hpp>
#include <puppet/motion/Bvh.hpp>
#include <puppet/motion/Clip.hpp>

namespace puppet::clips {

struct ClipSpec {
    std::string_view name;
    std::string_view summary;  // what it shows, one line
    double period;             // seconds per loop
};

// Every clip the catalogue authors, in a stable order.
std::span<const ClipSpec> catalogue();

struct Authored {
    motion::Bvh bvh;    // rig skeleton, metres, Y-up, rotations in Z X Y order, 30 fps
    motion::Clip clip;  // built from bvh: convention "authored", loops = true
};

Result<Authored> author(std::string_view name);

// Height of the rig standing straight, metres.
double rigHeight();

}  // namespace puppet::clips
