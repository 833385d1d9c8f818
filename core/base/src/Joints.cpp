#include <puppet/base/Joints.hpp>

namespace puppet {

std::optional<Joint> jointFromName(std::string_view n) {
    for (int i = 0; i < kJointCount; ++i) {
        if (kJointNames[static_cast<std::size_t>(i)] == n) {
            return static_cast<Joint>(i);
        }
    }
    return std::nullopt;
}

std::string_view name(Dir d) {
    switch (d) {
        case Dir::None: return "none";
        case Dir::Left: return "left";
        case Dir::Right: return "right";
    }
    return "none";
}

std::optional<Dir> dirFromName(std::string_view n) {
    if (n == "none" || n == "center" || n == "front") {
        return Dir::None;
    }
    if (n == "left") {
        return Dir::Left;
    }
    if (n == "right") {
        return Dir::Right;
    }
    return std::nullopt;
}

}  // namespace puppet
