#include <cmath>
#include <cstdint>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "Internal.hpp"

namespace puppet::rig::detail {

namespace {
constexpr int kStraight = 5;  // distance units per cell (diagonal 7: sqrt(2) ~ 7/5)
constexpr int kDiagonal = 7;
constexpr int kSamplesPerBone = 20;
constexpr int kCoarseAbovePx = 60000;  // mask boxes larger than this use 2 x 2 cells
}  // namespace

std::uint8_t BoneField::labelAt(int x, int y) const {
    const int cx = (x - origin.x) / scale, cy = (y - origin.y) / scale;
    if (x < origin.x || y < origin.y || cx >= label.cols || cy >= label.rows) {
        return 255;
    }
    return label(cy, cx);
}

BoneField boneField(const cv::Mat1b& mask, const std::array<glm::dvec2, kJointCount>& jointsLocal) {
    BoneField f;
    const cv::Rect box = maskBox(mask);
    if (box.empty()) {
        f.label = cv::Mat1b(1, 1, std::uint8_t(255));
        f.dist = cv::Mat1f(1, 1, 0.f);
        return f;
    }
    f.origin = box.tl();
    f.scale = box.area() > kCoarseAbovePx ? 2 : 1;
    const int s = f.scale;
    const int cw = (box.width + s - 1) / s, ch = (box.height + s - 1) / s;
    // Cells with a one-cell empty border: no bounds checks in the sweeps.
    const int w = cw + 2, h = ch + 2;
    const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    std::vector<std::uint8_t> inside(n, 0);
    for (int y = 0; y < box.height; ++y) {
        const std::uint8_t* row = mask.ptr<std::uint8_t>(box.y + y) + box.x;
        std::uint8_t* out =
            inside.data() + static_cast<std::size_t>(y / s + 1) * static_cast<std::size_t>(w) + 1;
        for (int x = 0; x < box.width; ++x) {
            out[x / s] |= row[x] != 0;
        }
    }
    std::vector<std::int32_t> dist(n, INT32_MAX);
    std::vector<std::uint8_t> label(n, 255);
    for (int j = 0; j < kJointCount; ++j) {
        const int p = kJointParent[static_cast<std::size_t>(j)];
        if (p < 0 || static_cast<Joint>(j) == Joint::Hip) {
            continue;  // the root and the zero-length root->hip bone
        }
        const glm::dvec2 a = jointsLocal[static_cast<std::size_t>(p)];
        const glm::dvec2 b = jointsLocal[static_cast<std::size_t>(j)];
        for (int k = 0; k < kSamplesPerBone; ++k) {
            const glm::dvec2 q = a + (b - a) * (k / double(kSamplesPerBone - 1));
            const int px = static_cast<int>(std::lround(q.x)) - box.x;
            const int py = static_cast<int>(std::lround(q.y)) - box.y;
            if (px < 0 || py < 0 || px >= box.width || py >= box.height) {
                continue;
            }
            const std::size_t i =
                static_cast<std::size_t>(py / s + 1) * static_cast<std::size_t>(w) +
                static_cast<std::size_t>(px / s + 1);
            if (!inside[i] || dist[i] == 0) {
                continue;
            }
            dist[i] = 0;
            label[i] = static_cast<std::uint8_t>(j);
        }
    }
    // Shortest paths by alternating raster sweeps (a chamfer transform iterated to its fixed
    // point: Dijkstra's distances, cache-friendly, without a queue; figures converge in a few
    // sweeps). Each sweep relaxes the four neighbours already visited in its direction.
    const std::int32_t fwd[4] = {-1, -w - 1, -w, -w + 1};
    const std::int32_t cost[4] = {kStraight, kDiagonal, kStraight, kDiagonal};
    bool changed = true;
    for (int pass = 0; changed && pass < 400; ++pass) {
        changed = false;
        const bool forward = pass % 2 == 0;
        const std::int64_t sign = forward ? 1 : -1;
        for (int yy = 1; yy <= ch; ++yy) {
            const int y = forward ? yy : ch + 1 - yy;
            const std::size_t rowStart = static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
            for (int xx = 1; xx <= cw; ++xx) {
                const int x = forward ? xx : cw + 1 - xx;
                const std::size_t i = rowStart + static_cast<std::size_t>(x);
                if (!inside[i]) {
                    continue;
                }
                std::int32_t best = dist[i];
                std::uint8_t bl = label[i];
                for (int k = 0; k < 4; ++k) {
                    const auto nb =
                        static_cast<std::size_t>(static_cast<std::int64_t>(i) + sign * fwd[k]);
                    const std::int32_t dn = dist[nb];
                    if (dn != INT32_MAX && dn + cost[k] < best) {
                        best = dn + cost[k];
                        bl = label[nb];
                    }
                }
                if (best < dist[i]) {
                    dist[i] = best;
                    label[i] = bl;
                    changed = true;
                }
            }
        }
    }
    f.label = cv::Mat1b(ch, cw, std::uint8_t(255));
    f.dist = cv::Mat1f(ch, cw, 0.f);
    for (int y = 0; y < ch; ++y) {
        const std::size_t base = static_cast<std::size_t>(y + 1) * static_cast<std::size_t>(w) + 1;
        for (int x = 0; x < cw; ++x) {
            const std::size_t i = base + static_cast<std::size_t>(x);
            if (label[i] != 255) {
                f.label(y, x) = label[i];
                f.dist(y, x) = static_cast<float>(dist[i]) * static_cast<float>(s) / kStraight;
            }
        }
    }
    return f;
}

bool boneAt(const BoneField& f, glm::dvec2 p, int radius, std::uint8_t& label, float& dist) {
    const int cx = static_cast<int>(std::floor((p.x + 0.5 - f.origin.x) / f.scale));
    const int cy = static_cast<int>(std::floor((p.y + 0.5 - f.origin.y) / f.scale));
    for (int r = 0; r <= radius; ++r) {
        int bx = -1, by = -1;
        int bestD = INT32_MAX;
        for (int y = cy - r; y <= cy + r; ++y) {
            for (int x = cx - r; x <= cx + r; ++x) {
                if (std::max(std::abs(x - cx), std::abs(y - cy)) != r || x < 0 || y < 0 ||
                    x >= f.label.cols || y >= f.label.rows || f.label(y, x) == 255) {
                    continue;
                }
                const int d = (x - cx) * (x - cx) + (y - cy) * (y - cy);
                if (d < bestD) {
                    bestD = d;
                    bx = x;
                    by = y;
                }
            }
        }
        if (bx >= 0) {
            label = f.label(by, bx);
            dist = f.dist(by, bx);
            return true;
        }
    }
    return false;
}

}  // namespace puppet::rig::detail
