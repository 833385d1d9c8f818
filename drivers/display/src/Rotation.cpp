#include <string>

#include <puppet/display/Rotation.hpp>

namespace puppet::display {

Result<Rotation> parseRotation(int deg) {
    switch (((deg % 360) + 360) % 360) {
        case 0:
            return Rotation::R0;
        case 90:
            return Rotation::R90;
        case 180:
            return Rotation::R180;
        case 270:
            return Rotation::R270;
        default:
            return fail(Errc::InvalidArgument,
                        "rotation " + std::to_string(deg) + " is not 0, 90, 180 or 270 degrees");
    }
}

int degrees(Rotation r) {
    return static_cast<int>(r);
}

Size logicalSize(Size physical, Rotation r) {
    if (r == Rotation::R90 || r == Rotation::R270) {
        return {physical.height, physical.width};
    }
    return physical;
}

glm::mat4 clipTransform(Rotation r, bool flipY) {
    // Columns are the images of the logical clip axes x and y.
    glm::mat4 m(1.0f);
    switch (r) {
        case Rotation::R0:
            break;
        case Rotation::R90:  // picture turned clockwise: (x, y) -> (y, -x)
            m[0] = {0, -1, 0, 0};
            m[1] = {1, 0, 0, 0};
            break;
        case Rotation::R180:
            m[0] = {-1, 0, 0, 0};
            m[1] = {0, -1, 0, 0};
            break;
        case Rotation::R270:  // (x, y) -> (-y, x)
            m[0] = {0, 1, 0, 0};
            m[1] = {-1, 0, 0, 0};
            break;
    }
    if (flipY) {
        glm::mat4 flip(1.0f);
        flip[1][1] = -1.0f;
        m = flip * m;
    }
    return m;
}

glm::dvec2 toLogical(glm::dvec2 p, Size physical, Rotation r) {
    const double w = physical.width, h = physical.height;
    switch (r) {
        case Rotation::R0:
            return p;
        case Rotation::R90:
            return {p.y, w - p.x};
        case Rotation::R180:
            return {w - p.x, h - p.y};
        case Rotation::R270:
            return {h - p.y, p.x};
    }
    return p;
}

glm::dvec2 toPhysical(glm::dvec2 l, Size physical, Rotation r) {
    const double w = physical.width, h = physical.height;
    switch (r) {
        case Rotation::R0:
            return l;
        case Rotation::R90:
            return {w - l.y, l.x};
        case Rotation::R180:
            return {w - l.x, h - l.y};
        case Rotation::R270:
            return {l.y, h - l.x};
    }
    return l;
}

}  // namespace puppet::display
