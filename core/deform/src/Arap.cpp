#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <glm/geometric.hpp>

#include <puppet/deform/Arap.hpp>

namespace puppet::deform {

// Everything solve() reads. Vertex "slots": a free vertex k has slot k >= 0, handle h has slot
// -1 - h. Free unknowns are interleaved (x0, y0, x1, y1, ...), so are handle positions.
struct ArapFactors {
    std::uint32_t nV = 0, nH = 0, nU = 0;
    std::vector<std::uint32_t> handles;     // #H vertex of each handle
    std::vector<std::int32_t> slot;         // #V
    std::vector<std::uint32_t> freeVertex;  // #U vertex of each free slot
    std::vector<std::array<std::uint32_t, 3>> triangles;
    std::vector<std::array<glm::dvec2, 3>> restCentered;  // #F, corners minus the centroid
    std::vector<std::array<glm::dvec2, 3>> restEdges;     // #F, v1-v0, v2-v1, v0-v2
    // Step 1: u = step1 * q, column-major (2U) by (2H) = -G_uu^-1 G_uq (Igarashi 2005, 4.1).
    std::vector<double> step1;
    // Step 2b: P H_uu P^T = L L^T. Step 2 works in the factor's order: unknown j is free vertex
    // permVertex[j].
    std::vector<std::int32_t> perm;                    // (P b)[perm[k]] = b[k], k a free slot
    std::vector<std::uint32_t> permVertex;             // #U
    std::vector<std::array<std::int32_t, 3>> triSlot;  // #F: permuted unknown, or -1 - handle
    std::vector<double> invDiag;                       // #U: 1 / L_jj
    // The strictly lower part of L twice: by columns (back substitution gathers along a column
    // of L, a row of L^T) and by rows (forward substitution gathers along a row).
    std::vector<std::int32_t> colStart, colRow;  // #U + 1, nnz
    std::vector<double> colVal;
    std::vector<std::int32_t> rowStart, rowCol;
    std::vector<double> rowVal;
};

struct ArapScratch::Impl {
    std::size_t capV = 0, capU = 0, capH = 0;
    std::vector<double> q;         // 2 * capH
    std::vector<double> u;         // 2 * capU
    std::vector<glm::dvec2> pos1;  // capV: the step-1 mesh
    std::vector<glm::dvec2> y;     // capU: step 2b's right-hand side (permuted), then solution
};

ArapData::ArapData() = default;
ArapData::~ArapData() = default;
ArapData::ArapData(const ArapData&) = default;
ArapData& ArapData::operator=(const ArapData&) = default;
ArapData::ArapData(ArapData&&) noexcept = default;
ArapData& ArapData::operator=(ArapData&&) noexcept = default;

std::size_t ArapData::vertexCount() const {
    return factors_ ? factors_->nV : 0;
}
std::size_t ArapData::handleCount() const {
    return factors_ ? factors_->nH : 0;
}
std::size_t ArapData::triangleCount() const {
    return factors_ ? factors_->triangles.size() : 0;
}

ArapScratch::ArapScratch() : impl_(std::make_unique<Impl>()) {}
ArapScratch::~ArapScratch() = default;
ArapScratch::ArapScratch(ArapScratch&&) noexcept = default;
ArapScratch& ArapScratch::operator=(ArapScratch&&) noexcept = default;

void ArapScratch::reserveFor(const ArapData& data) {
    if (!impl_) {
        impl_ = std::make_unique<Impl>();
    }
    if (!data.valid()) {
        return;
    }
    const ArapFactors& f = data.factors();
    Impl& s = *impl_;
    s.capV = std::max<std::size_t>(s.capV, f.nV);
    s.capU = std::max<std::size_t>(s.capU, f.nU);
    s.capH = std::max<std::size_t>(s.capH, f.nH);
    s.q.resize(2 * s.capH);
    s.u.resize(2 * s.capU);
    s.pos1.resize(s.capV);
    s.y.resize(s.capU);
}

namespace {

using Triplets = std::vector<Eigen::Triplet<double>>;

double cross2(glm::dvec2 a, glm::dvec2 b) {
    return a.x * b.y - a.y * b.x;
}

std::uint32_t findRoot(std::vector<std::uint32_t>& parent, std::uint32_t i) {
    while (parent[i] != i) {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    return i;
}

// Step 1's energy vanishes exactly on the similarities of each piece of triangles joined by
// shared edges (4 degrees of freedom), so every piece must have two held vertices: handles, or
// vertices it shares with a piece already held. Pieces touching at one vertex (a bow-tie) are
// separate pieces: one of them with no handle of its own still turns and scales about the
// shared vertex, and the factorization, though it may "succeed" with a pivot near 1e-15, flings
// it away.
Status checkPiecesHeld(std::span<const std::array<std::uint32_t, 3>> triangles,
                       const std::vector<std::uint8_t>& isHandle) {
    const std::size_t nF = triangles.size();
    std::vector<std::uint32_t> parent(nF);
    std::iota(parent.begin(), parent.end(), 0u);
    struct EdgeUse {
        std::uint64_t key;
        std::uint32_t tri;
        bool operator<(const EdgeUse& o) const {
            return key < o.key || (key == o.key && tri < o.tri);
        }
    };
    std::vector<EdgeUse> edges;
    edges.reserve(nF * 3);
    for (std::uint32_t t = 0; t < nF; ++t) {
        for (int e = 0; e < 3; ++e) {
            const std::uint32_t a = triangles[t][static_cast<std::size_t>(e)];
            const std::uint32_t b = triangles[t][static_cast<std::size_t>((e + 1) % 3)];
            edges.push_back({(std::uint64_t{std::min(a, b)} << 32) | std::max(a, b), t});
        }
    }
    std::sort(edges.begin(), edges.end());
    for (std::size_t i = 1; i < edges.size(); ++i) {
        if (edges[i].key == edges[i - 1].key) {
            parent[findRoot(parent, edges[i].tri)] = findRoot(parent, edges[i - 1].tri);
        }
    }
    // Each piece's vertices, as (piece, vertex) pairs without repeats, by piece.
    std::vector<std::uint64_t> members;
    members.reserve(nF * 3);
    for (std::uint32_t t = 0; t < nF; ++t) {
        const std::uint64_t piece = findRoot(parent, t);
        for (std::uint32_t v : triangles[t]) {
            members.push_back((piece << 32) | v);
        }
    }
    std::sort(members.begin(), members.end());
    members.erase(std::unique(members.begin(), members.end()), members.end());
    const auto pieceOf = [&](std::size_t m) {
        return static_cast<std::size_t>(members[m] >> 32);
    };
    const auto vertexOf = [&](std::size_t m) {
        return static_cast<std::size_t>(members[m] & 0xffffffffu);
    };
    // Where each piece's run of members starts (pieces are triangle ids: most have none), and
    // the pieces of each vertex.
    std::vector<std::size_t> pieceStart(nF + 1, 0);
    for (std::size_t m = 0; m < members.size(); ++m) {
        ++pieceStart[pieceOf(m) + 1];
    }
    for (std::size_t k = 0; k < nF; ++k) {
        pieceStart[k + 1] += pieceStart[k];
    }
    const std::size_t nV = isHandle.size();
    std::vector<std::size_t> vertexStart(nV + 1, 0);
    for (std::size_t m = 0; m < members.size(); ++m) {
        ++vertexStart[vertexOf(m) + 1];
    }
    for (std::size_t v = 0; v < nV; ++v) {
        vertexStart[v + 1] += vertexStart[v];
    }
    std::vector<std::uint32_t> vertexPieces(members.size());
    {
        std::vector<std::size_t> fill(vertexStart.begin(), vertexStart.end() - 1);
        for (std::size_t m = 0; m < members.size(); ++m) {
            vertexPieces[fill[vertexOf(m)]++] = static_cast<std::uint32_t>(pieceOf(m));
        }
    }
    // Hold pieces from a worklist: a piece with two held vertices is held, and holds all of its
    // vertices, which may hold the pieces they touch. Each member is looked at a bounded number
    // of times: O(pieces + members).
    std::vector<std::uint8_t> held(isHandle.begin(), isHandle.end());
    std::vector<std::uint32_t> heldCount(nF, 0);
    for (std::size_t m = 0; m < members.size(); ++m) {
        heldCount[pieceOf(m)] += held[vertexOf(m)] != 0 ? 1u : 0u;
    }
    std::vector<std::uint8_t> pieceHeld(nF, 0);
    std::vector<std::uint32_t> work;
    for (std::size_t k = 0; k < nF; ++k) {
        if (heldCount[k] >= 2) {
            work.push_back(static_cast<std::uint32_t>(k));
        }
    }
    while (!work.empty()) {
        const std::uint32_t k = work.back();
        work.pop_back();
        if (pieceHeld[k]) {
            continue;
        }
        pieceHeld[k] = 1;
        for (std::size_t m = pieceStart[k]; m < pieceStart[k + 1]; ++m) {
            const std::size_t v = vertexOf(m);
            if (held[v]) {
                continue;
            }
            held[v] = 1;
            for (std::size_t q = vertexStart[v]; q < vertexStart[v + 1]; ++q) {
                const std::uint32_t other = vertexPieces[q];
                if (++heldCount[other] >= 2 && !pieceHeld[other]) {
                    work.push_back(other);
                }
            }
        }
    }
    for (std::size_t i = 0; i < members.size();) {
        const std::uint64_t piece = members[i] >> 32;
        std::size_t j = i;
        int handles = 0;
        for (; j < members.size() && (members[j] >> 32) == piece; ++j) {
            handles += isHandle[members[j] & 0xffffffffu] != 0 ? 1 : 0;
        }
        if (!pieceHeld[piece]) {
            return fail(Errc::InvalidArgument,
                        "a connected piece of the mesh (with vertex " +
                            std::to_string(members[i] & 0xffffffffu) + ") holds " +
                            std::to_string(handles) +
                            " handle(s); ARAP needs 2 in every piece (pieces touching at a "
                            "single vertex are separate pieces)");
        }
        i = j;
    }
    return {};
}

Status validate(std::span<const glm::dvec2> rest,
                std::span<const std::array<std::uint32_t, 3>> triangles,
                std::span<const std::uint32_t> handles) {
    const std::size_t nV = rest.size();
    if (nV < 3 || triangles.empty()) {
        return fail(Errc::InvalidArgument, "ARAP needs a mesh: got " + std::to_string(nV) +
                                               " vertices and " + std::to_string(triangles.size()) +
                                               " triangles");
    }
    if (nV > (1u << 24) || triangles.size() > (1u << 25)) {
        return fail(Errc::TooLarge, "ARAP mesh too large: " + std::to_string(nV) + " vertices");
    }
    if (handles.size() < 2) {
        return fail(Errc::InvalidArgument,
                    "ARAP needs at least 2 handles, got " + std::to_string(handles.size()));
    }
    for (std::size_t i = 0; i < nV; ++i) {
        if (!std::isfinite(rest[i].x) || !std::isfinite(rest[i].y)) {
            return fail(Errc::InvalidArgument, "vertex " + std::to_string(i) + " is not finite");
        }
    }
    std::vector<std::uint8_t> used(nV, 0);
    for (std::size_t t = 0; t < triangles.size(); ++t) {
        const auto& tri = triangles[t];
        for (std::uint32_t v : tri) {
            if (v >= nV) {
                return fail(Errc::InvalidArgument, "triangle " + std::to_string(t) +
                                                       " uses vertex " + std::to_string(v) +
                                                       " of " + std::to_string(nV));
            }
        }
        if (tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0]) {
            return fail(Errc::InvalidArgument,
                        "triangle " + std::to_string(t) + " repeats a vertex");
        }
        const glm::dvec2 a = rest[tri[0]], b = rest[tri[1]], c = rest[tri[2]];
        const double area2 = std::abs(cross2(b - a, c - a));
        const double scale =
            std::max({glm::dot(b - a, b - a), glm::dot(c - b, c - b), glm::dot(a - c, a - c)});
        if (!(area2 > 1e-12 * scale) || !(scale > 0)) {
            return fail(Errc::InvalidArgument,
                        "triangle " + std::to_string(t) + " is degenerate (zero area)");
        }
        for (std::uint32_t v : tri) {
            used[v] = 1;
        }
    }
    for (std::size_t i = 0; i < nV; ++i) {
        if (!used[i]) {
            return fail(Errc::InvalidArgument,
                        "vertex " + std::to_string(i) + " is not used by any triangle");
        }
    }
    std::vector<std::uint8_t> isHandle(nV, 0);
    for (std::uint32_t h : handles) {
        if (h >= nV) {
            return fail(Errc::InvalidArgument,
                        "handle vertex " + std::to_string(h) + " of " + std::to_string(nV));
        }
        if (isHandle[h]) {
            return fail(Errc::InvalidArgument, "handle vertex " + std::to_string(h) + " repeats");
        }
        isHandle[h] = 1;
    }
    return checkPiecesHeld(triangles, isHandle);
}

// Step 1's quadratic form (spec 2.9): for each triangle and cyclic ordering (i, j, k), the error
// v_k* - v_k' is A * [v_i', v_j', v_k'] with A 2 by 6; G accumulates A^T A, summed per triangle
// first (6 by 6 over its corners' x and y) so that each triangle gives at most 36 entries.
void addStep1(const ArapFactors& f, std::span<const glm::dvec2> rest, Triplets& guu,
              Triplets& guq) {
    guu.reserve(f.triangles.size() * 36);
    for (const auto& tri : f.triangles) {
        double g[6][6] = {};
        for (int o = 0; o < 3; ++o) {
            const int c[3] = {o, (o + 1) % 3, (o + 2) % 3};  // corners i, j, k
            const glm::dvec2 vi = rest[tri[static_cast<std::size_t>(c[0])]];
            const glm::dvec2 e = rest[tri[static_cast<std::size_t>(c[1])]] - vi;
            const glm::dvec2 d = rest[tri[static_cast<std::size_t>(c[2])]] - vi;
            const double ee = glm::dot(e, e);
            const double x = glm::dot(d, e) / ee;
            const double y = glm::dot(d, glm::dvec2(e.y, -e.x)) / ee;  // R90 e = (e.y, -e.x)
            // Rows of A over (vi.x, vi.y, vj.x, vj.y, vk.x, vk.y).
            const double a[2][6] = {{1 - x, -y, x, y, -1, 0}, {y, 1 - x, -y, x, 0, -1}};
            for (int p = 0; p < 6; ++p) {
                const int lp = 2 * c[p / 2] + p % 2;
                for (int q = 0; q < 6; ++q) {
                    g[lp][2 * c[q / 2] + q % 2] += a[0][p] * a[0][q] + a[1][p] * a[1][q];
                }
            }
        }
        for (int p = 0; p < 6; ++p) {
            const std::int32_t sr = f.slot[tri[static_cast<std::size_t>(p / 2)]];
            if (sr < 0) {
                continue;  // handle rows are not unknowns
            }
            for (int q = 0; q < 6; ++q) {
                if (g[p][q] == 0.0) {
                    continue;
                }
                const std::int32_t sc = f.slot[tri[static_cast<std::size_t>(q / 2)]];
                if (sc >= 0) {
                    guu.emplace_back(2 * sr + p % 2, 2 * sc + q % 2, g[p][q]);
                } else {
                    guq.emplace_back(2 * sr + p % 2, 2 * (-1 - sc) + q % 2, g[p][q]);
                }
            }
        }
    }
}

}  // namespace

Result<ArapData> precompute(std::span<const glm::dvec2> rest,
                            std::span<const std::array<std::uint32_t, 3>> triangles,
                            std::span<const std::uint32_t> handles) {
    if (auto s = validate(rest, triangles, handles); !s) {
        return tl::unexpected(s.error());
    }
    auto f = std::make_shared<ArapFactors>();
    f->nV = static_cast<std::uint32_t>(rest.size());
    f->nH = static_cast<std::uint32_t>(handles.size());
    f->nU = f->nV - f->nH;
    f->handles.assign(handles.begin(), handles.end());
    f->triangles.assign(triangles.begin(), triangles.end());
    f->slot.assign(f->nV, 0);
    for (std::uint32_t h = 0; h < f->nH; ++h) {
        f->slot[handles[h]] = -1 - static_cast<std::int32_t>(h);
    }
    for (std::uint32_t v = 0; v < f->nV; ++v) {
        if (f->slot[v] >= 0) {
            f->slot[v] = static_cast<std::int32_t>(f->freeVertex.size());
            f->freeVertex.push_back(v);
        }
    }
    const auto nF = triangles.size();
    f->restCentered.resize(nF);
    f->restEdges.resize(nF);
    for (std::size_t t = 0; t < nF; ++t) {
        const auto& tri = triangles[t];
        const glm::dvec2 c = (rest[tri[0]] + rest[tri[1]] + rest[tri[2]]) / 3.0;
        for (std::size_t i = 0; i < 3; ++i) {
            f->restCentered[t][i] = rest[tri[i]] - c;
            f->restEdges[t][i] = rest[tri[(i + 1) % 3]] - rest[tri[i]];
        }
    }
    const Eigen::Index nU = f->nU, nH = f->nH;
    if (nU == 0) {
        return fail(Errc::InvalidArgument, "every vertex is a handle: nothing to solve");
    }

    // Step 1: dense map from handle positions to free positions.
    {
        Triplets guu, guq;
        addStep1(*f, rest, guu, guq);
        Eigen::SparseMatrix<double> Guu(2 * nU, 2 * nU), Guq(2 * nU, 2 * nH);
        Guu.setFromTriplets(guu.begin(), guu.end());
        Guq.setFromTriplets(guq.begin(), guq.end());
        Eigen::SimplicialLLT<Eigen::SparseMatrix<double>, Eigen::Lower> llt(Guu);
        if (llt.info() != Eigen::Success) {
            return fail(Errc::InvalidArgument,
                        "ARAP step 1 system is not positive definite (handles too few or "
                        "coincident)");
        }
        const Eigen::MatrixXd rhs = -Eigen::MatrixXd(Guq);
        const Eigen::MatrixXd map = llt.solve(rhs);
        if (!map.allFinite()) {
            return fail(Errc::InvalidArgument, "ARAP step 1 map is not finite");
        }
        f->step1.assign(map.data(), map.data() + map.size());
    }

    // Step 2b: the edge Laplacian of the free vertices (x and y share it).
    {
        Triplets huu;
        huu.reserve(nF * 12);
        for (const auto& tri : triangles) {
            for (std::size_t e = 0; e < 3; ++e) {
                const std::int32_t si = f->slot[tri[e]];
                const std::int32_t sj = f->slot[tri[(e + 1) % 3]];
                if (si >= 0) {
                    huu.emplace_back(si, si, 1.0);
                }
                if (sj >= 0) {
                    huu.emplace_back(sj, sj, 1.0);
                }
                if (si >= 0 && sj >= 0) {
                    huu.emplace_back(si, sj, -1.0);
                    huu.emplace_back(sj, si, -1.0);
                }
            }
        }
        Eigen::SparseMatrix<double> Huu(nU, nU);
        Huu.setFromTriplets(huu.begin(), huu.end());
        Eigen::SimplicialLLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::AMDOrdering<int>>
            llt(Huu);
        if (llt.info() != Eigen::Success) {
            return fail(Errc::InvalidArgument,
                        "ARAP step 2 system is not positive definite (a piece without handles)");
        }
        const auto& indices = llt.permutationP().indices();
        f->perm.assign(indices.data(), indices.data() + indices.size());
        f->permVertex.assign(static_cast<std::size_t>(nU), 0);
        for (std::size_t k = 0; k < f->perm.size(); ++k) {
            f->permVertex[static_cast<std::size_t>(f->perm[k])] = f->freeVertex[k];
        }
        f->triSlot.resize(nF);
        for (std::size_t t = 0; t < nF; ++t) {
            for (std::size_t c = 0; c < 3; ++c) {
                const std::int32_t sl = f->slot[triangles[t][c]];
                f->triSlot[t][c] = sl >= 0 ? f->perm[static_cast<std::size_t>(sl)] : sl;
            }
        }
        const auto& L = llt.matrixL().nestedExpression();
        const auto nnz = static_cast<std::size_t>(L.nonZeros());
        std::vector<double> diag(static_cast<std::size_t>(nU), 0.0);
        f->colStart.assign(static_cast<std::size_t>(nU) + 1, 0);
        f->colRow.reserve(nnz);
        f->colVal.reserve(nnz);
        std::vector<std::int32_t> perRow(static_cast<std::size_t>(nU) + 1, 0);
        for (Eigen::Index j = 0; j < nU; ++j) {
            for (Eigen::SparseMatrix<double>::InnerIterator it(L, j); it; ++it) {
                if (it.row() == j) {
                    diag[static_cast<std::size_t>(j)] = it.value();
                } else if (it.row() > j) {
                    f->colRow.push_back(static_cast<std::int32_t>(it.row()));
                    f->colVal.push_back(it.value());
                    ++perRow[static_cast<std::size_t>(it.row()) + 1];
                }
            }
            f->colStart[static_cast<std::size_t>(j) + 1] =
                static_cast<std::int32_t>(f->colRow.size());
        }
        for (double d : diag) {
            if (!(d > 0)) {
                return fail(Errc::InvalidArgument, "ARAP step 2 factor has a zero pivot");
            }
            f->invDiag.push_back(1.0 / d);
        }
        f->rowStart.assign(static_cast<std::size_t>(nU) + 1, 0);
        for (std::size_t i = 0; i < static_cast<std::size_t>(nU); ++i) {
            f->rowStart[i + 1] = f->rowStart[i] + perRow[i + 1];
        }
        f->rowCol.assign(f->colRow.size(), 0);
        f->rowVal.assign(f->colRow.size(), 0.0);
        std::vector<std::int32_t> fill(f->rowStart.begin(), f->rowStart.end() - 1);
        for (std::size_t j = 0; j < static_cast<std::size_t>(nU); ++j) {
            for (std::int32_t p = f->colStart[j]; p < f->colStart[j + 1]; ++p) {
                const auto i = static_cast<std::size_t>(f->colRow[static_cast<std::size_t>(p)]);
                const auto at = static_cast<std::size_t>(fill[i]++);
                f->rowCol[at] = static_cast<std::int32_t>(j);
                f->rowVal[at] = f->colVal[static_cast<std::size_t>(p)];
            }
        }
    }

    ArapData data;
    data.factors_ = std::move(f);
    return data;
}

Status solve(const ArapData& data, std::span<const glm::dvec2> targets, ArapScratch& scratch,
             std::span<glm::dvec2> out, ArapStep upTo) {
    if (!data.valid()) {
        return fail(Errc::InvalidArgument, "ARAP data was not precomputed");
    }
    const ArapFactors& f = data.factors();
    if (targets.size() != f.nH || out.size() != f.nV) {
        return fail(Errc::InvalidArgument, "ARAP solve: wrong sizes (targets, out)");
    }
    ArapScratch::Impl& s = scratch.impl();
    if (s.capV < f.nV || s.capU < f.nU || s.capH < f.nH) {
        return fail(Errc::InvalidArgument, "ARAP scratch was not reserved for this mesh");
    }
    for (const glm::dvec2& t : targets) {
        if (!std::isfinite(t.x) || !std::isfinite(t.y)) {
            return fail(Errc::InvalidArgument, "ARAP solve: a handle target is not finite");
        }
    }
    const std::size_t nU = f.nU, nH = f.nH;
    glm::dvec2* pos1 = s.pos1.data();

    if (upTo != ArapStep::Laplacian) {
        for (std::size_t h = 0; h < nH; ++h) {
            s.q[2 * h] = targets[h].x;
            s.q[2 * h + 1] = targets[h].y;
        }
        const Eigen::Map<const Eigen::MatrixXd> M(f.step1.data(), static_cast<Eigen::Index>(2 * nU),
                                                  static_cast<Eigen::Index>(2 * nH));
        const Eigen::Map<const Eigen::VectorXd> q(s.q.data(), static_cast<Eigen::Index>(2 * nH));
        Eigen::Map<Eigen::VectorXd> u(s.u.data(), static_cast<Eigen::Index>(2 * nU));
        u.noalias() = M * q;
        for (std::size_t k = 0; k < nU; ++k) {
            pos1[f.freeVertex[k]] = glm::dvec2(s.u[2 * k], s.u[2 * k + 1]);
        }
        for (std::size_t h = 0; h < nH; ++h) {
            pos1[f.handles[h]] = targets[h];
        }
        if (upTo == ArapStep::Similarity) {
            std::copy(pos1, pos1 + f.nV, out.begin());
            return {};
        }
    }

    // Steps 2a + 2b: per triangle the Procrustes rotation of the rest triangle onto the step-1
    // triangle; the fitted edges R (v_j - v_i) form the right-hand side, accumulated straight
    // in the factor's order (y = P b).
    glm::dvec2* y = s.y.data();
    std::fill(y, y + nU, glm::dvec2(0.0));
    const std::size_t nF = f.triangles.size();
    for (std::size_t t = 0; t < nF; ++t) {
        double c = 1.0, sn = 0.0;
        if (upTo == ArapStep::Full) {
            const auto& tri = f.triangles[t];
            const glm::dvec2 q0 = pos1[tri[0]], q1 = pos1[tri[1]], q2 = pos1[tri[2]];
            const glm::dvec2 cq = (q0 + q1 + q2) * (1.0 / 3.0);
            const auto& p = f.restCentered[t];
            const double num =
                cross2(p[0], q0 - cq) + cross2(p[1], q1 - cq) + cross2(p[2], q2 - cq);
            const double den =
                glm::dot(p[0], q0 - cq) + glm::dot(p[1], q1 - cq) + glm::dot(p[2], q2 - cq);
            const double r2 = num * num + den * den;
            if (r2 > 0) {
                const double inv = 1.0 / std::sqrt(r2);
                c = den * inv;
                sn = num * inv;
            }
        }
        const auto& sl = f.triSlot[t];
        for (std::size_t e = 0; e < 3; ++e) {
            const glm::dvec2 re = f.restEdges[t][e];
            const glm::dvec2 d(c * re.x - sn * re.y, sn * re.x + c * re.y);
            const std::int32_t si = sl[e];
            const std::int32_t sj = sl[(e + 1) % 3];
            if (sj >= 0) {
                y[sj] += d;
                if (si < 0) {
                    y[sj] += targets[static_cast<std::size_t>(-1 - si)];
                }
            }
            if (si >= 0) {
                y[si] -= d;
                if (sj < 0) {
                    y[si] += targets[static_cast<std::size_t>(-1 - sj)];
                }
            }
        }
    }
    // P H P^T = L L^T: L z = y (rows of L), L^T w = z (columns of L), x = P^T w.
    const std::int32_t* rs = f.rowStart.data();
    const std::int32_t* rc = f.rowCol.data();
    const double* rv = f.rowVal.data();
    for (std::size_t i = 0; i < nU; ++i) {
        glm::dvec2 acc = y[i];
        for (std::int32_t p = rs[i]; p < rs[i + 1]; ++p) {
            acc -= rv[p] * y[rc[p]];
        }
        y[i] = acc * f.invDiag[i];
    }
    const std::int32_t* cs = f.colStart.data();
    const std::int32_t* cr = f.colRow.data();
    const double* cv = f.colVal.data();
    for (std::size_t j = nU; j-- > 0;) {
        glm::dvec2 acc = y[j];
        for (std::int32_t p = cs[j]; p < cs[j + 1]; ++p) {
            acc -= cv[p] * y[cr[p]];
        }
        y[j] = acc * f.invDiag[j];
    }
    for (std::size_t j = 0; j < nU; ++j) {
        out[f.permVertex[j]] = y[j];
    }
    for (std::size_t h = 0; h < nH; ++h) {
        out[f.handles[h]] = targets[h];
    }
    return {};
}

}  // namespace puppet::deform
