#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <puppet/base/Text.hpp>
#include <puppet/scene/Camera.hpp>

namespace puppet::scene {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kMaxPitch = 89.0 * kDeg;

Result<double> number(std::string_view key, std::string_view text) {
    text = trim(text);
    double value = 0;
    if (!parseFinite(text, value)) {
        return fail(Errc::ParseError,
                    "camera: " + std::string(key) + "=" + std::string(text) + " is not a number");
    }
    return value;
}

// Splits on `sep`, keeping empty pieces.
std::vector<std::string_view> split(std::string_view s, char sep) {
    std::vector<std::string_view> out;
    std::size_t start = 0;
    while (true) {
        const std::size_t pos = s.find(sep, start);
        out.push_back(s.substr(start, pos == std::string_view::npos ? pos : pos - start));
        if (pos == std::string_view::npos) {
            return out;
        }
        start = pos + 1;
    }
}

Status checkKey(const CameraKey& k, const std::string& where) {
    if (!(k.distance > 0.0)) {
        return fail(Errc::InvalidArgument, where + "distance must be > 0 m");
    }
    if (std::abs(k.pitch) > kMaxPitch) {
        return fail(Errc::InvalidArgument, where + "pitch must be within +-89 degrees");
    }
    return {};
}

Status checkPath(const std::vector<CameraKey>& keys) {
    if (keys.empty()) {
        return fail(Errc::InvalidArgument, "camera path: no keys");
    }
    for (std::size_t i = 0; i < keys.size(); ++i) {
        const std::string where = "camera path key " + std::to_string(i) + ": ";
        if (auto st = checkKey(keys[i], where); !st) {
            return st;
        }
        if (i > 0 && !(keys[i].seconds > keys[i - 1].seconds)) {
            return fail(Errc::InvalidArgument, where + "times must increase strictly");
        }
    }
    return {};
}

// One "t yaw pitch distance [height]" key from its fields.
Result<CameraKey> keyFrom(const std::vector<std::string_view>& fields, const std::string& where) {
    if (fields.size() != 4 && fields.size() != 5) {
        return fail(Errc::ParseError,
                    where + "expected seconds, yaw, pitch, distance [, height], got " +
                        std::to_string(fields.size()) + " fields");
    }
    static constexpr std::string_view kNames[] = {"t", "yaw", "pitch", "distance", "height"};
    double v[5] = {0, 0, 0, 0, 0.5};
    for (std::size_t i = 0; i < fields.size(); ++i) {
        auto n = number(kNames[i], fields[i]);
        if (!n) {
            return fail(Errc::ParseError, where + n.error().message);
        }
        v[i] = *n;
    }
    CameraKey k;
    k.seconds = v[0];
    k.yaw = v[1] * kDeg;
    k.pitch = v[2] * kDeg;
    k.distance = v[3];
    k.focus = {0.0, v[4], 0.0};
    return k;
}

CameraKey lerpKey(const CameraKey& a, const CameraKey& b, double u) {
    CameraKey k;
    k.seconds = a.seconds + (b.seconds - a.seconds) * u;
    k.yaw = a.yaw + (b.yaw - a.yaw) * u;
    k.pitch = a.pitch + (b.pitch - a.pitch) * u;
    k.distance = a.distance + (b.distance - a.distance) * u;
    k.focus = a.focus + (b.focus - a.focus) * u;
    return k;
}

// Cubic Hermite on one channel with Catmull-Rom tangents over non-uniform times.
double hermite(double p0, double p1, double p2, double p3, double t0, double t1, double t2,
               double t3, double u) {
    const double h = t2 - t1;
    const double m1 = (t2 > t0) ? (p2 - p0) / (t2 - t0) * h : 0.0;
    const double m2 = (t3 > t1) ? (p3 - p1) / (t3 - t1) * h : 0.0;
    const double u2 = u * u;
    const double u3 = u2 * u;
    return (2 * u3 - 3 * u2 + 1) * p1 + (u3 - 2 * u2 + u) * m1 + (-2 * u3 + 3 * u2) * p2 +
           (u3 - u2) * m2;
}

CameraKey samplePath(const std::vector<CameraKey>& keys, double t) {
    if (keys.size() == 1 || t <= keys.front().seconds) {
        return keys.front();
    }
    if (t >= keys.back().seconds) {
        return keys.back();
    }
    const auto it = std::upper_bound(keys.begin(), keys.end(), t,
                                     [](double s, const CameraKey& k) { return s < k.seconds; });
    const std::size_t i2 = static_cast<std::size_t>(it - keys.begin());
    const std::size_t i1 = i2 - 1;
    const std::size_t i0 = i1 == 0 ? 0 : i1 - 1;
    const std::size_t i3 = std::min(i2 + 1, keys.size() - 1);
    const CameraKey &k0 = keys[i0], &k1 = keys[i1], &k2 = keys[i2], &k3 = keys[i3];
    const double u = (t - k1.seconds) / (k2.seconds - k1.seconds);
    auto ch = [&](auto get) {
        return hermite(get(k0), get(k1), get(k2), get(k3), k0.seconds, k1.seconds, k2.seconds,
                       k3.seconds, u);
    };
    CameraKey k = lerpKey(k1, k2, u);
    k.yaw = ch([](const CameraKey& c) { return c.yaw; });
    k.pitch = std::clamp(ch([](const CameraKey& c) { return c.pitch; }), -kMaxPitch, kMaxPitch);
    k.distance = std::max(1e-3, ch([](const CameraKey& c) { return c.distance; }));
    return k;
}

}  // namespace

