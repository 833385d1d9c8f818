#include <cmath>
#include <string>

#include <puppet/base/BinaryIO.hpp>
#include <puppet/motion/Bvh.hpp>
#include <puppet/motion/ClipFile.hpp>

namespace puppet::motion {

namespace {

constexpr std::uint64_t kMaxString = 256;

Status corrupt(const std::string& what) {
    return fail(Errc::Corrupt, "clip file: " + what);
}

}  // namespace

Status validate(const Clip& clip) {
    if (clip.frameCount == 0 || clip.frameCount > kMaxClipFrames) {
        return fail(Errc::InvalidArgument, "a clip needs 1 to " + std::to_string(kMaxClipFrames) +
                                               " frames, this one has " +
                                               std::to_string(clip.frameCount));
    }
    if (!(clip.frameTime >= kMinFrameTime) || !(clip.frameTime <= kMaxFrameTime)) {
        return fail(Errc::InvalidArgument, "the frame time must be 0.0001 to 10 seconds");
    }
    if (clip.points.size() != std::size_t{clip.frameCount} * kClipPoints) {
        return fail(Errc::InvalidArgument,
                    "a clip of " + std::to_string(clip.frameCount) + " frames needs " +
                        std::to_string(std::size_t{clip.frameCount} * kClipPoints) +
                        " points, it has " + std::to_string(clip.points.size()));
    }
    for (std::size_t i = 0; i < clip.points.size(); ++i) {
        const glm::vec3& p = clip.points[i];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
            return fail(Errc::InvalidArgument, "point " + std::to_string(i % kClipPoints) +
                                                   " of frame " + std::to_string(i / kClipPoints) +
                                                   " is not finite");
        }
    }
    const char up = clip.info.upAxis;
    if (up != 'X' && up != 'Y' && up != 'Z') {
        return fail(Errc::InvalidArgument, "the up axis must be X, Y or Z");
    }
    return {};
}

std::vector<std::uint8_t> encodeClip(const Clip& clip) {
    bin::Writer w;
    const ClipInfo& info = clip.info;
    w.put<std::uint32_t>(clip.frameCount);
    w.put<double>(clip.frameTime);
    w.put<std::uint8_t>(clip.hasToes ? 1 : 0);
    w.put<std::uint8_t>(clip.loops ? 1 : 0);
    w.putString(info.name.substr(0, kMaxString));
    w.putString(info.convention.substr(0, kMaxString));
    w.putString(info.unitName.substr(0, kMaxString));
    w.put<std::uint8_t>(static_cast<std::uint8_t>(info.upAxis));
    w.put<std::uint8_t>(info.upNegative ? 1 : 0);
    w.put<double>(info.unitScale);
    w.put<double>(info.turnDegrees);
    w.put<double>(info.maxTurnDegrees);
    w.put<double>(info.heightMetres);
    w.put<std::int32_t>(info.sourceJoints);
    w.put<std::int32_t>(info.sourceEndSites);
    w.put<std::int32_t>(info.sourceChannels);
    for (const auto& m : info.mapping) {
        w.putString(m.substr(0, kMaxString));
    }
    for (const auto& m : info.toeMapping) {
        w.putString(m.substr(0, kMaxString));
    }
    std::vector<float> xyz;
    xyz.reserve(clip.points.size() * 3);
    for (const glm::vec3& p : clip.points) {
        xyz.insert(xyz.end(), {p.x, p.y, p.z});
    }
    w.putArray(std::span<const float>(xyz));
    return bin::seal(kClipMagic, kClipFileVersion, w.bytes());
}

