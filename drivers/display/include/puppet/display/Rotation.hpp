#pragma once

// Panel rotation: how the scene's logical frame maps onto the panel's framebuffer. The renderer
// rotates in clip space (works on every GPU and plane); touch input maps back with toLogical.

#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>

#include <puppet/base/Result.hpp>

namespace puppet::display {

// Clockwise rotation of the picture on the panel, in degrees.
enum class Rotation { R0 = 0, R90 = 90, R180 = 180, R270 = 270 };

Result<Rotation> parseRotation(int degrees);  // 0, 90, 180, 270 (also -90 etc.)
int degrees(Rotation r);

struct Size {
    int width = 0;
    int height = 0;
    bool operator==(const Size&) const = default;
};

// The logical size the scene sees on a panel of `physical` size.
Size logicalSize(Size physical, Rotation r);

// Logical clip space -> physical clip space (a rotation about the centre).
// flipY: also mirror vertically (an offscreen target read back top-down with glReadPixels).
glm::mat4 clipTransform(Rotation r, bool flipY = false);

// A physical pixel position (panel, touch) -> the logical pixel position. Pixel centres map to
// pixel centres.
glm::dvec2 toLogical(glm::dvec2 physicalPx, Size physical, Rotation r);
glm::dvec2 toPhysical(glm::dvec2 logicalPx, Size physical, Rotation r);

}  // namespace puppet::display
