#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>

#include <puppet/scene/Character.hpp>
#include <puppet/scene/CharacterParts.hpp>

namespace puppet::scene {
namespace {

using glm::dvec2;
using retarget::Group;

constexpr std::size_t at(Group g) {
    return static_cast<std::size_t>(g);
}

dvec2 toC(const dvec2& px, const dvec2& rootPx) {
    return {px.x - rootPx.x, rootPx.y - px.y};
}

glm::dmat2 rotation(double a) {
    const double c = std::cos(a), s = std::sin(a);
    return glm::dmat2(c, s, -s, c);  // columns
}

// Drawings are at most 8192 px a side: an anchor this far out is a broken keyview.
constexpr double kFarPx = 1e6;
// Enclosed parts nested deeper than this are clipped by their nearest 16 references only
// (stencil values 1..16).
constexpr std::size_t kMaxEnclosureDepth = 16;

// The rest triangle of `v` containing p, via the grid; -1 if none.
int locate(const VariantOrder& o, const rig::Mesh& m, const dvec2& p, double b[3]) {
    const TriangleGrid& g = o.grid;
    // In double first: a far or non-finite point must not overflow the int cast.
    const double fx = std::floor((p.x - g.origin.x) / g.cell);
    const double fy = std::floor((p.y - g.origin.y) / g.cell);
    if (!(fx >= 0 && fy >= 0 && fx < g.cols && fy < g.rows)) {
        return -1;
    }
    const int x = static_cast<int>(fx), y = static_cast<int>(fy);
    const auto c = static_cast<std::size_t>(y * g.cols + x);
    for (std::uint32_t i = g.start[c]; i < g.start[c + 1]; ++i) {
        const std::uint32_t t = g.triangles[i];
        const auto& tri = m.triangles[t];
        if (barycentric(p, m.rest[tri[0]], m.rest[tri[1]], m.rest[tri[2]], b) && b[0] >= -1e-12 &&
            b[1] >= -1e-12 && b[2] >= -1e-12) {
            return static_cast<int>(t);
        }
    }
    return -1;
}

// Spec 3.9: no triangle holds the anchor: the nearest triangle of the attach segment (all
// triangles when the segment has none), with clamped barycentrics.
int nearest(const VariantOrder& o, const rig::Mesh& m, const dvec2& p, int segment, double b[3]) {
    const std::vector<std::uint32_t>* list = nullptr;
    const auto it = std::lower_bound(o.segmentIds.begin(), o.segmentIds.end(), segment);
    if (it != o.segmentIds.end() && *it == segment) {
        list = &o.segmentTriangles[static_cast<std::size_t>(it - o.segmentIds.begin())];
    }
    double best = INFINITY;
    int bestT = -1;
    const std::size_t n = list ? list->size() : m.triangles.size();
    for (std::size_t i = 0; i < n; ++i) {
        const std::uint32_t t = list ? (*list)[i] : static_cast<std::uint32_t>(i);
        const auto& tri = m.triangles[t];
        double bb[3];
        closestBarycentric(p, m.rest[tri[0]], m.rest[tri[1]], m.rest[tri[2]], bb);
        const dvec2 q = bb[0] * m.rest[tri[0]] + bb[1] * m.rest[tri[1]] + bb[2] * m.rest[tri[2]];
        const double d = glm::dot(q - p, q - p);
        if (d < best) {
            best = d;
            bestT = static_cast<int>(t);
            b[0] = bb[0];
            b[1] = bb[1];
            b[2] = bb[2];
        }
    }
    return bestT;
}

void pushVertex(DrawList& out, const dvec2& p, float u, float v) {
    out.vertices.push_back(Vertex{static_cast<float>(p.x), static_cast<float>(p.y), u, v});
}

}  // namespace

Character::Character(const CharacterModel& model, const CharacterOptions& options)
    : model_(&model), options_(options), retargeter_(model.figure(), options.retarget) {
    for (const rig::View& view : model.rig().views) {
        for (const rig::Variant& v : view.variants) {
            scratch_.reserveFor(v.arap);
        }
    }
    targets_.resize(model.maxHandles());
    deformed_.resize(model.maxVertices());
    order_.resize(model.maxTriangles());
    parts_.resize(model.maxParts());
    const rig::Rig& rig = model.rig();
    if (rig.background >= 0 && static_cast<std::size_t>(rig.background) < rig.textures.size()) {
        // Story mode: the page in the plane z = start.z, placed so that the drawing's rest pose
        // covers its own footprint (camera on +Z: s = +X).
        const double kappa = options.retarget.figureHeightM / rig.heightPx;
        const double baseY = options.start.y + kappa * model.figure().groundPx;
        const dvec2 lo = toC({-0.5, rig.imageSize.height - 0.5}, rig.rootPx);
        const dvec2 hi = toC({rig.imageSize.width - 0.5, -0.5}, rig.rootPx);
        page_.texture = model.texture(rig.background);
        page_.worldMin = {options.start.x + kappa * lo.x, baseY + kappa * lo.y};
        page_.worldMax = {options.start.x + kappa * hi.x, baseY + kappa * hi.y};
        hasPage_ = true;
    }
    reset();
}

void Character::play(const motion::Clip& clip, const retarget::ClipBinding& binding,
                     double startSeconds) {
    clip_ = &clip;
    binding_ = &binding;
    playStart_ = startSeconds;
    retargeter_.restartMotion();
    havePose_ = false;
}

void Character::reset() {
    retargeter_.reset(options_.start);
    havePose_ = false;
    haveFrame_ = false;
    vertexCount_ = triangleCount_ = partCount_ = 0;
}

const StoryPage* Character::storyPage() const {
    return hasPage_ ? &page_ : nullptr;
}

Result<ActorPose> Character::advance(double seconds) {
    if (!clip_ || !binding_) {
        return fail(Errc::InvalidArgument, "character has no clip to play");
    }
    if (!std::isfinite(seconds)) {
        return fail(Errc::InvalidArgument, "time is not finite");
    }
    const double t = (seconds - playStart_) * options_.timeScale + options_.clipOffset;
    retarget::sampleLooped(*clip_, *binding_, t, pose_);
    havePose_ = true;
    poseSeconds_ = seconds;
    ActorPose pose;
    pose.root = retargeter_.predictRoot(*binding_, pose_.rootUnwrapped);
    // Past this the float transforms of the draw list overflow (or lose the figure to
    // rounding), and the renderer would refuse the whole frame, every character with it.
    constexpr double kMaxRootMetres = 1e6;
    if (!(std::abs(pose.root.x) < kMaxRootMetres && std::abs(pose.root.y) < kMaxRootMetres &&
          std::abs(pose.root.z) < kMaxRootMetres)) {
        return fail(Errc::InvalidArgument,
                    "the character's root left the stage (more than 1000 "
                    "km from the origin, or not finite)");
    }
    pose.height = options_.retarget.figureHeightM;
    const double kappa = options_.retarget.figureHeightM / model_->figure().heightPx;
    pose.lift = std::max(0.0, pose.root.y - options_.start.y - kappa * model_->figure().groundPx);
    return pose;
}

Status Character::append(const FrameContext& frame, DrawList& out) {
    if (auto st = update(frame.camera.position); !st) {
        return st;
    }
    return appendTo(out, frame.viewProjection);
}

Status Character::update(const glm::dvec3& camera) {
    if (!havePose_) {
        return fail(Errc::InvalidArgument, "update() before advance()");
    }
    // The planes' turn limit counts the time the audience sees (stage seconds, not clip time);
    // the retargeter ignores it on its first step after reset().
    const double dt = std::max(0.0, poseSeconds_ - steppedSeconds_);
    if (auto st =
            retargeter_.step(*binding_, pose_.points, pose_.rootUnwrapped, camera, frame_, dt);
        !st) {
        return st;
    }
    steppedSeconds_ = poseSeconds_;
    const rig::Variant& v = variant();
    const std::size_t nV = v.mesh.rest.size(), nH = v.handleVertices.size();
    for (std::size_t i = 0; i < nH; ++i) {
        targets_[i] = frame_.joints[static_cast<std::size_t>(v.handleJoint[i])];
    }
    if (auto st = deform::solve(v.arap, std::span<const glm::dvec2>(targets_).first(nH), scratch_,
                                std::span<glm::dvec2>(deformed_).first(nV));
        !st) {
        return st;
    }
    vertexCount_ = nV;

    // Spec 3.10: groups far to near; inside a limb the proximal bone first when it is in front.
    const VariantOrder& o = model_->order(frame_.view, frame_.variant);
    std::size_t n = 0;
    const auto copy = [&](const std::vector<std::uint32_t>& list) {
        std::copy(list.begin(), list.end(), order_.begin() + static_cast<std::ptrdiff_t>(n));
        n += list.size();
    };
    for (std::size_t slot = 0; slot < retarget::kGroupCount; ++slot) {
        groupStart_[slot] = static_cast<std::uint32_t>(n);
        const Group g = frame_.order.groups[slot];
        if (g == Group::Trunk) {
            copy(o.trunk);
            continue;
        }
        const auto x = static_cast<std::size_t>(retarget::groupLimb(g));
        if (frame_.order.proximalFirst[x]) {
            copy(o.proximal[x]);
            copy(o.distal[x]);
        } else {
            copy(o.distal[x]);
            copy(o.proximal[x]);
        }
    }
    groupStart_[retarget::kGroupCount] = static_cast<std::uint32_t>(n);
    triangleCount_ = n;
    updateParts();
    haveFrame_ = true;
    return {};
}

void Character::updateParts() {
    const rig::View& view = this->view();
    const rig::Mesh& mesh = variant().mesh;
    const VariantOrder& o = model_->order(frame_.view, frame_.variant);
    const bool viewDependent = options_.retarget.viewDependent;
    const double theta = viewDependent ? frame_.theta : std::numbers::pi;
    partCount_ = view.parts.size();
    for (std::size_t k = 0; k < partCount_; ++k) {
        const rig::PartLayer& layer = view.parts[k];
        PartState& s = parts_[k];
        const PartState* parent =
            layer.parentLayer >= 0 ? &parts_[static_cast<std::size_t>(layer.parentLayer)] : nullptr;
        // Spec 3.9.1: hidden on the back, and a hidden node hides its subtree.
        s.visible = !(layer.hideOnBack && frame_.back) && (!parent || parent->visible);
        // Spec 3.9.2: M_k = M_parent o (a + t + A (x - a)).
        const glm::dmat3 local = anchoredMap(
            keyviewTransform(layer.translate, layer.keyLeft, layer.keyRight, theta, frame_.view),
            layer.anchor);
        s.map = parent ? parent->map * local : local;
        s.anchor = apply(s.map, layer.anchor);
        // A part thrown far off its drawing (a broken keyview) has no triangle to ride on, and
        // barycentrics lose all precision out there: it is not drawn.
        if (!(std::abs(s.anchor.x) < kFarPx && std::abs(s.anchor.y) < kFarPx)) {
            s.triangle = -1;
            s.visible = false;
            continue;
        }
        // Spec 3.9.3: ride on the deformed triangle under the moved anchor.
        double b[3] = {1, 0, 0};
        int t = locate(o, mesh, s.anchor, b);
        if (t < 0) {
            t = nearest(o, mesh, s.anchor, layer.attachSegment, b);
        }
        s.triangle = t;
        if (t < 0) {
            s.visible = false;
            continue;
        }
        const auto& tri = mesh.triangles[static_cast<std::size_t>(t)];
        const dvec2 r0 = mesh.rest[tri[0]], r1 = mesh.rest[tri[1]], r2 = mesh.rest[tri[2]];
        const dvec2 d0 = deformed_[tri[0]], d1 = deformed_[tri[1]], d2 = deformed_[tri[2]];
        const glm::dmat2 rest(r1 - r0, r2 - r0), def(d1 - d0, d2 - d0);
        const double det = glm::determinant(rest);
        s.rotation = std::abs(det) > 0 ? polarAngle(def * glm::inverse(rest)) : 0.0;
        // An anchor off the mesh (clamped barycentrics) keeps its offset from the nearest mesh
        // point, turned with the triangle, so a keyview may move a part past the outline.
        const dvec2 onMesh = b[0] * r0 + b[1] * r1 + b[2] * r2;
        s.attach = b[0] * d0 + b[1] * d1 + b[2] * d2 + rotation(s.rotation) * (s.anchor - onMesh);
        const glm::dmat2 lk(s.map[0][0], s.map[0][1], s.map[1][0], s.map[1][1]);
        s.linear = rotation(s.rotation) * lk;
        s.group = o.triGroup[static_cast<std::size_t>(t)];
        if (layer.texture >= 0) {
            const rig::Texture& tex =
                model_->rig().textures[static_cast<std::size_t>(layer.texture)];
            const double x0 = tex.origin.x - 0.5, y0 = tex.origin.y - 0.5;
            const double x1 = x0 + tex.rgba.cols, y1 = y0 + tex.rgba.rows;
            const dvec2 corners[4] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};  // drawing px
            for (std::size_t c = 0; c < 4; ++c) {
                s.quad[c] = s.attach + s.linear * (toC(corners[c], view.rootPx) - layer.anchor);
            }
        }
    }
}

