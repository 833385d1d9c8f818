#include <algorithm>
#include <cmath>
#include <new>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include <puppet/annotation/Document.hpp>
#include <puppet/base/BinaryIO.hpp>
#include <puppet/rig/Build.hpp>
#include <puppet/rig/RigFile.hpp>

namespace puppet::rig {

namespace {

// Payload layout, version 1 (little-endian, as BinaryIO writes):
//   string name | u64 #segments { i32 id, parent } | i32 w, h | f64 rootPx[2] | f64 heightPx,
//   legLengthPx | i32 background | u8 viewsShared | u64 #textures { i32 ox, oy, w, h | bytes png }
//   | (1 if shared else 2) views { u8 side | f64 rootPx[2] | dvec2 joints[] | u8 limbs[] |
//     u64 #variants { u8 dl, dr | i32 front, back | dvec2 rest[] | vec2 uv[] | u32x3 tri[] |
//       i32 handle[] | u8 triBone[] | f32 triBoneDist[] | i16 triSeg[] | u32 handleVertices[] |
//       i8 handleJoint[] } |
//     u64 #parts { i32 partId, parentLayer, maskedAncestor, enclosingSegment, texture |
//       i32 box[4] | f64 anchor[2] | u8 effDir, mirrored, translate, enclosed, hideOnBack,
//       drawn | i32 depth | f64 keyLeft[9], keyRight[9] (column-major) | i32 attachSegment } }
constexpr std::uint64_t kMaxTextures = 2048;
constexpr int kMaxTextureSide = 16384;

// A texture's origin, in drawing pixels, is within kMaxTextureSide of the drawing's (no abs():
// INT_MIN has no absolute value).
bool originFits(long long v) {
    return v >= -kMaxTextureSide && v <= kMaxTextureSide;
}
// All textures together, decoded (4 bytes a pixel: 256 MiB). A kiosk rig has a few million.
constexpr std::uint64_t kMaxTexturePixels = std::uint64_t{64} << 20;
constexpr std::uint64_t kMaxPngBytes = 256u << 20;
constexpr std::uint64_t kMaxVariants = 4;
// Per mesh: the triangulator stops at 50000 vertices (triangulate::Options::maxVertices). Its
// ARAP step-1 map is dense (2 x vertices x 2 x handles doubles), so all meshes of a file
// together hold at most kMaxFileVertices (a real rig has a few thousand): a 131072-vertex grid
// took 50 s and 856 MB to load, and eight of them were allowed.
constexpr std::uint64_t kMaxVertices = 50000;
constexpr std::uint64_t kMaxFileVertices = 200000;
constexpr std::uint64_t kMaxParts = 1024;
constexpr std::uint64_t kMaxName = 4096;
constexpr std::uint64_t kMaxSegments = 256;

// Reading helpers that turn a failed read into an early return.
tl::unexpected<Error> bad(const std::string& what) {
    return fail(Errc::Corrupt, "rig file: " + what);
}

bool finite(glm::dvec2 v) {
    return std::isfinite(v.x) && std::isfinite(v.y);
}

// A triangulated planar region: triangles all turning the same way, each directed edge used
// once (two triangles at most share an edge, from opposite sides), and no more area than the
// mesh's bounding box holds. Triangles joining arbitrary vertices fail this; factorizing them
// grew as the cube of the vertex count (4000 vertices: 66 s) before the overlap was noticed.
std::string planarProblem(const Mesh& m) {
    double total = 0;
    int sign = 0;
    glm::dvec2 lo = m.rest[0], hi = m.rest[0];
    for (const auto& v : m.rest) {
        lo = glm::min(lo, v);
        hi = glm::max(hi, v);
    }
    std::vector<std::uint64_t> edges;
    edges.reserve(3 * m.triangles.size());
    for (const auto& t : m.triangles) {
        if (t[0] >= m.rest.size() || t[1] >= m.rest.size() || t[2] >= m.rest.size()) {
            return "a triangle uses a vertex it does not have";  // (the writer's input)
        }
        const glm::dvec2 a = m.rest[t[0]], b = m.rest[t[1]], c = m.rest[t[2]];
        const double area2 = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
        const int s = area2 > 0 ? 1 : area2 < 0 ? -1 : 0;
        if (s == 0 || (sign != 0 && s != sign)) {
            return "its triangles do not all turn the same way";
        }
        sign = s;
        total += std::abs(area2) / 2;
        for (std::size_t k = 0; k < 3; ++k) {
            edges.push_back(std::uint64_t{t[k]} << 32 | t[(k + 1) % 3]);
        }
    }
    std::sort(edges.begin(), edges.end());
    if (std::adjacent_find(edges.begin(), edges.end()) != edges.end()) {
        return "its triangles overlap (an edge is used twice the same way)";
    }
    const double box = (hi.x - lo.x) * (hi.y - lo.y);
    if (total > box * (1 + 1e-9) + 1e-9) {
        return "its triangles overlap (more area than its bounding box)";
    }
    return {};
}

// What a rig's geometry must keep to beyond finite numbers, checked by the writer and the
// reader alike (a saved character must load again): positions near the drawing (within 4
// drawing sizes, as annotations), a figure at least a pixel tall, keyviews an annotation could
// give, segment references that exist, planar meshes, and a vertex budget. A file within these
// can still be damaged, but loads in bounded time and memory and draws no non-finite vertex
// (a height of 1e-300 px or a joint at 1e200 did).
Status checkGeometry(const Rig& rig) {
    const double extent = 4.0 * std::max(rig.imageSize.width, rig.imageSize.height);
    const auto near = [extent](glm::dvec2 v) {
        return std::abs(v.x) <= extent && std::abs(v.y) <= extent;
    };
    std::vector<std::int32_t> ids;
    for (const auto& s : rig.segments) {
        ids.push_back(s.id);
    }
    std::sort(ids.begin(), ids.end());
    if (std::adjacent_find(ids.begin(), ids.end()) != ids.end() ||
        std::binary_search(ids.begin(), ids.end(), -1)) {
        return bad("two segments have the same id (or one is -1)");
    }
    const auto known = [&ids](std::int32_t id) {
        return id == -1 || std::binary_search(ids.begin(), ids.end(), id);
    };
    if (!near(rig.rootPx) || !(rig.heightPx >= 1) || !(rig.heightPx <= extent) ||
        !(rig.legLengthPx >= 0) || !(rig.legLengthPx <= extent)) {
        return bad("the rig's root, height or leg length is far from its drawing's");
    }
    std::uint64_t vertices = 0;
    for (std::size_t vi = 0; vi < (rig.viewsShared ? 1u : 2u); ++vi) {
        const View& v = rig.views[vi];
        if (!near(v.rootPx)) {
            return bad("a view's root is far off the drawing");
        }
        for (std::size_t j = 0; j < kJointCount; ++j) {
            if (!near(v.joints[j])) {
                return bad("joint " + std::string(kJointNames[j]) + " is far off the drawing");
            }
        }
        for (const auto& var : v.variants) {
            const Mesh& m = var.mesh;
            vertices += m.rest.size();
            if (vertices > kMaxFileVertices) {
                return fail(Errc::TooLarge, "rig file: the meshes have more than " +
                                                std::to_string(kMaxFileVertices) +
                                                " vertices together");
            }
            for (const auto& p : m.rest) {
                if (!near(p)) {
                    return bad("a mesh vertex is far off the drawing");
                }
            }
            for (const std::int16_t s : m.triSeg) {
                if (!known(s)) {
                    return bad("a triangle names segment " + std::to_string(s) +
                               ", which the rig does not have");
                }
            }
            if (m.rest.empty() || m.triangles.empty()) {
                continue;  // the reader refuses this with its own message
            }
            if (const std::string p = planarProblem(m); !p.empty()) {
                return bad("a mesh is not planar: " + p);
            }
        }
        for (std::size_t i = 0; i < v.parts.size(); ++i) {
            const PartLayer& p = v.parts[i];
            const std::string name = "part layer " + std::to_string(i);
            if (!near(p.anchor)) {
                return bad(name + "'s anchor is far off the drawing");
            }
            if (!known(p.enclosingSegment) || !known(p.attachSegment)) {
                return bad(name + " names a segment the rig does not have");
            }
            // As an annotation may give them (the builder makes them from one).
            if (!annotation::keyviewProblem(p.keyLeft, extent).empty() ||
                !annotation::keyviewProblem(p.keyRight, extent).empty()) {
                return bad(name + "'s keyview is not an affine transform near its drawing");
            }
        }
    }
    return {};
}

void putMat3(bin::Writer& w, const glm::dmat3& m) {
    for (int c = 0; c < 3; ++c) {
        for (int r = 0; r < 3; ++r) {
            w.put<double>(m[c][r]);
        }
    }
}

Status getMat3(bin::Reader& r, glm::dmat3& m) {
    for (int c = 0; c < 3; ++c) {
        for (int rr = 0; rr < 3; ++rr) {
            double v = 0;
            if (auto s = r.get(v); !s) {
                return s;
            }
            if (!std::isfinite(v)) {
                return bad("a keyview transform is not finite");
            }
            m[c][rr] = v;
        }
    }
    return {};
}

Status getDir(bin::Reader& r, Dir& d) {
    std::uint8_t v = 0;
    if (auto s = r.get(v); !s) {
        return s;
    }
    if (v > 2) {
        return bad("direction " + std::to_string(v) + " is not none/left/right");
    }
    d = static_cast<Dir>(v);
    return {};
}

Status getBool(bin::Reader& r, bool& b) {
    std::uint8_t v = 0;
    if (auto s = r.get(v); !s) {
        return s;
    }
    if (v > 1) {
        return bad("flag " + std::to_string(v) + " is not 0 or 1");
    }
    b = v != 0;
    return {};
}

std::uint32_t be32(std::span<const std::uint8_t> b, std::size_t at) {
    return (std::uint32_t(b[at]) << 24) | (std::uint32_t(b[at + 1]) << 16) |
           (std::uint32_t(b[at + 2]) << 8) | std::uint32_t(b[at + 3]);
}

// A PNG of exactly w x h pixels, 8-bit RGBA (checked from its header before decoding).
Status decodePng(const std::vector<std::uint8_t>& png, int w, int h, cv::Mat4b& out) {
    static constexpr std::uint8_t kSig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (png.size() < 33 || !std::equal(kSig, kSig + 8, png.begin()) ||
        be32(png, 12) != 0x49484452u /* IHDR */) {
        return bad("a texture is not a PNG image");
    }
    if (be32(png, 16) != static_cast<std::uint32_t>(w) ||
        be32(png, 20) != static_cast<std::uint32_t>(h) || png[24] != 8 || png[25] != 6) {
        return bad("a texture's PNG header does not match its record (" + std::to_string(w) + "x" +
                   std::to_string(h) + " RGBA8)");
    }
    cv::Mat img;
    try {
        img = cv::imdecode(png, cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception&) {
        img.release();
    }
    if (img.empty() || img.type() != CV_8UC4 || img.cols != w || img.rows != h) {
        return bad("a texture's PNG data is damaged");
    }
    out = img;
    return {};
}

void writeView(bin::Writer& w, const View& v) {
    w.put<std::uint8_t>(static_cast<std::uint8_t>(v.side));
    w.put(v.rootPx.x);
    w.put(v.rootPx.y);
    w.putArray(std::span<const glm::dvec2>(v.joints));
    std::vector<std::uint8_t> limbs;
    for (const auto& l : v.limbs) {
        for (Joint j : l) {
            limbs.push_back(static_cast<std::uint8_t>(j));
        }
    }
    w.putArray(std::span<const std::uint8_t>(limbs));
    w.put<std::uint64_t>(v.variants.size());
    for (const auto& var : v.variants) {
        w.put<std::uint8_t>(static_cast<std::uint8_t>(var.feet.dl));
        w.put<std::uint8_t>(static_cast<std::uint8_t>(var.feet.dr));
        w.put<std::int32_t>(var.textureFront);
        w.put<std::int32_t>(var.textureBack);
        const Mesh& m = var.mesh;
        w.putArray(std::span<const glm::dvec2>(m.rest));
        w.putArray(std::span<const glm::vec2>(m.uv));
        w.putArray(std::span<const std::array<std::uint32_t, 3>>(m.triangles));
        w.putArray(std::span<const std::int32_t>(m.handle));
        w.putArray(std::span<const std::uint8_t>(m.triBone));
        w.putArray(std::span<const float>(m.triBoneDist));
        w.putArray(std::span<const std::int16_t>(m.triSeg));
        w.putArray(std::span<const std::uint32_t>(var.handleVertices));
        w.putArray(std::span<const std::int8_t>(var.handleJoint));
    }
    w.put<std::uint64_t>(v.parts.size());
    for (const auto& p : v.parts) {
        w.put<std::int32_t>(p.partId);
        w.put<std::int32_t>(p.parentLayer);
        w.put<std::int32_t>(p.maskedAncestor);
        w.put<std::int32_t>(p.enclosingSegment);
        w.put<std::int32_t>(p.texture);
        w.put<std::int32_t>(p.box.x);
        w.put<std::int32_t>(p.box.y);
        w.put<std::int32_t>(p.box.width);
        w.put<std::int32_t>(p.box.height);
        w.put(p.anchor.x);
        w.put(p.anchor.y);
        w.put<std::uint8_t>(static_cast<std::uint8_t>(p.effDir));
        w.put<std::uint8_t>(p.mirrored);
        w.put<std::uint8_t>(static_cast<std::uint8_t>(p.translate));
        w.put<std::uint8_t>(p.enclosed);
        w.put<std::uint8_t>(p.hideOnBack);
        w.put<std::uint8_t>(p.drawn);
        w.put<std::int32_t>(p.depth);
        putMat3(w, p.keyLeft);
        putMat3(w, p.keyRight);
        w.put<std::int32_t>(p.attachSegment);
    }
}

Status readView(bin::Reader& r, View& v, std::size_t nTextures,
                const std::vector<cv::Size>& textureSizes) {
    std::uint8_t side = 0;
    PUPPET_TRY(r.get(side));
    if (side != 1 && side != 2) {
        return bad("a view's side is not left or right");
    }
    v.side = static_cast<Dir>(side);
    PUPPET_TRY(r.get(v.rootPx.x));
    PUPPET_TRY(r.get(v.rootPx.y));
    if (!finite(v.rootPx)) {
        return bad("a view's root is not finite");
    }
    std::vector<glm::dvec2> joints;
    PUPPET_TRY(r.getArray(joints, kJointCount));
    if (joints.size() != kJointCount) {
        return bad("a view has " + std::to_string(joints.size()) + " joints, not 16");
    }
    for (std::size_t j = 0; j < joints.size(); ++j) {
        if (!finite(joints[j])) {
            return bad("joint " + std::string(kJointNames[j]) + " is not finite");
        }
        v.joints[j] = joints[j];
    }
    std::vector<std::uint8_t> limbs;
    PUPPET_TRY(r.getArray(limbs, 3 * kLimbCount));
    if (limbs.size() != 3 * kLimbCount) {
        return bad("a view's limbs table is incomplete");
    }
    for (std::size_t k = 0; k < limbs.size(); ++k) {
        if (limbs[k] >= kJointCount) {
            return bad("a limb names joint " + std::to_string(limbs[k]));
        }
        v.limbs[k / 3][k % 3] = static_cast<Joint>(limbs[k]);
    }
    std::uint64_t nVar = 0;
    PUPPET_TRY(r.get(nVar));
    if (nVar < 1 || nVar > kMaxVariants) {
        return bad("a view has " + std::to_string(nVar) + " variants (1 to 4 allowed)");
    }
    v.variants.resize(static_cast<std::size_t>(nVar));
    for (auto& var : v.variants) {
        PUPPET_TRY(getDir(r, var.feet.dl));
        PUPPET_TRY(getDir(r, var.feet.dr));
        PUPPET_TRY(r.get(var.textureFront));
        PUPPET_TRY(r.get(var.textureBack));
        for (int t : {var.textureFront, var.textureBack}) {
            if (t < 0 || static_cast<std::size_t>(t) >= nTextures) {
                return bad("a variant names texture " + std::to_string(t) + " of " +
                           std::to_string(nTextures));
            }
        }
        if (textureSizes[static_cast<std::size_t>(var.textureFront)] !=
            textureSizes[static_cast<std::size_t>(var.textureBack)]) {
            return bad("a variant's front and back textures differ in size");
        }
        Mesh& m = var.mesh;
        PUPPET_TRY(r.getArray(m.rest, kMaxVertices));
        PUPPET_TRY(r.getArray(m.uv, kMaxVertices));
        PUPPET_TRY(r.getArray(m.triangles, 2 * kMaxVertices));
        std::vector<std::int32_t> handle;
        PUPPET_TRY(r.getArray(handle, kJointCount));
        PUPPET_TRY(r.getArray(m.triBone, 2 * kMaxVertices));
        PUPPET_TRY(r.getArray(m.triBoneDist, 2 * kMaxVertices));
        PUPPET_TRY(r.getArray(m.triSeg, 2 * kMaxVertices));
        PUPPET_TRY(r.getArray(var.handleVertices, kJointCount));
        PUPPET_TRY(r.getArray(var.handleJoint, kJointCount));
        const std::size_t nV = m.rest.size(), nF = m.triangles.size();
        if (nV < 3 || nF < 1) {
            return bad("a mesh has " + std::to_string(nV) + " vertices and " + std::to_string(nF) +
                       " triangles");
        }
        if (m.uv.size() != nV || m.triBone.size() != nF || m.triBoneDist.size() != nF ||
            m.triSeg.size() != nF || handle.size() != kJointCount ||
            var.handleJoint.size() != var.handleVertices.size()) {
            return bad("a mesh's arrays disagree in length");
        }
        for (std::size_t i = 0; i < nV; ++i) {
            if (!finite(m.rest[i]) || !std::isfinite(m.uv[i].x) || !std::isfinite(m.uv[i].y)) {
                return bad("mesh vertex " + std::to_string(i) + " is not finite");
            }
        }
        for (const auto& t : m.triangles) {
            for (std::uint32_t k : t) {
                if (k >= nV) {
                    return bad("a triangle uses vertex " + std::to_string(k) + " of " +
                               std::to_string(nV));
                }
            }
        }
        for (std::size_t f = 0; f < nF; ++f) {
            if (m.triBone[f] >= kJointCount || !std::isfinite(m.triBoneDist[f])) {
                return bad("triangle " + std::to_string(f) + " has a bad bone label");
            }
        }
        for (std::size_t j = 0; j < kJointCount; ++j) {
            if (handle[j] < -1 || handle[j] >= static_cast<std::int32_t>(nV)) {
                return bad("handle of " + std::string(kJointNames[j]) + " is out of range");
            }
            m.handle[j] = handle[j];
        }
        for (std::size_t k = 0; k < var.handleVertices.size(); ++k) {
            if (var.handleVertices[k] >= nV || var.handleJoint[k] < 0 ||
                var.handleJoint[k] >= kJointCount) {
                return bad("ARAP handle " + std::to_string(k) + " is out of range");
            }
        }
        if (var.handleVertices.size() < 2) {
            return bad("a mesh has fewer than two handles");
        }
    }
    std::uint64_t nParts = 0;
    PUPPET_TRY(r.get(nParts));
    if (nParts > kMaxParts) {
        return bad(std::to_string(nParts) + " part layers exceed the limit");
    }
    v.parts.resize(static_cast<std::size_t>(nParts));
    for (std::size_t i = 0; i < v.parts.size(); ++i) {
        PartLayer& p = v.parts[i];
        std::int32_t bx = 0, by = 0, bw = 0, bh = 0;
        PUPPET_TRY(r.get(p.partId));
        PUPPET_TRY(r.get(p.parentLayer));
        PUPPET_TRY(r.get(p.maskedAncestor));
        PUPPET_TRY(r.get(p.enclosingSegment));
        PUPPET_TRY(r.get(p.texture));
        PUPPET_TRY(r.get(bx));
        PUPPET_TRY(r.get(by));
        PUPPET_TRY(r.get(bw));
        PUPPET_TRY(r.get(bh));
        PUPPET_TRY(r.get(p.anchor.x));
        PUPPET_TRY(r.get(p.anchor.y));
        PUPPET_TRY(getDir(r, p.effDir));
        PUPPET_TRY(getBool(r, p.mirrored));
        std::uint8_t tr = 0;
        PUPPET_TRY(r.get(tr));
        if (tr > 2) {
            return bad("a part's translate mode is " + std::to_string(tr));
        }
        p.translate = static_cast<annotation::Translate>(tr);
        PUPPET_TRY(getBool(r, p.enclosed));
        PUPPET_TRY(getBool(r, p.hideOnBack));
        PUPPET_TRY(getBool(r, p.drawn));
        PUPPET_TRY(r.get(p.depth));
        PUPPET_TRY(getMat3(r, p.keyLeft));
        PUPPET_TRY(getMat3(r, p.keyRight));
        PUPPET_TRY(r.get(p.attachSegment));
        const auto self = static_cast<std::int32_t>(i);
        if (p.parentLayer < -1 || p.parentLayer >= self || p.maskedAncestor < -1 ||
            p.maskedAncestor >= self) {
            return bad("part layer " + std::to_string(i) + " refers to a later layer");
        }
        if (p.texture < -1 || p.texture >= static_cast<std::int32_t>(nTextures)) {
            return bad("part layer " + std::to_string(i) + " names texture " +
                       std::to_string(p.texture));
        }
        if (p.texture >= 0 &&
            textureSizes[static_cast<std::size_t>(p.texture)] != cv::Size(bw, bh)) {
            return bad("part layer " + std::to_string(i) + " box does not match its texture");
        }
        if (bw < 0 || bh < 0 || p.depth < 0 || p.depth > static_cast<std::int32_t>(kMaxParts) ||
            !finite(p.anchor)) {
            return bad("part layer " + std::to_string(i) + " has a bad box, depth or anchor");
        }
        p.box = cv::Rect(bx, by, bw, bh);
    }
    return {};
}

}  // namespace

Result<std::vector<std::uint8_t>> encode(const Rig& rig) {
    // The writer refuses what the reader would: a saved character must load again.
    if (rig.textures.size() > kMaxTextures) {
        return fail(Errc::TooLarge, "rig file: " + std::to_string(rig.textures.size()) +
                                        " textures, more than a rig file holds (" +
                                        std::to_string(kMaxTextures) + ")");
    }
    std::uint64_t pixels = 0;
    for (const auto& t : rig.textures) {
        if (t.rgba.cols > kMaxTextureSide || t.rgba.rows > kMaxTextureSide) {
            return fail(Errc::TooLarge, "rig file: a texture of " + std::to_string(t.rgba.cols) +
                                            "x" + std::to_string(t.rgba.rows) +
                                            " px is larger than a rig file holds");
        }
        if (!originFits(t.origin.x) || !originFits(t.origin.y)) {
            return fail(Errc::TooLarge, "rig file: a texture at (" + std::to_string(t.origin.x) +
                                            ", " + std::to_string(t.origin.y) +
                                            ") lies farther off the drawing than a rig file holds");
        }
        pixels += static_cast<std::uint64_t>(t.rgba.cols) * static_cast<std::uint64_t>(t.rgba.rows);
    }
    if (pixels > kMaxTexturePixels) {
        return fail(Errc::TooLarge, "rig file: the textures add up to " + std::to_string(pixels) +
                                        " px, more than " + std::to_string(kMaxTexturePixels) +
                                        " (a smaller drawing size)");
    }
    for (const auto& view : rig.views) {
        for (const auto& var : view.variants) {
            if (var.mesh.rest.size() > kMaxVertices ||
                var.mesh.triangles.size() > 2 * kMaxVertices) {
                return fail(Errc::TooLarge, "rig file: a mesh of " +
                                                std::to_string(var.mesh.rest.size()) +
                                                " vertices is more than a rig file holds (" +
                                                std::to_string(kMaxVertices) + ")");
            }
        }
    }
    if (auto st = checkGeometry(rig); !st) {
        return tl::unexpected(st.error());
    }
    bin::Writer w;
    w.putString(rig.name);
    w.put<std::uint64_t>(rig.segments.size());
    for (const auto& s : rig.segments) {
        w.put<std::int32_t>(s.id);
        w.put<std::int32_t>(s.parent);
    }
    w.put<std::int32_t>(rig.imageSize.width);
    w.put<std::int32_t>(rig.imageSize.height);
    w.put(rig.rootPx.x);
    w.put(rig.rootPx.y);
    w.put(rig.heightPx);
    w.put(rig.legLengthPx);
    w.put<std::int32_t>(rig.background);
    w.put<std::uint8_t>(rig.viewsShared);
    w.put<std::uint64_t>(rig.textures.size());
    const std::vector<int> params{cv::IMWRITE_PNG_COMPRESSION, 1};
    for (const auto& t : rig.textures) {
        std::vector<std::uint8_t> png;
        if (t.rgba.empty() || !cv::imencode(".png", t.rgba, png, params)) {
            return fail(Errc::Internal, "rig file: a texture cannot be encoded");
        }
        if (png.size() > kMaxPngBytes) {
            return fail(Errc::TooLarge, "rig file: a texture's PNG is over " +
                                            std::to_string(kMaxPngBytes >> 20) + " MiB");
        }
        w.put<std::int32_t>(t.origin.x);
        w.put<std::int32_t>(t.origin.y);
        w.put<std::int32_t>(t.rgba.cols);
        w.put<std::int32_t>(t.rgba.rows);
        w.putBytes(png);
    }
    writeView(w, rig.views[0]);
    if (!rig.viewsShared) {
        writeView(w, rig.views[1]);
    }
    return bin::seal(kRigMagic, kRigFileVersion, w.bytes());
}

namespace {

Result<Rig> decodeChecked(std::span<const std::uint8_t> file, const LoadOptions& options) {
    auto opened = bin::open(file, kRigMagic, kRigFileVersion);
    if (!opened) {
        return tl::unexpected(opened.error());
    }
    bin::Reader r(opened->payload);
    Rig rig;
    std::int32_t w = 0, h = 0;
    PUPPET_TRY(r.getString(rig.name, kMaxName));
    std::uint64_t nSeg = 0;
    PUPPET_TRY(r.get(nSeg));
    if (nSeg > kMaxSegments) {
        return bad(std::to_string(nSeg) + " segments exceed the limit");
    }
    for (std::uint64_t i = 0; i < nSeg; ++i) {
        SegmentInfo s;
        PUPPET_TRY(r.get(s.id));
        PUPPET_TRY(r.get(s.parent));
        rig.segments.push_back(s);
    }
    for (const auto& s : rig.segments) {
        // Parents must exist and the chain must end at the figure.
        int id = s.id;
        std::size_t steps = 0;
        for (; steps <= rig.segments.size(); ++steps) {
            const auto it = std::find_if(rig.segments.begin(), rig.segments.end(),
                                         [id](const SegmentInfo& t) { return t.id == id; });
            if (it == rig.segments.end()) {
                return bad("segment " + std::to_string(s.id) + " has an unknown ancestor");
            }
            if (it->parent < 0) {
                break;
            }
            id = it->parent;
        }
        if (steps > rig.segments.size()) {
            return bad("the segment hierarchy has a cycle");
        }
    }
    PUPPET_TRY(r.get(w));
    PUPPET_TRY(r.get(h));
    if (w <= 0 || h <= 0 || w > kMaxTextureSide || h > kMaxTextureSide) {
        return bad("drawing size " + std::to_string(w) + "x" + std::to_string(h));
    }
    rig.imageSize = cv::Size(w, h);
    PUPPET_TRY(r.get(rig.rootPx.x));
    PUPPET_TRY(r.get(rig.rootPx.y));
    PUPPET_TRY(r.get(rig.heightPx));
    PUPPET_TRY(r.get(rig.legLengthPx));
    PUPPET_TRY(r.get(rig.background));
    PUPPET_TRY(getBool(r, rig.viewsShared));
    if (!finite(rig.rootPx) || !(rig.heightPx > 0) || !std::isfinite(rig.heightPx) ||
        !std::isfinite(rig.legLengthPx) || rig.legLengthPx < 0) {
        return bad("the rig's root, height or leg length is not valid");
    }
    std::uint64_t nTex = 0;
    PUPPET_TRY(r.get(nTex));
    if (nTex > kMaxTextures) {
        return bad(std::to_string(nTex) + " textures exceed the limit");
    }
    std::vector<cv::Size> sizes;
    std::uint64_t pixels = 0;
    rig.textures.resize(static_cast<std::size_t>(nTex));
    for (auto& t : rig.textures) {
        std::int32_t ox = 0, oy = 0, tw = 0, th = 0;
        PUPPET_TRY(r.get(ox));
        PUPPET_TRY(r.get(oy));
        PUPPET_TRY(r.get(tw));
        PUPPET_TRY(r.get(th));
        if (tw <= 0 || th <= 0 || tw > kMaxTextureSide || th > kMaxTextureSide || !originFits(ox) ||
            !originFits(oy)) {
            return bad("texture of " + std::to_string(tw) + "x" + std::to_string(th) + " at (" +
                       std::to_string(ox) + ", " + std::to_string(oy) + ")");
        }
        pixels += static_cast<std::uint64_t>(tw) * static_cast<std::uint64_t>(th);
        if (pixels > kMaxTexturePixels) {
            return bad("the textures add up to more than " +
                       std::to_string(kMaxTexturePixels >> 20) + " Mpx");  // before decoding
        }
        std::vector<std::uint8_t> png;
        PUPPET_TRY(r.getArray(png, kMaxPngBytes));
        PUPPET_TRY(decodePng(png, tw, th, t.rgba));
        t.origin = cv::Point(ox, oy);
        sizes.emplace_back(tw, th);
    }
    if (rig.background < -1 || rig.background >= static_cast<std::int32_t>(nTex)) {
        return bad("the background names texture " + std::to_string(rig.background));
    }
    PUPPET_TRY(readView(r, rig.views[0], rig.textures.size(), sizes));
    if (rig.viewsShared) {
        rig.views[1] = rig.views[0];
        rig.views[1].side = Dir::Right;
    } else {
        PUPPET_TRY(readView(r, rig.views[1], rig.textures.size(), sizes));
    }
    if (rig.views[0].side != Dir::Left || rig.views[1].side != Dir::Right) {
        return bad("the views are not [left, right]");
    }
    if (!r.atEnd()) {
        return bad(std::to_string(r.remaining()) + " unexpected bytes after the last view");
    }
    PUPPET_TRY(checkGeometry(rig));
    if (options.factorize) {
        if (auto s = factorize(rig); !s) {
            return fail(Errc::Corrupt, "rig file: a mesh cannot be deformed: " + s.error().message);
        }
    }
    return rig;
}

}  // namespace

Result<Rig> decode(std::span<const std::uint8_t> file, const LoadOptions& options) {
    // A file within every limit can still be more than this board has (textures are decoded,
    // meshes factorized): the kiosk gets an error for that entry, not std::terminate.
    try {
        return decodeChecked(file, options);
    } catch (const std::bad_alloc&) {
        return fail(Errc::TooLarge, "rig file: out of memory while loading it");
    } catch (const cv::Exception& e) {
        return fail(Errc::Corrupt, std::string("rig file: OpenCV: ") + e.what());
    }
}

Status save(const Rig& rig, const std::filesystem::path& path) {
    auto bytes = encode(rig);
    if (!bytes) {
        return tl::unexpected(bytes.error());
    }
    return bin::writeFile(path, *bytes);
}

Result<Rig> load(const std::filesystem::path& path, const LoadOptions& options) {
    auto bytes = bin::readFile(path, kMaxRigFileBytes);
    if (!bytes) {
        return tl::unexpected(bytes.error());
    }
    auto rig = decode(*bytes, options);
    if (!rig) {
        return fail(rig.error().code, path.string() + ": " + rig.error().message);
    }
    return rig;
}

}  // namespace puppet::rig