glm::dvec3 Camera::forward() const {
    const glm::dvec3 d = target - position;
    const double len = glm::length(d);
    return len > 0 ? d / len : glm::dvec3(0, 0, -1);
}

glm::dvec3 Camera::right() const {
    glm::dvec3 r = glm::cross(forward(), up);
    if (glm::length(r) < 1e-9) {
        r = glm::cross(forward(), glm::dvec3(0, 0, -1));
    }
    return glm::normalize(r);
}

glm::dmat4 Camera::view() const {
    const glm::dvec3 f = forward();
    const glm::dvec3 r = right();
    return glm::lookAt(position, position + f, glm::cross(r, f));
}

glm::dmat4 Camera::projection(double aspect) const {
    aspect = aspect > 0 ? aspect : 1.0;
    if (orthoHeight > 0) {
        const double h = orthoHeight * 0.5;
        const double w = h * aspect;
        return glm::ortho(-w, w, -h, h, nearPlane, farPlane);
    }
    return glm::perspective(fovY, aspect, nearPlane, farPlane);
}

glm::dmat4 Camera::viewProjection(double aspect) const {
    return projection(aspect) * view();
}

Camera CameraRig::at(double seconds, const glm::dvec3& followed) const {
    CameraKey k = base;
    switch (kind) {
        case Kind::Fixed:
            break;
        case Kind::Orbit:
            if (orbitSeconds != 0.0) {
                k.yaw += 2.0 * std::numbers::pi * seconds / orbitSeconds;
            }
            break;
        case Kind::Path:
            if (!path.empty()) {
                k = samplePath(path, seconds);
            }
            break;
    }
    Camera cam;
    cam.fovY = fovY;
    cam.target = k.focus + (follow ? glm::dvec3(followed.x, 0.0, followed.z) : glm::dvec3(0.0));
    const double pitch = std::clamp(k.pitch, -kMaxPitch, kMaxPitch);
    cam.position =
        cam.target + k.distance * glm::dvec3(std::sin(k.yaw) * std::cos(pitch), std::sin(pitch),
                                             std::cos(k.yaw) * std::cos(pitch));
    return cam;
}

Result<std::vector<CameraKey>> parseCameraPath(std::string_view text) {
    std::vector<CameraKey> keys;
    int lineNo = 0;
    for (std::string_view line : split(text, '\n')) {
        ++lineNo;
        if (const std::size_t hash = line.find('#'); hash != std::string_view::npos) {
            line = line.substr(0, hash);
        }
        line = trim(line);
        if (line.empty()) {
            continue;
        }
        auto key = keyFrom(fields(line), "camera path line " + std::to_string(lineNo) + ": ");
        if (!key) {
            return tl::unexpected(key.error());
        }
        keys.push_back(*key);
    }
    if (auto st = checkPath(keys); !st) {
        return tl::unexpected(st.error());
    }
    return keys;
}