glm::dmat4 Character::modelMatrix() const {
    glm::dmat4 m(1.0);
    const double k = frame_.kappa;
    m[0] = glm::dvec4(k * frame_.s, 0.0);
    m[1] = glm::dvec4(k * frame_.up, 0.0);
    m[2] = glm::dvec4(frame_.normal, 0.0);
    m[3] = glm::dvec4(frame_.root, 1.0);
    return m;
}

DrawSize Character::drawSize() const {
    // The bounds of appendTo(), over both views and every foot variant.
    DrawSize most;
    for (const Dir side : {Dir::Left, Dir::Right}) {
        const rig::View& view = model_->rig().view(side);
        std::size_t nV = 0, nF = 0;
        for (const auto& v : view.variants) {
            nV = std::max(nV, v.mesh.rest.size());
            nF = std::max(nF, v.mesh.triangles.size());
        }
        DrawSize d;
        d.transforms = 1;
        d.textures = 1;
        d.vertices = nV;
        d.indices = 3 * nF;
        d.commands = retarget::kGroupCount;
        for (const auto& layer : view.parts) {
            if (!layer.drawn) {
                continue;
            }
            d.textures += 1;
            d.vertices += 4;
            d.indices += 6;
            d.commands += 1;
            if (layer.enclosed) {  // a segment (at most the whole figure) and a chain of quads
                d.textures += kMaxEnclosureDepth;
                d.vertices += 4 * kMaxEnclosureDepth;
                d.indices += 3 * nF + 6 * kMaxEnclosureDepth;
                d.commands += 1 + kMaxEnclosureDepth;
            }
        }
        most.textures = std::max(most.textures, d.textures);
        most.vertices = std::max(most.vertices, d.vertices);
        most.indices = std::max(most.indices, d.indices);
        most.transforms = std::max(most.transforms, d.transforms);
        most.commands = std::max(most.commands, d.commands);
    }
    return most;
}

