#pragma once

// Two-step as-rigid-as-possible shape manipulation (Igarashi, Moscovich, Hughes 2005; spec 2.9)
// with hard handle constraints. Precompute once per mesh (the rig does it), solve per frame into
// caller-owned memory without allocating. Eigen stays inside Arap.cpp.
//
// Step 1 (similarity) is a precomputed dense map from the handle positions to the free vertices
// (#free*2 by #handles*2); step 2a fits one rotation per triangle; step 2b solves the x and y
// systems of the scale adjustment with one prefactored sparse Cholesky factor.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include <glm/vec2.hpp>

#include <puppet/base/Result.hpp>

namespace puppet::deform {

struct ArapFactors;  // factorizations and dense maps (Arap.cpp)

// Read-only after precompute(); shared by every character using this mesh. Copies share the
// same immutable factors (cheap, thread-safe to read).
class ArapData {
public:
    ArapData();
    ~ArapData();
    ArapData(const ArapData&);
    ArapData& operator=(const ArapData&);
    ArapData(ArapData&&) noexcept;
    ArapData& operator=(ArapData&&) noexcept;

    std::size_t vertexCount() const;
    std::size_t handleCount() const;
    std::size_t triangleCount() const;
    bool valid() const { return factors_ != nullptr; }
    const ArapFactors& factors() const { return *factors_; }

private:
    friend Result<ArapData> precompute(std::span<const glm::dvec2>,
                                       std::span<const std::array<std::uint32_t, 3>>,
                                       std::span<const std::uint32_t>);
    std::shared_ptr<const ArapFactors> factors_;
};

// rest: #V positions; triangles: #F, non-degenerate (either orientation; the rig gives CCW);
// handles: distinct vertex indices (>= 2). Every vertex must be used by a triangle and every
// connected piece of the mesh must hold a handle, else the systems are singular (an error).
Result<ArapData> precompute(std::span<const glm::dvec2> rest,
                            std::span<const std::array<std::uint32_t, 3>> triangles,
                            std::span<const std::uint32_t> handles);

// Per-character working memory, sized once for a mesh (or for the largest of several meshes).
class ArapScratch {
public:
    ArapScratch();
    ~ArapScratch();
    ArapScratch(ArapScratch&&) noexcept;
    ArapScratch& operator=(ArapScratch&&) noexcept;
    void reserveFor(const ArapData& data);  // allocates; call outside the frame loop
    struct Impl;
    Impl& impl() { return *impl_; }

private:
    std::unique_ptr<Impl> impl_;
};

// How far solve() goes. Full is the product; the others are references for tests and the D5
// benchmark.
enum class ArapStep : std::uint8_t {
    Similarity,  // step 1 only: the scale-free (similarity) result
    Laplacian,   // naive: step 2b with the unrotated rest edges (no step 1, no fit)
    Full,        // steps 1, 2a and 2b
};

// targets: one position per handle, in the order given to precompute(); out: #V positions.
// The handles are reached exactly (copied). Does not allocate once scratch was reserved for this
// data (or a larger one); an unreserved scratch is an error, never an allocation.
Status solve(const ArapData& data, std::span<const glm::dvec2> targets, ArapScratch& scratch,
             std::span<glm::dvec2> out, ArapStep upTo = ArapStep::Full);

}  // namespace puppet::deform