Result<std::vector<CameraKey>> loadCameraPath(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) {
        return fail(Errc::NotFound, "camera path: cannot open " + file.string());
    }
    // At most 1 MiB + 1 byte is read: a huge file (or /dev/zero) is refused, not buffered.
    constexpr std::size_t kMax = 1u << 20;
    std::string text(kMax + 1, '\0');
    in.read(text.data(), static_cast<std::streamsize>(text.size()));
    text.resize(static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMax) {
        return fail(Errc::TooLarge, "camera path: " + file.string() + " is over 1 MiB");
    }
    auto keys = parseCameraPath(text);
    if (!keys) {
        return fail(keys.error().code, file.string() + ": " + keys.error().message);
    }
    return keys;
}

Result<CameraRig> parseCameraSpec(std::string_view spec, bool followByDefault) {
    CameraRig rig;
    rig.follow = followByDefault;
    spec = trim(spec);
    if (spec.empty()) {
        return rig;
    }
    for (std::string_view item : split(spec, ',')) {
        item = trim(item);
        const std::size_t eq = item.find('=');
        if (eq == std::string_view::npos) {
            return fail(Errc::ParseError,
                        "camera: '" + std::string(item) + "' is not key=value (yaw=DEG, ...)");
        }
        const std::string_view key = trim(item.substr(0, eq));
        const std::string_view value = trim(item.substr(eq + 1));
        if (key == "path") {
            auto keys = loadCameraPath(std::filesystem::path(std::string(value)));
            if (!keys) {
                return tl::unexpected(keys.error());
            }
            rig.kind = CameraRig::Kind::Path;
            rig.path = std::move(*keys);
            continue;
        }
        if (key == "keys") {
            std::vector<CameraKey> keys;
            for (std::string_view k : split(value, ';')) {
                auto parsed = keyFrom(split(trim(k), ':'), "camera keys: ");
                if (!parsed) {
                    return tl::unexpected(parsed.error());
                }
                keys.push_back(*parsed);
            }
            if (auto st = checkPath(keys); !st) {
                return tl::unexpected(st.error());
            }
            rig.kind = CameraRig::Kind::Path;
            rig.path = std::move(keys);
            continue;
        }
        auto n = number(key, value);
        if (!n) {
            return tl::unexpected(n.error());
        }
        if (key == "yaw") {
            rig.base.yaw = *n * kDeg;
        } else if (key == "pitch") {
            rig.base.pitch = *n * kDeg;
        } else if (key == "distance") {
            rig.base.distance = *n;
        } else if (key == "height") {
            rig.base.focus.y = *n;
        } else if (key == "fov") {
            if (!(*n > 1.0 && *n < 170.0)) {
                return fail(Errc::InvalidArgument, "camera: fov must be within 1..170 degrees");
            }
            rig.fovY = *n * kDeg;
        } else if (key == "orbit") {
            if (*n == 0.0) {
                return fail(Errc::InvalidArgument,
                            "camera: orbit=0 (seconds per turn) is not a "
                            "turn; leave orbit out for a fixed camera");
            }
            rig.kind = CameraRig::Kind::Orbit;
            rig.orbitSeconds = *n;
        } else if (key == "follow") {
            rig.follow = *n != 0.0;
        } else {
            return fail(Errc::ParseError,
                        "camera: unknown key '" + std::string(key) +
                            "' (yaw, pitch, distance, height, fov, orbit, follow, keys, path)");
        }
    }
    if (rig.orbitSeconds != 0.0 && !rig.path.empty()) {
        return fail(Errc::InvalidArgument, "camera: orbit and a path exclude each other");
    }
    if (auto st = checkKey(rig.base, "camera: "); !st) {
        return tl::unexpected(st.error());
    }
    return rig;
}

}  // namespace puppet::scene
