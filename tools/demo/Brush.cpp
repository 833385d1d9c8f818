#include "Brush.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <opencv2/imgproc.hpp>

namespace puppet::demo {

namespace {

constexpr double kPi = std::numbers::pi;

std::uint32_t hash(std::int64_t x, std::int64_t y, std::uint32_t seed) {
    std::uint64_t h = static_cast<std::uint64_t>(x) * 0x9e3779b97f4a7c15ull ^
                      static_cast<std::uint64_t>(y) * 0xc2b2ae3d27d4eb4full ^
                      (std::uint64_t{seed} << 32 | seed) * 0x165667b19e3779f9ull;
    h ^= h >> 31;
    h *= 0xbf58476d1ce4e5b9ull;
    h ^= h >> 29;
    return static_cast<std::uint32_t>(h >> 32);
}

double unit(std::uint32_t h) {
    return static_cast<double>(h) / 4294967296.0;
}

double smooth(double t) {
    return t * t * (3 - 2 * t);
}

// Centripetal-ish Catmull-Rom resampling of a polyline at about `step` px.
std::vector<cv::Point2d> resample(const std::vector<cv::Point2d>& p, double step, bool closed) {
    std::vector<cv::Point2d> out;
    const std::size_t n = p.size();
    if (n < 2) {
        return p;
    }
    auto at = [&](std::ptrdiff_t i) {
        const auto sn = static_cast<std::ptrdiff_t>(n);
        if (closed) {
            return p[static_cast<std::size_t>(((i % sn) + sn) % sn)];
        }
        return p[static_cast<std::size_t>(std::clamp<std::ptrdiff_t>(i, 0, sn - 1))];
    };
    const std::size_t segments = closed ? n : n - 1;
    for (std::size_t s = 0; s < segments; ++s) {
        const auto i = static_cast<std::ptrdiff_t>(s);
        const cv::Point2d p0 = at(i - 1), p1 = at(i), p2 = at(i + 1), p3 = at(i + 2);
        const double len = cv::norm(p2 - p1);
        const int k = std::max(1, static_cast<int>(len / step));
        for (int j = 0; j < k; ++j) {
            const double t = static_cast<double>(j) / k, t2 = t * t, t3 = t2 * t;
            out.push_back(0.5 * ((2 * p1) + (-p0 + p2) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t2 +
                                 (-p0 + 3 * p1 - 3 * p2 + p3) * t3));
        }
    }
    if (!closed) {
        out.push_back(p.back());
    }
    return out;
}

}  // namespace

std::uint64_t Rng::next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

double Rng::uniform() {
    return static_cast<double>(next() >> 11) / 9007199254740992.0;
}
double Rng::range(double lo, double hi) {
    return lo + (hi - lo) * uniform();
}

double noise1(double t, std::uint32_t seed) {
    const double f = std::floor(t);
    const auto i = static_cast<std::int64_t>(f);
    const double a = unit(hash(i, 0, seed)), b = unit(hash(i + 1, 0, seed));
    return 2.0 * (a + (b - a) * smooth(t - f)) - 1.0;
}

double noise2(double x, double y, std::uint32_t seed) {
    const double fx = std::floor(x), fy = std::floor(y);
    const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
    const double sx = smooth(x - fx), sy = smooth(y - fy);
    const double a = unit(hash(ix, iy, seed)), b = unit(hash(ix + 1, iy, seed));
    const double c = unit(hash(ix, iy + 1, seed)), d = unit(hash(ix + 1, iy + 1, seed));
    return (a + (b - a) * sx) * (1 - sy) + (c + (d - c) * sx) * sy;
}

Paper makePaper(cv::Size size, std::uint32_t seed) {
    Paper p;
    p.color.create(size);
    p.tooth.create(size);
    for (int y = 0; y < size.height; ++y) {
        for (int x = 0; x < size.width; ++x) {
            // Fibres: stretched noise at two scales; tooth: fine grain.
            const double fibre =
                0.6 * noise2(x / 9.0, y / 2.2, seed) + 0.4 * noise2(x / 3.0, y / 0.9, seed + 1);
            const double mottle = noise2(x / 140.0, y / 140.0, seed + 2);
            const double fine = unit(hash(x, y, seed + 3));
            const double tooth = 0.55 * noise2(x / 1.7, y / 1.7, seed + 4) + 0.45 * fine;
            const double v = 0.965 + 0.02 * fibre + 0.015 * mottle - 0.01 * fine;
            p.color(y, x) = cv::Vec3f(static_cast<float>(v * 0.925), static_cast<float>(v * 0.962),
                                      static_cast<float>(v * 0.985));
            p.tooth(y, x) = static_cast<float>(tooth);
        }
    }
    p.blank = p.color.clone();
    return p;
}

void Brush::stroke(const std::vector<cv::Point2d>& input, const Ink& ink, double wobble,
                   bool closed) {
    if (input.size() < 2) {
        return;
    }
    std::vector<cv::Point2d> pts = resample(input, 6.0, closed);
    if (closed) {  // overshoot the start a little, as a hand does
        const std::size_t extra = std::max<std::size_t>(2, pts.size() / 14);
        for (std::size_t i = 0; i < extra && i < pts.size(); ++i) {
            pts.push_back(pts[i]);
        }
    }
    const auto seed = static_cast<std::uint32_t>(rng_.next());
    // Wobble: low-frequency sideways drift along the arc length.
    std::vector<cv::Point2d> path;
    double arc = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
        if (i > 0) {
            arc += cv::norm(pts[i] - pts[i - 1]);
        }
        const cv::Point2d d = pts[std::min(i + 1, pts.size() - 1)] - pts[i > 0 ? i - 1 : 0];
        const double len = std::max(1e-9, cv::norm(d));
        const cv::Point2d normal(-d.y / len, d.x / len);
        const double w =
            wobble * (0.7 * noise1(arc / 55.0, seed) + 0.3 * noise1(arc / 13.0, seed + 7));
        path.push_back(pts[i] + normal * w);
    }
    path = resample(path, std::max(0.6, ink.width * 0.18), false);
    double total = 0;
    for (std::size_t i = 1; i < path.size(); ++i) {
        total += cv::norm(path[i] - path[i - 1]);
    }
    cv::Rect2d bounds = cv::boundingRect(std::vector<cv::Point2f>(path.begin(), path.end()));
    const double pad = ink.width + 3;
    cv::Rect box(static_cast<int>(std::floor(bounds.x - pad)),
                 static_cast<int>(std::floor(bounds.y - pad)),
                 static_cast<int>(std::ceil(bounds.width + 2 * pad)),
                 static_cast<int>(std::ceil(bounds.height + 2 * pad)));
    box &= cv::Rect(0, 0, paper_.color.cols, paper_.color.rows);
    if (box.empty()) {
        return;
    }
    cv::Mat1f coverage(box.size(), 0.0f);
    double s = 0;
    for (std::size_t i = 0; i < path.size(); ++i) {
        if (i > 0) {
            s += cv::norm(path[i] - path[i - 1]);
        }
        // Pressure: light at the start, firm in the middle, lifting at the end.
        const double u = total > 0 ? s / total : 0;
        const double ends = std::min(1.0, std::min(u, 1 - u) * total / (ink.width * 3) + 0.35);
        const double pressure =
            std::clamp(ends * (0.85 + 0.15 * noise1(s / 40.0, seed + 3)), 0.2, 1.0);
        const double r = 0.5 * ink.width * (0.75 + 0.25 * pressure);
        const cv::Point2d c = path[i] - cv::Point2d(box.x, box.y);
        const int x0 = std::max(0, static_cast<int>(c.x - r - 2)),
                  x1 = std::min(box.width - 1, static_cast<int>(c.x + r + 2));
        const int y0 = std::max(0, static_cast<int>(c.y - r - 2)),
                  y1 = std::min(box.height - 1, static_cast<int>(c.y + r + 2));
        for (int y = y0; y <= y1; ++y) {
            for (int x = x0; x <= x1; ++x) {
                const double dx = x + 0.5 - c.x, dy = y + 0.5 - c.y;
                const double d = std::sqrt(dx * dx + dy * dy);
                const double a = std::clamp(r - d + 0.75, 0.0, 1.0) * pressure;
                float& cov = coverage(y, x);
                cov = std::max(cov, static_cast<float>(a));
            }
        }
    }
    composite(coverage, box, ink);
}

