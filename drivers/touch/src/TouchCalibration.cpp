#include <algorithm>
#include <cmath>
#include <string>

#include <puppet/drivers/TouchCalibration.hpp>

namespace puppet::drivers {

Status checkCalibrationMatrix(const std::array<double, 6>& c) {
    for (const double v : c) {
        if (!std::isfinite(v)) {
            return fail(Errc::InvalidArgument, "the touch calibration matrix is not finite");
        }
    }
    if (std::abs(c[0] * c[4] - c[1] * c[3]) < 1e-9) {
        return fail(Errc::InvalidArgument, "the touch calibration matrix is singular");
    }
    return {};
}

Result<TouchTransform> TouchTransform::make(const TouchCaps& caps,
                                            const TouchCalibration& calibration) {
    if (calibration.rotation != 0 && calibration.rotation != 90 && calibration.rotation != 180 &&
        calibration.rotation != 270) {
        return fail(
            Errc::InvalidArgument,
            "touch rotation " + std::to_string(calibration.rotation) + " is not 0, 90, 180 or 270");
    }
    if (calibration.displayWidth <= 0 || calibration.displayHeight <= 0) {
        return fail(Errc::InvalidArgument,
                    "display size " + std::to_string(calibration.displayWidth) + "x" +
                        std::to_string(calibration.displayHeight) + " for the touchscreen");
    }
    if (caps.x.maximum <= caps.x.minimum || caps.y.maximum <= caps.y.minimum) {
        return fail(Errc::InvalidArgument,
                    "touch device '" + caps.name + "' reports an empty range (x " +
                        std::to_string(caps.x.minimum) + ".." + std::to_string(caps.x.maximum) +
                        ", y " + std::to_string(caps.y.minimum) + ".." +
                        std::to_string(caps.y.maximum) + ")");
    }
    const auto& c = calibration.matrix;
    if (auto st = checkCalibrationMatrix(c); !st) {
        return tl::unexpected(st.error());
    }
    // Step 1 as an affine map of raw units.
    const double sx = 1.0 / (caps.x.maximum - caps.x.minimum);
    const double sy = 1.0 / (caps.y.maximum - caps.y.minimum);
    const std::array<double, 6> norm = {sx, 0, -caps.x.minimum * sx, 0, sy, -caps.y.minimum * sy};
    // Step 3, rotation on the unit square, as an affine map.
    std::array<double, 6> rot{};
    switch (calibration.rotation) {
        case 0:
            rot = {1, 0, 0, 0, 1, 0};
            break;
        case 90:
            rot = {0, 1, 0, -1, 0, 1};
            break;
        case 180:
            rot = {-1, 0, 1, 0, -1, 1};
            break;
        default:  // 270
            rot = {0, -1, 1, 1, 0, 0};
            break;
    }
    auto compose = [](const std::array<double, 6>& outer, const std::array<double, 6>& inner) {
        return std::array<double, 6>{
            outer[0] * inner[0] + outer[1] * inner[3],
            outer[0] * inner[1] + outer[1] * inner[4],
            outer[0] * inner[2] + outer[1] * inner[5] + outer[2],
            outer[3] * inner[0] + outer[4] * inner[3],
            outer[3] * inner[1] + outer[4] * inner[4],
            outer[3] * inner[2] + outer[4] * inner[5] + outer[5],
        };
    };
    const double w = calibration.displayWidth;
    const double h = calibration.displayHeight;
    const std::array<double, 6> scale = {w, 0, 0, 0, h, 0};
    TouchTransform t;
    t.m_ = compose(scale, compose(rot, compose(c, norm)));
    // The last pixel centre's far edge: keeps results strictly inside the screen.
    t.maxX_ = std::nextafter(static_cast<float>(w), 0.0f);
    t.maxY_ = std::nextafter(static_cast<float>(h), 0.0f);
    return t;
}

void TouchTransform::apply(int rawX, int rawY, float& x, float& y) const {
    const double fx = m_[0] * rawX + m_[1] * rawY + m_[2];
    const double fy = m_[3] * rawX + m_[4] * rawY + m_[5];
    x = std::clamp(static_cast<float>(fx), 0.0f, maxX_);
    y = std::clamp(static_cast<float>(fy), 0.0f, maxY_);
}

Result<std::array<double, 6>> solveCalibration(std::span<const CalibrationPoint> points) {
    if (points.size() < 3) {
        return fail(Errc::InvalidArgument,
                    "calibration needs at least 3 points, got " + std::to_string(points.size()));
    }
    // Normal equations of [u v 1] * [a b c]^T = targetU (and likewise for d e f): A^T A is
    // 3 by 3, solved by Cramer's rule.
    double s[3][3] = {};
    double bu[3] = {};
    double bv[3] = {};
    for (const auto& p : points) {
        const double row[3] = {p.u, p.v, 1.0};
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) {
                s[i][j] += row[i] * row[j];
            }
            bu[i] += row[i] * p.targetU;
            bv[i] += row[i] * p.targetV;
        }
    }
    auto det3 = [](const double m[3][3]) {
        return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
               m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
               m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    };
    const double d = det3(s);
    if (std::abs(d) < 1e-12) {
        return fail(Errc::InvalidArgument, "the calibration points lie on one line");
    }
    auto solve = [&](const double b[3], double out[3]) {
        for (int k = 0; k < 3; ++k) {
            double m[3][3];
            for (int i = 0; i < 3; ++i) {
                for (int j = 0; j < 3; ++j) {
                    m[i][j] = j == k ? b[i] : s[i][j];
                }
            }
            out[k] = det3(m) / d;
        }
    };
    double abc[3];
    double def[3];
    solve(bu, abc);
    solve(bv, def);
    return std::array<double, 6>{abc[0], abc[1], abc[2], def[0], def[1], def[2]};
}

}  // namespace puppet::drivers
