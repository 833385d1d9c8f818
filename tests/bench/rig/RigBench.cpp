// The rig build of char1 (issue 5: both views, all variants, inpainting, meshing, factorization,
// background: under 300 ms median) and the ARAP solve per frame on char1's mesh (a small part of
// the 0.25 ms frame budget of issue 6). Run: build/<dir>/tests/bench/rig/rig_bench
//   --benchmark_repetitions=9 --benchmark_report_aggregates_only=true

#include <cmath>
#include <cstdio>
#include <vector>

#include <benchmark/benchmark.h>

#include <puppet/annotation/ImportAd.hpp>
#include <puppet/deform/Arap.hpp>
#include <puppet/rig/Build.hpp>
#include <puppet/rig/RigFile.hpp>
#include <puppet/testing/TestData.hpp>

#include "../../deform/GridMesh.hpp"
#include "../../rig/SyntheticFigure.hpp"

namespace {

using namespace puppet;

const annotation::Annotation* char1() {
    static const auto a = [] {
        std::optional<annotation::Annotation> out;
        if (auto dir = testing::dataPath("animated-drawings/characters/char1")) {
            if (auto r = annotation::importAnimatedDrawings(*dir)) {
                out = std::move(*r);
            }
        }
        return out;
    }();
    return a ? &*a : nullptr;
}

// char1's rig, built once for the benchmarks that start from it; nullptr (the benchmark then
// reports why and skips) without the data or when it does not build.
const rig::Rig* char1Rig(benchmark::State& state) {
    static const auto built = []() -> Result<rig::Rig> {
        const auto* a = char1();
        if (!a) {
            return fail(Errc::NotFound, "test data animated-drawings/characters/char1 not found");
        }
        return rig::build(*a);
    }();
    if (!built) {
        state.SkipWithError(built.error().message.c_str());
        return nullptr;
    }
    return &*built;
}

void BM_RigBuildChar1(benchmark::State& state) {
    const auto* a = char1();
    if (!a) {
        state.SkipWithError("test data animated-drawings/characters/char1 not found");
        return;
    }
    rig::BuildReport report;
    double sums[8] = {};
    for (auto _ : state) {
        auto r = rig::build(*a, {}, &report);
        if (!r) {
            state.SkipWithError(r.error().message.c_str());
            return;
        }
        benchmark::DoNotOptimize(r->views[0].variants.size());
        const double st[8] = {report.viewsMs, report.texturesMs,  report.feetMs,
                              report.meshMs,  report.labelsMs,    report.arapMs,
                              report.partsMs, report.backgroundMs};
        for (int k = 0; k < 8; ++k) {
            sums[k] += st[k];
        }
    }
    const char* names[8] = {"views_ms",  "textures_ms", "feet_ms",  "mesh_ms",
                            "labels_ms", "arap_ms",     "parts_ms", "background_ms"};
    for (int k = 0; k < 8; ++k) {
        state.counters[names[k]] = sums[k] / static_cast<double>(state.iterations());
    }
}
BENCHMARK(BM_RigBuildChar1)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The synthetic figure of the rig tests: orientation cues (two different views), a foot with
// variants (two meshes per view), eight part regions: the expensive kind of rig.
void BM_RigBuildSynthetic(benchmark::State& state) {
    const auto a = rig::testing::figure();
    for (auto _ : state) {
        auto r = rig::build(a);
        if (!r) {
            state.SkipWithError(r.error().message.c_str());
            return;
        }
        benchmark::DoNotOptimize(r->views[1].variants.size());
    }
}
BENCHMARK(BM_RigBuildSynthetic)->Unit(benchmark::kMillisecond);

void BM_RigLoadChar1(benchmark::State& state) {
    const rig::Rig* r = char1Rig(state);
    if (r == nullptr) {
        return;
    }
    auto bytes = rig::encode(*r);
    if (!bytes) {
        state.SkipWithError(bytes.error().message.c_str());
        return;
    }
    for (auto _ : state) {
        auto loaded = rig::decode(*bytes);
        benchmark::DoNotOptimize(loaded.has_value());
    }
    state.counters["file_bytes"] = static_cast<double>(bytes->size());
}
BENCHMARK(BM_RigLoadChar1)->Unit(benchmark::kMillisecond);

// One ARAP solve of char1's base mesh with its 15 handles moved (arms and legs rotated).
void BM_ArapSolveChar1(benchmark::State& state) {
    const rig::Rig* r = char1Rig(state);
    if (r == nullptr) {
        return;
    }
    const auto& var = r->views[0].variants[0];
    std::vector<glm::dvec2> targets;
    for (std::size_t h = 0; h < var.handleVertices.size(); ++h) {
        const glm::dvec2 p = var.mesh.rest[var.handleVertices[h]];
        const double ang = 0.4 * std::sin(static_cast<double>(h));
        targets.emplace_back(std::cos(ang) * p.x - std::sin(ang) * p.y,
                             std::sin(ang) * p.x + std::cos(ang) * p.y);
    }
    const auto step = static_cast<deform::ArapStep>(state.range(0));
    deform::ArapScratch scratch;
    scratch.reserveFor(var.arap);
    std::vector<glm::dvec2> out(var.mesh.rest.size());
    for (auto _ : state) {
        auto s = deform::solve(var.arap, targets, scratch, out, step);
        benchmark::DoNotOptimize(out.data());
        benchmark::DoNotOptimize(s.has_value());
    }
    state.counters["vertices"] = static_cast<double>(var.mesh.rest.size());
    state.counters["triangles"] = static_cast<double>(var.mesh.triangles.size());
}
BENCHMARK(BM_ArapSolveChar1)
    ->Arg(static_cast<int>(deform::ArapStep::Full))
    ->Arg(static_cast<int>(deform::ArapStep::Similarity))
    ->Arg(static_cast<int>(deform::ArapStep::Laplacian))
    ->Unit(benchmark::kMicrosecond);

// The ARAP precomputation of char1's base mesh (per variant, at build and at load).
void BM_ArapPrecomputeChar1(benchmark::State& state) {
    const rig::Rig* r = char1Rig(state);
    if (r == nullptr) {
        return;
    }
    const auto& var = r->views[0].variants[0];
    for (auto _ : state) {
        auto d = deform::precompute(var.mesh.rest, var.mesh.triangles, var.handleVertices);
        benchmark::DoNotOptimize(d.has_value());
    }
}
BENCHMARK(BM_ArapPrecomputeChar1)->Unit(benchmark::kMillisecond);

// Spec D5 on char1's mesh (reported; expected: two-step <= step 1 only <= naive Laplacian, in
// rigidity energy and in flipped triangles): poses with limb rotations of 30 to 90 degrees.
void BM_ArapD5Char1(benchmark::State& state) {
    const rig::Rig* r = char1Rig(state);
    if (r == nullptr) {
        return;
    }
    const auto& view = r->views[0];
    const auto& var = view.variants[0];
    deform::testing::TestMesh mesh{var.mesh.rest, var.mesh.triangles, var.handleVertices,
                                   r->heightPx};
    auto rotate = [](glm::dvec2 p, glm::dvec2 c, double ang) {
        const glm::dvec2 d = p - c;
        return c + glm::dvec2(std::cos(ang) * d.x - std::sin(ang) * d.y,
                              std::sin(ang) * d.x + std::cos(ang) * d.y);
    };
    double energy[3] = {0, 0, 0};
    double flips[3] = {0, 0, 0};
    const deform::ArapStep steps[3] = {deform::ArapStep::Full, deform::ArapStep::Similarity,
                                       deform::ArapStep::Laplacian};
    deform::ArapScratch scratch;
    scratch.reserveFor(var.arap);
    std::vector<glm::dvec2> out(var.mesh.rest.size());
    int poses = 0;
    for (auto _ : state) {
        for (double deg : {30.0, 50.0, 70.0, 90.0}) {
            const double ang = deg * 3.14159265358979 / 180;
            auto j = view.joints;
            for (std::size_t limb = 0; limb < view.limbs.size(); ++limb) {
                const auto& chain = view.limbs[limb];
                const auto k0 = static_cast<std::size_t>(index(chain[0]));
                const auto k1 = static_cast<std::size_t>(index(chain[1]));
                const auto k2 = static_cast<std::size_t>(index(chain[2]));
                const double s = limb % 2 == 0 ? 1 : -1;
                j[k1] = rotate(j[k1], j[k0], s * ang);
                j[k2] = rotate(rotate(j[k2], j[k0], s * ang), j[k1], s * ang);
            }
            const auto neck = static_cast<std::size_t>(index(Joint::Neck));
            j[neck] = rotate(j[neck], j[static_cast<std::size_t>(index(Joint::Torso))], 0.5 * ang);
            std::vector<glm::dvec2> targets;
            for (auto hj : var.handleJoint) {
                targets.push_back(j[static_cast<std::size_t>(hj)]);
            }
            for (int k = 0; k < 3; ++k) {
                if (!deform::solve(var.arap, targets, scratch, out, steps[k])) {
                    state.SkipWithError("solve failed");
                    return;
                }
                const auto d = deform::testing::distortion(mesh, out);
                energy[k] += d.rigidEnergy;
                flips[k] += d.flipped;
            }
            ++poses;
        }
    }
    state.counters["E_two_step"] = energy[0] / poses;
    state.counters["E_step1"] = energy[1] / poses;
    state.counters["E_laplacian"] = energy[2] / poses;
    state.counters["flips_two_step"] = flips[0] / poses;
    state.counters["flips_step1"] = flips[1] / poses;
    state.counters["flips_laplacian"] = flips[2] / poses;
}
BENCHMARK(BM_ArapD5Char1)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