void Brush::hatch(const cv::Mat1b& mask, const Ink& ink, double angle, double spacing,
                  double overshoot, bool zigzag) {
    const cv::Rect box = cv::boundingRect(mask) & cv::Rect(0, 0, mask.cols, mask.rows);
    if (box.empty()) {
        return;
    }
    // The region the crayon may reach: the shape grown by the overshoot, softened.
    cv::Mat1b grown;
    const int k = 2 * static_cast<int>(std::ceil(overshoot)) + 1;
    cv::dilate(mask, grown, cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k}));
    const cv::Point2d dir(std::cos(angle), std::sin(angle)), across(-dir.y, dir.x);
    const cv::Point2d centre(box.x + box.width / 2.0, box.y + box.height / 2.0);
    const double reach = std::hypot(box.width, box.height) / 2 + spacing;
    // Back-and-forth strokes: each zig goes along `dir`, stepping `spacing` across, clipped to
    // the shape's box so the scratch layer is only touched there.
    const cv::Rect area = cv::Rect(box.x - k, box.y - k, box.width + 2 * k, box.height + 2 * k) &
                          cv::Rect(0, 0, mask.cols, mask.rows);
    const int pad = static_cast<int>(std::ceil(ink.width)) + 8;
    const cv::Rect dirty =
        cv::Rect(area.x - pad, area.y - pad, area.width + 2 * pad, area.height + 2 * pad) &
        cv::Rect(0, 0, mask.cols, mask.rows);
    if (scratch_.size() != paper_.color.size()) {
        scratch_.create(paper_.color.size());
    }
    scratch_(dirty).setTo(cv::Vec3f(1, 1, 1));
    Paper layerPaper{scratch_, {}, paper_.tooth};
    Brush layer(layerPaper, static_cast<std::uint32_t>(rng_.next()));
    auto clip = [&](cv::Point2d a, cv::Point2d b, cv::Point2d& ca, cv::Point2d& cb) {
        // Liang-Barsky against `area`.
        double t0 = 0, t1 = 1;
        const cv::Point2d d = b - a;
        const double p[4] = {-d.x, d.x, -d.y, d.y};
        const double q[4] = {a.x - area.x, area.x + area.width - a.x, a.y - area.y,
                             area.y + area.height - a.y};
        for (int i = 0; i < 4; ++i) {
            if (p[i] == 0) {
                if (q[i] < 0) {
                    return false;
                }
                continue;
            }
            const double t = q[i] / p[i];
            if (p[i] < 0) {
                t0 = std::max(t0, t);
            } else {
                t1 = std::min(t1, t);
            }
        }
        if (t0 >= t1) {
            return false;
        }
        ca = a + d * t0;
        cb = a + d * t1;
        return true;
    };
    std::vector<cv::Point2d> zig;
    bool forward = true;
    for (double o = -reach; o <= reach; o += spacing * rng_.range(0.8, 1.2)) {
        const cv::Point2d mid = centre + across * o;
        cv::Point2d a, b;
        if (!clip(mid - dir * reach, mid + dir * reach, a, b)) {
            continue;
        }
        if (!zigzag) {
            layer.stroke({a, b}, ink, 1.0);
            continue;
        }
        zig.push_back(forward ? a : b);
        forward = !forward;
        if (zig.size() >= 10) {  // a child lifts the crayon now and then
            layer.stroke(zig, ink, 1.5);
            zig.erase(zig.begin(), zig.end() - 1);
        }
    }
    if (zig.size() >= 2) {
        layer.stroke(zig, ink, 1.5);
    }
    const cv::Mat3f& scratch = scratch_;
    // scratch.color now holds the ink transmittance; keep it only inside the grown shape.
    cv::Mat1f limit;
    grown.convertTo(limit, CV_32F, 1.0 / 255.0);
    cv::GaussianBlur(limit, limit, {0, 0}, 0.8);
    for (int y = box.y - k; y < box.y + box.height + k; ++y) {
        if (y < 0 || y >= mask.rows) {
            continue;
        }
        for (int x = box.x - k; x < box.x + box.width + k; ++x) {
            if (x < 0 || x >= mask.cols) {
                continue;
            }
            const float m = limit(y, x);
            const cv::Vec3f t = scratch(y, x);
            cv::Vec3f& p = paper_.color(y, x);
            for (int c = 0; c < 3; ++c) {
                p[c] *= 1.0f - m * (1.0f - t[c]);
            }
        }
    }
}