Status Character::appendTo(DrawList& out, const glm::mat4& viewProjection) const {
    if (!haveFrame_) {
        return fail(Errc::InvalidArgument, "appendTo() before update()");
    }
    const rig::View& view = this->view();
    const rig::Variant& v = variant();
    const VariantOrder& o = model_->order(frame_.view, frame_.variant);
    const std::uint32_t bodyTexture =
        out.addTexture(model_->texture(frame_.back ? v.textureBack : v.textureFront));
    const std::uint32_t transform = out.addTransform(viewProjection * glm::mat4(modelMatrix()));
    const auto base = static_cast<std::uint32_t>(out.vertices.size());
    for (std::size_t i = 0; i < vertexCount_; ++i) {
        pushVertex(out, deformed_[i], v.mesh.uv[i].x, v.mesh.uv[i].y);
    }
    const auto pushTriangles = [&](std::span<const std::uint32_t> tris) {
        for (const std::uint32_t t : tris) {
            const auto& tri = v.mesh.triangles[t];
            out.indices.push_back(base + tri[0]);
            out.indices.push_back(base + tri[1]);
            out.indices.push_back(base + tri[2]);
        }
    };
    const auto command = [&](std::uint32_t texture, std::uint32_t first) {
        DrawCmd c;
        c.texture = texture;
        c.firstIndex = first;
        c.indexCount = static_cast<std::uint32_t>(out.indices.size()) - first;
        c.transform = transform;
        return c;
    };
    const auto pushQuad = [&](const PartState& s) {
        const auto q = static_cast<std::uint32_t>(out.vertices.size());
        pushVertex(out, s.quad[0], 0.f, 0.f);
        pushVertex(out, s.quad[1], 1.f, 0.f);
        pushVertex(out, s.quad[2], 1.f, 1.f);
        pushVertex(out, s.quad[3], 0.f, 1.f);
        for (const std::uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) {
            out.indices.push_back(q + i);
        }
    };
    const auto order = triangleOrder();
    const auto& partOrder = model_->partOrder(frame_.view);
    for (std::size_t slot = 0; slot < retarget::kGroupCount; ++slot) {
        const Group g = frame_.order.groups[slot];
        const auto first = static_cast<std::uint32_t>(out.indices.size());
        pushTriangles(order.subspan(groupStart_[slot], groupStart_[slot + 1] - groupStart_[slot]));
        if (out.indices.size() > first) {
            DrawCmd c = command(bodyTexture, first);
            c.id = kBodyId + static_cast<std::uint32_t>(g);
            out.commands.push_back(c);
        }
        // Spec 3.10: each part right after the group owning its attachment triangle, by
        // hierarchy depth then annotation id.
        for (const std::uint32_t k : partOrder) {
            const rig::PartLayer& layer = view.parts[k];
            const PartState& s = parts_[k];
            if (!layer.drawn || s.group != static_cast<int>(g)) {
                continue;
            }
            const std::uint32_t texture = out.addTexture(model_->texture(layer.texture));
            std::uint8_t clipValue = 0;
            if (layer.enclosed) {
                // Spec 3.9.4: the part's pixels within its masked ancestor's pixels as shown, so
                // an ancestor that is enclosed itself is clipped by its own reference first
                // (a pupil in an eye in a head). The chain, nearest first: masked ancestors
                // while they are enclosed, ending at a segment (or the whole figure) when a
                // reference has no mask of its own.
                std::array<int, kMaxEnclosureDepth> chain{};
                std::size_t depth = 0;
                bool segmentBase = false;
                int baseSegment = -1;
                const rig::PartLayer* cur = &layer;
                while (depth < chain.size()) {
                    const int a = cur->maskedAncestor;
                    if (a < 0 || view.parts[static_cast<std::size_t>(a)].texture < 0) {
                        segmentBase = true;
                        baseSegment = cur->enclosingSegment;
                        break;
                    }
                    chain[depth++] = a;
                    cur = &view.parts[static_cast<std::size_t>(a)];
                    if (!cur->enclosed) {
                        break;
                    }
                }
                // Outermost first: the first reference writes 1 over a cleared stencil, each
                // next one writes n + 1 where the stencil is n; the part is drawn where it is
                // the last value.
                const auto reference = [&](std::uint32_t refTexture, std::uint32_t refFirst) {
                    DrawCmd ref = command(refTexture, refFirst);
                    ref.stencilTest = clipValue;
                    ref.stencilWrite = static_cast<std::uint8_t>(clipValue + 1);
                    ref.clearStencil = clipValue == 0;
                    ref.visible = s.visible;
                    out.commands.push_back(ref);
                    ++clipValue;
                };
                if (segmentBase) {
                    const auto refFirst = static_cast<std::uint32_t>(out.indices.size());
                    // A segment reference covers its child segments (Rig::segmentWithin).
                    const auto it =
                        std::lower_bound(o.enclosureIds.begin(), o.enclosureIds.end(), baseSegment);
                    if (baseSegment >= 0 && it != o.enclosureIds.end() && *it == baseSegment) {
                        pushTriangles(o.enclosureTriangles[static_cast<std::size_t>(
                            it - o.enclosureIds.begin())]);
                    } else {
                        pushTriangles(order);
                    }
                    reference(bodyTexture, refFirst);
                }
                for (std::size_t i = depth; i-- > 0;) {
                    const auto a = static_cast<std::size_t>(chain[i]);
                    const auto refFirst = static_cast<std::uint32_t>(out.indices.size());
                    pushQuad(parts_[a]);
                    reference(out.addTexture(model_->texture(view.parts[a].texture)), refFirst);
                }
            }
            const auto partFirst = static_cast<std::uint32_t>(out.indices.size());
            pushQuad(s);
            DrawCmd c = command(texture, partFirst);
            c.stencilTest = clipValue;
            c.visible = s.visible;
            c.id = static_cast<std::uint32_t>(layer.partId) + 1;
            out.commands.push_back(c);
        }
    }
    return {};
}

}  // namespace puppet::scene
