#pragma once

// The camera of a frame and the rigs that move it (fixed yaw, orbit, scripted path).
// World: metres, right-handed, +Y up; characters stand on the floor y = 0 around the origin and
// face +Z at the start of a clip, so yaw 0 looks at their front and yaw 180 degrees at their back.

#include <filesystem>
#include <string_view>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include <puppet/base/Result.hpp>

namespace puppet::scene {

struct Camera {
    glm::dvec3 position{0.0, 0.95, 3.3};  // world, m
    glm::dvec3 target{0.0, 0.5, 0.0};     // the point looked at, world, m
    glm::dvec3 up{0.0, 1.0, 0.0};
    double fovY = 0.5236;      // vertical field of view, radians (perspective)
    double orthoHeight = 0.0;  // > 0: orthographic, this many metres visible vertically
    double nearPlane = 0.05;   // m
    double farPlane = 200.0;   // m

    glm::dvec3 forward() const;  // unit, position -> target
    glm::dvec3 right() const;    // unit, screen-right
    glm::dmat4 view() const;     // world -> eye (OpenGL convention: looking down -Z)
    glm::dmat4 projection(double aspect) const;  // eye -> clip; aspect = width / height
    glm::dmat4 viewProjection(double aspect) const;
};

// One key of a scripted camera path. Angles in radians; the path interpolates yaw, pitch,
// distance and focus between keys (Catmull-Rom). Yaw is taken literally: keys 0 then 2 pi make
// one full turn.
struct CameraKey {
    double seconds = 0;
    double yaw = 0;                   // about +Y, CCW seen from above; 0 = camera on +Z
    double pitch = 0.14;              // > 0: camera above the focus, looking down
    double distance = 3.3;            // m from the focus
    glm::dvec3 focus{0.0, 0.5, 0.0};  // world, m (offset from the followed point when following)
};

// How the stage camera moves over time.
struct CameraRig {
    enum class Kind { Fixed, Orbit, Path };
    Kind kind = Kind::Fixed;
    CameraKey base;               // Fixed, and Orbit's start (yaw at t = 0)
    double orbitSeconds = 0;      // Orbit: seconds per turn; negative turns clockwise
    std::vector<CameraKey> path;  // Path: keys by increasing time (>= 1); clamped at the ends
    bool follow = false;  // the focus follows the characters' mean ground position (smoothed)
    double fovY = 0.5236;

    // The camera at `seconds` looking at `focus` + the key's focus (focus: the followed point
    // on the floor, or the origin).
    Camera at(double seconds, const glm::dvec3& followed) const;
};

// Parses the CLI's camera spec: comma-separated key=value pairs, e.g. "yaw=30,pitch=10",
// "yaw=0,orbit=8" or "path=moves.txt". Keys: yaw, pitch (degrees), distance (m), height (m, the
// focus height), orbit (seconds per turn), fov (degrees), follow (0/1), keys (an inline path,
// "t:yaw:pitch:distance[:height];..."), path (a path file, see parseCameraPath). An empty spec is
// the default front view. `follow` is `followByDefault` unless the spec says.
Result<CameraRig> parseCameraSpec(std::string_view spec, bool followByDefault = false);

// A scripted path as text: one key per line, "seconds yaw_deg pitch_deg distance_m [height_m]",
// '#' starts a comment; keys by strictly increasing time.
Result<std::vector<CameraKey>> parseCameraPath(std::string_view text);
Result<std::vector<CameraKey>> loadCameraPath(const std::filesystem::path& file);

}  // namespace puppet::scene