void Brush::fill(const cv::Mat1b& mask, const Ink& ink) {
    const cv::Rect box = cv::boundingRect(mask);
    if (box.empty()) {
        return;
    }
    cv::Mat1f coverage;
    mask(box).convertTo(coverage, CV_32F, 1.0 / 255.0);
    composite(coverage, box, ink);
}

void Brush::erase(const cv::Mat1b& mask) {
    for (int y = 0; y < mask.rows; ++y) {
        for (int x = 0; x < mask.cols; ++x) {
            const float m = mask(y, x) / 255.0f;
            if (m > 0) {
                paper_.color(y, x) = paper_.color(y, x) * (1 - m) + paper_.blank(y, x) * m;
            }
        }
    }
}

void Brush::composite(const cv::Mat1f& coverage, cv::Rect box, const Ink& ink) {
    const cv::Vec3d ink01 = ink.color / 255.0;
    for (int y = 0; y < box.height; ++y) {
        for (int x = 0; x < box.width; ++x) {
            double a = coverage(y, x);
            if (a <= 0) {
                continue;
            }
            const int px = x + box.x, py = y + box.y;
            const double tooth = paper_.tooth(py, px);
            if (ink.medium == Medium::Crayon) {
                // Wax catches the tooth of the paper: grainy, lighter in the valleys.
                a *= std::clamp(tooth * 1.9 - 0.25, 0.0, 1.0);
            } else {
                a *= 0.92 + 0.08 * tooth;
            }
            a *= ink.opacity;
            cv::Vec3f& p = paper_.color(py, px);
            // OpenCV order: BGR.
            p[0] *= static_cast<float>(1 - a + a * ink01[2]);
            p[1] *= static_cast<float>(1 - a + a * ink01[1]);
            p[2] *= static_cast<float>(1 - a + a * ink01[0]);
        }
    }
}