Result<Clip> decodeClip(std::span<const std::uint8_t> file) {
    auto opened = bin::open(file, kClipMagic, kClipFileVersion);
    if (!opened) {
        return fail(opened.error().code, "clip file: " + opened.error().message);
    }
    // The container's reserved words (bytes 12-15 and 28-31) are outside the checksum.
    for (std::size_t i : {12u, 13u, 14u, 15u, 28u, 29u, 30u, 31u}) {
        if (file[i] != 0) {
            return tl::unexpected(corrupt("reserved header bytes are not zero").error());
        }
    }
    bin::Reader r(opened->payload);
    Clip clip;
    ClipInfo& info = clip.info;
    std::uint8_t hasToes = 0;
    std::uint8_t loops = 0;
    std::uint8_t up = 0;
    std::uint8_t upNegative = 0;
    std::int32_t joints = 0;
    std::int32_t endSites = 0;
    std::int32_t channels = 0;
    Status s = r.get(clip.frameCount);
    s = s ? r.get(clip.frameTime) : s;
    s = s ? r.get(hasToes) : s;
    s = s ? r.get(loops) : s;
    s = s ? r.getString(info.name, kMaxString) : s;
    s = s ? r.getString(info.convention, kMaxString) : s;
    s = s ? r.getString(info.unitName, kMaxString) : s;
    s = s ? r.get(up) : s;
    s = s ? r.get(upNegative) : s;
    s = s ? r.get(info.unitScale) : s;
    s = s ? r.get(info.turnDegrees) : s;
    s = s ? r.get(info.maxTurnDegrees) : s;
    s = s ? r.get(info.heightMetres) : s;
    s = s ? r.get(joints) : s;
    s = s ? r.get(endSites) : s;
    s = s ? r.get(channels) : s;
    for (auto& m : info.mapping) {
        s = s ? r.getString(m, kMaxString) : s;
    }
    for (auto& m : info.toeMapping) {
        s = s ? r.getString(m, kMaxString) : s;
    }
    if (!s) {
        return fail(s.error().code, "clip file: " + s.error().message);
    }
    if (clip.frameCount == 0 || clip.frameCount > kMaxClipFrames) {
        return tl::unexpected(
            corrupt("frame count " + std::to_string(clip.frameCount) + " is out of range").error());
    }
    std::vector<float> xyz;
    if (auto a = r.getArray(xyz, std::uint64_t{clip.frameCount} * kClipPoints * 3); !a) {
        return fail(a.error().code, "clip file: points: " + a.error().message);
    }
    if (!r.atEnd()) {
        return tl::unexpected(
            corrupt(std::to_string(r.remaining()) + " unexpected bytes after the points").error());
    }
    if (xyz.size() != std::size_t{clip.frameCount} * kClipPoints * 3) {
        return tl::unexpected(corrupt("holds " + std::to_string(xyz.size() / 3) + " points for " +
                                      std::to_string(clip.frameCount) + " frames of " +
                                      std::to_string(kClipPoints))
                                  .error());
    }
    if (hasToes > 1 || loops > 1 || upNegative > 1) {
        return tl::unexpected(corrupt("a flag is neither 0 nor 1").error());
    }
    for (double v : {info.unitScale, info.turnDegrees, info.maxTurnDegrees, info.heightMetres}) {
        if (!std::isfinite(v)) {
            return tl::unexpected(corrupt("a number in its description is not finite").error());
        }
    }
    clip.hasToes = hasToes != 0;
    clip.loops = loops != 0;
    info.upAxis = static_cast<char>(up);
    info.upNegative = upNegative != 0;
    info.sourceJoints = joints;
    info.sourceEndSites = endSites;
    info.sourceChannels = channels;
    clip.points.resize(std::size_t{clip.frameCount} * kClipPoints);
    for (std::size_t i = 0; i < clip.points.size(); ++i) {
        clip.points[i] = glm::vec3(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    }
    if (auto v = validate(clip); !v) {
        return fail(Errc::Corrupt, "clip file: " + v.error().message);
    }
    return clip;
}

Status saveClip(const Clip& clip, const std::filesystem::path& path) {
    if (auto v = validate(clip); !v) {
        return v;
    }
    const auto bytes = encodeClip(clip);
    return bin::writeFile(path, bytes);
}

Result<Clip> loadClip(const std::filesystem::path& path) {
    auto bytes = bin::readFile(path, kMaxClipFileBytes);
    if (!bytes) {
        return tl::unexpected(bytes.error());
    }
    return decodeClip(*bytes);
}

}  // namespace puppet::motion
