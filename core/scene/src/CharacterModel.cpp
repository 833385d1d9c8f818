#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <string>

#include <glm/geometric.hpp>

#include <puppet/scene/CharacterModel.hpp>

namespace puppet::scene {
namespace {

std::string where(std::size_t view, std::size_t variant) {
    return std::string(view == 0 ? "left" : "right") + " view, variant " + std::to_string(variant) +
           ": ";
}

Status validateVariant(const rig::Rig& rig, const rig::Variant& v, std::size_t view,
                       std::size_t index) {
    const rig::Mesh& m = v.mesh;
    const std::size_t nV = m.rest.size(), nF = m.triangles.size();
    const std::string at = where(view, index);
    if (nV < 3 || nF < 1) {
        return fail(Errc::Corrupt, at + "empty mesh");
    }
    if (m.uv.size() != nV) {
        return fail(Errc::Corrupt, at + "uv count differs from the vertex count");
    }
    if (m.triBone.size() != nF || m.triBoneDist.size() != nF || m.triSeg.size() != nF) {
        return fail(Errc::Corrupt, at + "triangle labels do not match the triangle count");
    }
    for (const auto& t : m.triangles) {
        if (t[0] >= nV || t[1] >= nV || t[2] >= nV) {
            return fail(Errc::Corrupt, at + "a triangle indexes a missing vertex");
        }
    }
    for (const auto b : m.triBone) {
        if (b >= kJointCount) {
            return fail(Errc::Corrupt, at + "a triangle's bone label is not a joint");
        }
    }
    if (v.handleVertices.size() != v.handleJoint.size() || v.handleVertices.size() < 2) {
        return fail(Errc::Corrupt, at + "needs at least 2 handles, each with its joint");
    }
    for (std::size_t i = 0; i < v.handleVertices.size(); ++i) {
        if (v.handleVertices[i] >= nV || v.handleJoint[i] < 0 || v.handleJoint[i] >= kJointCount) {
            return fail(Errc::Corrupt, at + "handle " + std::to_string(i) + " is out of range");
        }
    }
    if (!v.arap.valid() || v.arap.vertexCount() != nV ||
        v.arap.handleCount() != v.handleVertices.size()) {
        return fail(Errc::InvalidArgument,
                    at + "has no ARAP factorization matching its mesh (load the rig with "
                         "factorization on)");
    }
    const auto textureOk = [&](int t) {
        return t >= 0 && static_cast<std::size_t>(t) < rig.textures.size() &&
               !rig.textures[static_cast<std::size_t>(t)].rgba.empty();
    };
    if (!textureOk(v.textureFront) || !textureOk(v.textureBack)) {
        return fail(Errc::Corrupt, at + "front or back texture missing");
    }
    return {};
}

Result<VariantOrder> makeOrder(const rig::Rig& rig, const rig::View& view, const rig::Variant& v) {
    using retarget::Group;
    const rig::Mesh& m = v.mesh;
    const std::size_t nF = m.triangles.size();
    VariantOrder o;
    o.triGroup.assign(nF, static_cast<std::uint8_t>(Group::Trunk));
    static constexpr Group kLimbGroup[kLimbCount] = {Group::ArmDL, Group::ArmDR, Group::LegDL,
                                                     Group::LegDR};
    for (std::uint32_t t = 0; t < nF; ++t) {
        const auto bone = static_cast<Joint>(m.triBone[t]);
        bool limb = false;
        for (std::size_t x = 0; x < kLimbCount && !limb; ++x) {
            if (bone == view.limbs[x][1]) {
                o.proximal[x].push_back(t);
                limb = true;
            } else if (bone == view.limbs[x][2]) {
                o.distal[x].push_back(t);
                limb = true;
            }
            if (limb) {
                o.triGroup[t] = static_cast<std::uint8_t>(kLimbGroup[x]);
            }
        }
        if (!limb) {
            o.trunk.push_back(t);
        }
    }
    // Far ends of a bone first (spec 3.10); ties by triangle id keep it deterministic.
    const auto byDistance = [&](std::vector<std::uint32_t>& list) {
        std::stable_sort(list.begin(), list.end(), [&](std::uint32_t a, std::uint32_t b) {
            return m.triBoneDist[a] > m.triBoneDist[b];
        });
    };
    byDistance(o.trunk);
    for (std::size_t x = 0; x < kLimbCount; ++x) {
        byDistance(o.proximal[x]);
        byDistance(o.distal[x]);
    }

    // Point-location grid of the rest mesh.
    glm::dvec2 lo = m.rest[0], hi = m.rest[0];
    for (const auto& p : m.rest) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    const glm::dvec2 ext = glm::max(hi - lo, glm::dvec2(1e-9));
    const double cell = std::max(1e-6, std::sqrt(ext.x * ext.y / static_cast<double>(nF)) * 1.5);
    TriangleGrid& g = o.grid;
    g.origin = lo;
    g.cell = cell;
    g.cols = std::clamp(static_cast<int>(std::ceil(ext.x / cell)), 1, 512);
    g.rows = std::clamp(static_cast<int>(std::ceil(ext.y / cell)), 1, 512);
    g.cell = std::max(ext.x / g.cols, ext.y / g.rows);
    const auto cellOf = [&](double value, double o0, int n) {
        return std::clamp(static_cast<int>(std::floor((value - o0) / g.cell)), 0, n - 1);
    };
    // The cells a triangle's bounding box covers: x0, x1, y0, y1 (inclusive).
    const auto cellRange = [&](std::uint32_t t) {
        const auto& tri = m.triangles[t];
        glm::dvec2 a = m.rest[tri[0]], b = a;
        for (int k = 1; k < 3; ++k) {
            a = glm::min(a, m.rest[tri[static_cast<std::size_t>(k)]]);
            b = glm::max(b, m.rest[tri[static_cast<std::size_t>(k)]]);
        }
        return std::array<int, 4>{cellOf(a.x, lo.x, g.cols), cellOf(b.x, lo.x, g.cols),
                                  cellOf(a.y, lo.y, g.rows), cellOf(b.y, lo.y, g.rows)};
    };
    // A planar mesh puts each triangle in a few cells (the cell is about 1.5 triangles wide). A
    // damaged rig of overlapping triangles could ask for nF x 512 x 512 entries: it is refused.
    const std::uint64_t maxEntries = 64 * std::uint64_t{nF} + 4096;
    std::uint64_t entries = 0;
    for (std::uint32_t t = 0; t < nF && entries <= maxEntries; ++t) {
        const auto r = cellRange(t);
        entries += std::uint64_t(r[1] - r[0] + 1) * std::uint64_t(r[3] - r[2] + 1);
    }
    if (entries > maxEntries) {
        return fail(Errc::Corrupt, "a mesh's triangles overlap (not a planar mesh)");
    }
    std::vector<std::vector<std::uint32_t>> cells(static_cast<std::size_t>(g.cols * g.rows));
    for (std::uint32_t t = 0; t < nF; ++t) {
        const auto r = cellRange(t);
        for (int y = r[2]; y <= r[3]; ++y) {
            for (int x = r[0]; x <= r[1]; ++x) {
                cells[static_cast<std::size_t>(y * g.cols + x)].push_back(t);
            }
        }
    }
    g.start.assign(cells.size() + 1, 0);
    for (std::size_t c = 0; c < cells.size(); ++c) {
        g.start[c + 1] = g.start[c] + static_cast<std::uint32_t>(cells[c].size());
        g.triangles.insert(g.triangles.end(), cells[c].begin(), cells[c].end());
    }

    for (std::uint32_t t = 0; t < nF; ++t) {
        const int s = m.triSeg[t];
        auto it = std::lower_bound(o.segmentIds.begin(), o.segmentIds.end(), s);
        const auto pos = static_cast<std::size_t>(it - o.segmentIds.begin());
        if (it == o.segmentIds.end() || *it != s) {
            o.segmentIds.insert(it, s);
            o.segmentTriangles.insert(o.segmentTriangles.begin() + static_cast<std::ptrdiff_t>(pos),
                                      std::vector<std::uint32_t>());
        }
        o.segmentTriangles[pos].push_back(t);
    }
    // Each distinct triangle segment's chain of ancestors, itself first (at most 257 chains of
    // 257 ids): an enclosure then takes whole segments' triangles, not a walk up the hierarchy
    // per triangle and enclosure (a crafted rig of 1024 enclosures took an hour that way).
    std::vector<std::vector<int>> chains(o.segmentIds.size());
    for (std::size_t i = 0; i < o.segmentIds.size(); ++i) {
        int id = o.segmentIds[i];
        for (std::size_t guard = 0; guard <= rig.segments.size() && id >= 0; ++guard) {
            chains[i].push_back(id);
            const auto it = std::find_if(rig.segments.begin(), rig.segments.end(),
                                         [id](const rig::SegmentInfo& sg) { return sg.id == id; });
            id = it == rig.segments.end() ? -1 : it->parent;
        }
    }
    for (const rig::PartLayer& p : view.parts) {
        if (p.enclosed && p.maskedAncestor < 0 && p.enclosingSegment >= 0 &&
            !std::binary_search(o.enclosureIds.begin(), o.enclosureIds.end(), p.enclosingSegment)) {
            const auto it =
                std::lower_bound(o.enclosureIds.begin(), o.enclosureIds.end(), p.enclosingSegment);
            std::vector<std::uint32_t> tris;
            for (std::size_t i = 0; i < chains.size(); ++i) {
                if (std::find(chains[i].begin(), chains[i].end(), p.enclosingSegment) !=
                    chains[i].end()) {
                    tris.insert(tris.end(), o.segmentTriangles[i].begin(),
                                o.segmentTriangles[i].end());
                }
            }
            std::sort(tris.begin(), tris.end());  // in mesh order, as one pass over it gave
            o.enclosureTriangles.insert(
                o.enclosureTriangles.begin() + (it - o.enclosureIds.begin()), std::move(tris));
            o.enclosureIds.insert(it, p.enclosingSegment);
        }
    }
    return o;
}

}  // namespace

Result<retarget::Figure> figureFromRig(const rig::Rig& rig) {
    if (!(rig.heightPx > 0) || !(rig.legLengthPx > 0)) {
        return fail(Errc::Corrupt, "rig has no figure height or leg length");
    }
    double ground = 0;
    std::array<std::array<retarget::FeetKey, retarget::kMaxVariants>, 2> keys{};
    std::array<retarget::ViewSpec, 2> specs;
    for (std::size_t vi = 0; vi < 2; ++vi) {
        const rig::View& view = rig.views[vi];
        if (view.variants.empty() || view.variants.size() > retarget::kMaxVariants) {
            return fail(Errc::Corrupt, std::string(vi == 0 ? "left" : "right") + " view has " +
                                           std::to_string(view.variants.size()) +
                                           " mesh variants (1 to 4 expected)");
        }
        for (std::size_t i = 0; i < view.variants.size(); ++i) {
            keys[vi][i] = {view.variants[i].feet.dl, view.variants[i].feet.dr};
            // The lowest mesh point in either view touches the floor (spec 3.2).
            for (const auto& p : view.variants[i].mesh.rest) {
                ground = std::max(ground, -p.y);
            }
        }
        specs[vi].rest = view.joints;
        specs[vi].limbs = view.limbs;
        specs[vi].variants =
            std::span<const retarget::FeetKey>(keys[vi]).first(view.variants.size());
    }
    return retarget::makeFigure(specs[0], specs[1], rig.heightPx, rig.legLengthPx, ground);
}

Result<CharacterModel> CharacterModel::create(const rig::Rig& rig) {
    auto figure = figureFromRig(rig);
    if (!figure) {
        return tl::unexpected(figure.error());
    }
    CharacterModel model;
    model.rig_ = &rig;
    model.figure_ = *figure;
    for (std::size_t vi = 0; vi < 2; ++vi) {
        const rig::View& view = rig.views[vi];
        if (view.variants.empty() || view.variants.size() > retarget::kMaxVariants) {
            return fail(Errc::Corrupt, std::string(vi == 0 ? "left" : "right") + " view has " +
                                           std::to_string(view.variants.size()) +
                                           " mesh variants (1 to 4 expected)");
        }
        for (std::size_t i = 0; i < view.variants.size(); ++i) {
            const rig::Variant& v = view.variants[i];
            if (auto st = validateVariant(rig, v, vi, i); !st) {
                return tl::unexpected(st.error());
            }
            model.maxVertices_ = std::max(model.maxVertices_, v.mesh.rest.size());
            model.maxTriangles_ = std::max(model.maxTriangles_, v.mesh.triangles.size());
            model.maxHandles_ = std::max(model.maxHandles_, v.handleVertices.size());
            auto order = makeOrder(rig, view, v);
            if (!order) {
                return fail(order.error().code, std::string(vi == 0 ? "left" : "right") +
                                                    " view, variant " + std::to_string(i) + ": " +
                                                    order.error().message);
            }
            model.orders_[vi].push_back(std::move(*order));
        }
        for (std::size_t k = 0; k < view.parts.size(); ++k) {
            const rig::PartLayer& p = view.parts[k];
            const auto self = static_cast<int>(k);
            if (p.parentLayer >= self || p.parentLayer < -1 || p.maskedAncestor >= self ||
                p.maskedAncestor < -1 || p.texture < -1 ||
                p.texture >= static_cast<int>(rig.textures.size()) || (p.drawn && p.texture < 0)) {
                return fail(Errc::Corrupt,
                            "part layer " + std::to_string(k) + " has an index out of range");
            }
        }
        model.maxParts_ = std::max(model.maxParts_, view.parts.size());
        auto& order = model.partOrder_[vi];
        order.resize(view.parts.size());
        std::iota(order.begin(), order.end(), 0u);
        std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
            const auto& pa = view.parts[a];
            const auto& pb = view.parts[b];
            return pa.depth != pb.depth ? pa.depth < pb.depth : pa.partId < pb.partId;
        });
    }
    if (!rig.textures.empty()) {
        const std::uint64_t first = newTextureKeys(static_cast<std::uint32_t>(rig.textures.size()));
        for (std::size_t i = 0; i < rig.textures.size(); ++i) {
            const cv::Mat4b& px = rig.textures[i].rgba;
            TextureRef ref;
            ref.key = first + i;
            ref.pixels = px.empty() ? nullptr : px.ptr<std::uint8_t>(0);
            ref.width = px.cols;
            ref.height = px.rows;
            ref.stride = static_cast<int>(px.step[0]);
            model.textures_.push_back(ref);
        }
    }
    return model;
}

}  // namespace puppet::scene