std::vector<cv::Point2d> wobblyEllipse(cv::Point2d c, double rx, double ry, double rot,
                                       double irregularity, Rng& rng, int n) {
    std::vector<cv::Point2d> out;
    const auto seed = static_cast<std::uint32_t>(rng.next());
    const double cr = std::cos(rot), sr = std::sin(rot);
    for (int i = 0; i < n; ++i) {
        const double t = 2 * kPi * i / n;
        const double k = 1 + irregularity * noise1(3.0 * i / n * 4, seed);
        const double x = rx * k * std::cos(t), y = ry * k * std::sin(t);
        out.push_back(c + cv::Point2d(cr * x - sr * y, sr * x + cr * y));
    }
    return out;
}

std::vector<cv::Point2d> sausage(const std::vector<cv::Point2d>& spine, double radius,
                                 int capSteps) {
    std::vector<cv::Point2d> left, right;
    const std::size_t n = spine.size();
    for (std::size_t i = 0; i < n; ++i) {
        const cv::Point2d d = spine[std::min(i + 1, n - 1)] - spine[i > 0 ? i - 1 : 0];
        const double len = std::max(1e-9, cv::norm(d));
        const cv::Point2d nrm(-d.y / len, d.x / len);
        left.push_back(spine[i] + nrm * radius);
        right.push_back(spine[i] - nrm * radius);
    }
    std::vector<cv::Point2d> out(left.begin(), left.end());
    auto cap = [&](cv::Point2d centre, cv::Point2d from, cv::Point2d to) {
        const double a0 = std::atan2(from.y - centre.y, from.x - centre.x);
        double a1 = std::atan2(to.y - centre.y, to.x - centre.x);
        while (a1 > a0) {
            a1 -= 2 * kPi;
        }
        for (int s = 1; s < capSteps; ++s) {
            const double a = a0 + (a1 - a0) * s / capSteps;
            out.push_back(centre + radius * cv::Point2d(std::cos(a), std::sin(a)));
        }
    };
    cap(spine.back(), left.back(), right.back());
    out.insert(out.end(), right.rbegin(), right.rend());
    cap(spine.front(), right.front(), left.front());
    return out;
}

cv::Mat1b fillMask(cv::Size size, const std::vector<cv::Point2d>& outline) {
    cv::Mat1b m(size, 0);
    std::vector<cv::Point> pts;
    for (const auto& p : outline) {
        pts.emplace_back(static_cast<int>(std::lround(p.x * 4)),
                         static_cast<int>(std::lround(p.y * 4)));
    }
    cv::fillPoly(m, std::vector<std::vector<cv::Point>>{pts}, 255, cv::LINE_AA, 2);
    return m;
}

}  // namespace puppet::demo
