#include <array>
#include <cmath>

#include <puppet/image/Colour.hpp>

namespace puppet::image {
namespace {

// sRGB 8-bit -> linear light, 0..1.
const std::array<float, 256>& linearTable() {
    static const std::array<float, 256> t = [] {
        std::array<float, 256> v{};
        for (int i = 0; i < 256; ++i) {
            const double c = i / 255.0;
            v[static_cast<std::size_t>(i)] =
                static_cast<float>(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
        }
        return v;
    }();
    return t;
}

float f(float t) {
    return t > 0.008856f ? std::cbrt(t) : 7.787f * t + 16.f / 116.f;
}

}  // namespace

cv::Mat3b bgrToLab(const cv::Mat3b& bgr) {
    const auto& lin = linearTable();
    cv::Mat3b out(bgr.size());
    for (int y = 0; y < bgr.rows; ++y) {
        const auto* s = bgr.ptr<cv::Vec3b>(y);
        auto* d = out.ptr<cv::Vec3b>(y);
        for (int x = 0; x < bgr.cols; ++x) {
            const float b = lin[s[x][0]], g = lin[s[x][1]], r = lin[s[x][2]];
            const float X = (0.412453f * r + 0.357580f * g + 0.180423f * b) / 0.950456f;
            const float Y = 0.212671f * r + 0.715160f * g + 0.072169f * b;
            const float Z = (0.019334f * r + 0.119193f * g + 0.950227f * b) / 1.088754f;
            const float fy = f(Y);
            const float L = Y > 0.008856f ? 116.f * fy - 16.f : 903.3f * Y;
            const float A = 500.f * (f(X) - fy), B = 200.f * (fy - f(Z));
            d[x] = cv::Vec3b(cv::saturate_cast<std::uint8_t>(L * 255.f / 100.f),
                             cv::saturate_cast<std::uint8_t>(A + 128.f),
                             cv::saturate_cast<std::uint8_t>(B + 128.f));
        }
    }
    return out;
}

}  // namespace puppet::image
