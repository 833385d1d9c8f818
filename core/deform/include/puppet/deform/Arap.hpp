#pragma once

// Two-step as-rigid-as-possible shape manipulation (Igarashi, Moscovich, Hughes 2005; spec 2.9)
// with hard handle constraints. Precompute once per mesh (the rig does it), solve per frame into
// caller-owned memory without allocating. Eigen stays inside Arap.cpp.

#include <array>
#include <cstdint>
#include <memory>
#include <span>

#include <glm/vec2.hpp>

#include <puppet/base/Result.hpp>

namespace puppet::deform {

struct ArapFactors;  // factorizations and dense maps (Arap.cpp)

// Read-only after precompute(); shared by every character using this mesh.
class ArapData {
public:
    ArapData();
    ~ArapData();
    ArapData(ArapData&&) noexcept;
    ArapData& operator=(ArapData&&) noexcept;

    std::size_t vertexCount() const;
    std::size_t handleCount() const;
    bool valid() const { return factors_ != nullptr; }
    const ArapFactors& factors() const { return *factors_; }

private:
    friend Result<ArapData> precompute(std::span<const glm::dvec2>,
                                       std::span<const std::array<std::uint32_t, 3>>,
                                       std::span<const std::uint32_t>);
    std::unique_ptr<const ArapFactors> factors_;
};

// rest: #V positions; triangles: #F, CCW; handles: distinct vertex indices (>= 2).
Result<ArapData> precompute(std::span<const glm::dvec2> rest,
                            std::span<const std::array<std::uint32_t, 3>> triangles,
                            std::span<const std::uint32_t> handles);

// Per-character working memory, sized once for a mesh.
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

// targets: one position per handle, in the order given to precompute(); out: #V positions.
// The handles are reached exactly. Does not allocate once scratch was reserved for this data.
Status solve(const ArapData& data, std::span<const glm::dvec2> targets, ArapScratch& scratch,
             std::span<glm::dvec2> out);

}  // namespace puppet::deform
