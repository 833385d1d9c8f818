#pragma once

// From device units to display pixels. Three steps, in this order:
//  1. normalise: u = (x - min) / (max - min), v likewise, so the panel spans [0, 1]^2;
//  2. calibrate: the board's affine matrix [a b c; d e f] on normalised coordinates (the same
//     convention as libinput's LIBINPUT_CALIBRATION_MATRIX / udev's LIBINPUT_CALIBRATION_MATRIX),
//     u' = a u + b v + c, v' = d u + e v + f;
//  3. rotate: `rotation` is the display's clockwise rotation of the picture in degrees (the
//     same number the display config uses); a point on the panel is taken to the point of the
//     picture shown there (display::toLogical, the inverse of the picture's turn):
//        90: (u, v) -> (v, 1 - u)    180: (1 - u, 1 - v)    270: (1 - v, u)
//     then scale by the logical (rotated) display size in pixels, clamped to the screen.

#include <array>
#include <span>

#include <puppet/base/Result.hpp>
#include <puppet/drivers/MultiTouch.hpp>

namespace puppet::drivers {

struct TouchCalibration {
    std::array<double, 6> matrix = {1, 0, 0, 0, 1, 0};  // a b c d e f
    int rotation = 0;                                   // 0, 90, 180 or 270
    int displayWidth = 800;                             // logical size after rotation, pixels
    int displayHeight = 480;
};

// InvalidArgument when the matrix is not finite or its linear part is singular (such a matrix
// would send the whole panel to a line). The board config checks it when it is read.
Status checkCalibrationMatrix(const std::array<double, 6>& matrix);

class TouchTransform {
public:
    // Fails (InvalidArgument) on a rotation not in {0, 90, 180, 270}, a non-positive display
    // size, a non-finite or singular matrix, or an empty device range.
    static Result<TouchTransform> make(const TouchCaps& caps, const TouchCalibration& calibration);
    // Display pixels, in [0, width) x [0, height).
    void apply(int rawX, int rawY, float& x, float& y) const;

private:
    TouchTransform() = default;
    // Composite of all steps: x = m0 rawX + m1 rawY + m2, y = m3 rawX + m4 rawY + m5.
    std::array<double, 6> m_{};
    float maxX_ = 0;
    float maxY_ = 0;
};

// One calibration sample: where the panel reported a touch, normalised (step 1), and where the
// target was, normalised to the panel before rotation.
struct CalibrationPoint {
    double u = 0, v = 0;
    double targetU = 0, targetV = 0;
};
// The least-squares affine matrix through three or more points (not all on one line).
Result<std::array<double, 6>> solveCalibration(std::span<const CalibrationPoint> points);

}  // namespace puppet::drivers
