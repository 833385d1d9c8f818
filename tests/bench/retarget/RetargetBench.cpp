// Per-frame cost of the view-dependent retargeting pipeline on real data: char1 of the
// predecessor (imported, rigged) with the fair1 dab clip. Report medians:
//   retarget_bench --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
// - Retarget: the retargeter alone (plane, view, 4 projection planes, 2D pose, feet, groups).
// - CharacterFrame: one character's whole frame (retarget, planes, ARAP, parts, order, draw
//   list); target < 0.25 ms.
// - Characters32: 32 characters sharing the rig and the clip in one frame; target < 8 ms.

#include <cmath>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include <puppet/annotation/ImportAd.hpp>
#include <puppet/motion/Bvh.hpp>
#include <puppet/motion/ClipBuilder.hpp>
#include <puppet/retarget/ClipSampling.hpp>
#include <puppet/retarget/Retarget.hpp>
#include <puppet/rig/Build.hpp>
#include <puppet/scene/Character.hpp>
#include <puppet/testing/TestData.hpp>

namespace {

using namespace puppet;

struct Data {
    rig::Rig rig;
    std::unique_ptr<scene::CharacterModel> model;
    motion::Clip clip;
    retarget::ClipBinding binding;
    std::string error;
};

// Built once for all benchmarks (the rig build is not what is measured).
const Data& data() {
    static const Data d = [] {
        Data out;
        const auto charDir = testing::dataPath("animated-drawings/characters/char1");
        const auto bvhPath = testing::dataPath("animated-drawings/bvh/fair1/dab.bvh");
        if (!charDir || !bvhPath) {
            out.error = "test data not found (set PUPPET_DATA_DIR)";
            return out;
        }
        auto ann = annotation::importAnimatedDrawings(*charDir);
        auto bvh = motion::loadBvh(*bvhPath);
        if (!ann || !bvh) {
            out.error = "cannot read char1 or dab.bvh";
            return out;
        }
        auto r = rig::build(*ann);
        auto clip = motion::buildClip(*bvh);
        if (!r || !clip) {
            out.error = "cannot build the rig or the clip";
            return out;
        }
        out.rig = std::move(*r);
        out.clip = std::move(*clip);
        out.binding = *retarget::bindClip(out.clip);
        auto model = scene::CharacterModel::create(out.rig);
        if (!model) {
            out.error = model.error().message;
            return out;
        }
        out.model = std::make_unique<scene::CharacterModel>(std::move(*model));
        return out;
    }();
    return d;
}

glm::dvec3 orbitCamera(double t, const glm::dvec3& root) {
    const double yaw = 0.6 * t;  // a slow orbit: every view, swaps, planes solving
    return {root.x + 3.3 * std::sin(yaw), 0.95, root.z + 3.3 * std::cos(yaw)};
}

void Retarget(benchmark::State& state) {
    const Data& d = data();
    if (!d.error.empty()) {
        state.SkipWithError(d.error.c_str());
        return;
    }
    retarget::Retargeter rt(d.model->figure());
    retarget::SampledPose pose;
    retarget::Frame frame;
    std::uint64_t i = 0;
    for (auto _ : state) {
        const double t = static_cast<double>(i++) / 60.0;
        retarget::sampleLooped(d.clip, d.binding, t, pose);
        const auto root = rt.predictRoot(d.binding, pose.rootUnwrapped);
        auto st = rt.step(d.binding, pose.points, pose.rootUnwrapped, orbitCamera(t, root), frame);
        benchmark::DoNotOptimize(st);
        benchmark::DoNotOptimize(frame.joints);
    }
}
BENCHMARK(Retarget);

void runCharacters(benchmark::State& state, std::size_t count) {
    const Data& d = data();
    if (!d.error.empty()) {
        state.SkipWithError(d.error.c_str());
        return;
    }
    std::vector<std::unique_ptr<scene::Character>> chars;
    for (std::size_t k = 0; k < count; ++k) {
        scene::CharacterOptions o;
        o.start = scene::Stage::spot(k, count);
        o.clipOffset = 0.29 * static_cast<double>(k);
        chars.push_back(std::make_unique<scene::Character>(*d.model, o));
        chars.back()->play(d.clip, d.binding);
    }
    scene::DrawList list;
    const glm::mat4 vp(1.0f);
    std::uint64_t i = 0;
    for (auto _ : state) {
        const double t = static_cast<double>(i++) / 60.0;
        list.clear();
        for (auto& c : chars) {
            auto pose = c->advance(t);
            if (!pose) {
                state.SkipWithError(pose.error().message.c_str());
                return;
            }
            auto st = c->update(orbitCamera(t, pose->root));
            if (st) {
                st = c->appendTo(list, vp);
            }
            if (!st) {
                state.SkipWithError(st.error().message.c_str());
                return;
            }
        }
        benchmark::DoNotOptimize(list.indices.data());
    }
    state.counters["vertices"] = static_cast<double>(chars.front()->vertices().size());
    state.counters["triangles"] = static_cast<double>(chars.front()->triangleOrder().size());
}

void CharacterFrame(benchmark::State& state) {
    runCharacters(state, 1);
}
BENCHMARK(CharacterFrame)->Unit(benchmark::kMicrosecond);

void Characters32(benchmark::State& state) {
    runCharacters(state, 32);
}
BENCHMARK(Characters32)->Unit(benchmark::kMillisecond);

}  // namespace
