// BVH parsing in MB/s (a synthetic 29-joint capture and, when the shared data is there, the
// largest real file), forward kinematics per frame, and sample() per call on the runtime clip
// built from a 31-joint CMU skeleton (the clip keeps 18 points whatever the source).

#include <array>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include <puppet/motion/Bvh.hpp>
#include <puppet/motion/ClipBuilder.hpp>
#include <puppet/motion/Sample.hpp>

#include "Synthetic.hpp"

namespace {

using namespace puppet::motion;

// A CMU-style (3ds Max names) skeleton: 29 joints, 87 channels, `frames` frames.
std::string syntheticCapture(int frames) {
    testing::Names names;
    for (const auto& n : testing::conventionNames()) {
        if (n.convention == "cmu-3dsmax") {
            names = n;
        }
    }
    testing::Options o;
    o.frames = frames;
    o.yawPerFrame = 0.5;
    return testing::syntheticBvh(names, o);
}

std::string realFile(const char* relative) {
    const char* env = std::getenv("PUPPET_DATA_DIR");
    const std::filesystem::path dir = env != nullptr ? env : PUPPET_DEFAULT_DATA_DIR;
    std::ifstream in(dir / relative, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

void parse(benchmark::State& state, const std::string& text) {
    if (text.empty()) {
        state.SkipWithError("test data not found (set PUPPET_DATA_DIR)");
        return;
    }
    for (auto _ : state) {
        auto b = parseBvh(text);
        if (!b) {
            state.SkipWithError(b.error().message.c_str());
            return;
        }
        benchmark::DoNotOptimize(b->motion.data());
    }
    state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                            static_cast<std::int64_t>(text.size()));
}

void BM_ParseSyntheticBvh(benchmark::State& state) {
    static const std::string text = syntheticCapture(4000);
    parse(state, text);
}
BENCHMARK(BM_ParseSyntheticBvh)->Unit(benchmark::kMillisecond);

void BM_ParseCmu94(benchmark::State& state) {
    static const std::string text = realFile("motion/cmu/94_01.bvh");
    if (text.empty()) {  // comparable only with other runs without the data
        state.SetLabel("synthetic capture: no CMU 94_01 in the data folder");
    }
    parse(state, text);
}
BENCHMARK(BM_ParseCmu94)->Unit(benchmark::kMillisecond);

void BM_ParseRokokoDance(benchmark::State& state) {
    static const std::string text = realFile("animated-drawings/bvh/rokoko/jesse_dance.bvh");
    parse(state, text);
}
BENCHMARK(BM_ParseRokokoDance)->Unit(benchmark::kMillisecond);

// Forward kinematics of one frame of the 31-joint CMU capture (38 nodes with End Sites).
void BM_ForwardKinematicsCmu31(benchmark::State& state) {
    static const std::string text = realFile("motion/cmu/94_01.bvh");
    if (text.empty()) {  // comparable only with other runs without the data
        state.SetLabel("synthetic capture: no CMU 94_01 in the data folder");
    }
    auto b = parseBvh(text.empty() ? syntheticCapture(100) : text);
    if (!b) {
        state.SkipWithError(b.error().message.c_str());
        return;
    }
    std::vector<glm::dvec3> p(b->nodes.size());
    std::vector<glm::dmat3> r(b->nodes.size());
    std::uint32_t f = 0;
    for (auto _ : state) {
        forwardKinematics(*b, f, p, r);
        benchmark::DoNotOptimize(p.data());
        f = f + 1 == b->frameCount ? 0 : f + 1;
    }
    state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
    state.counters["joints"] = b->jointCount();
}
BENCHMARK(BM_ForwardKinematicsCmu31);

// sample() at a new time every call (interpolating, repeating) on the clip of the 31-joint capture.
void BM_SampleClipCmu31(benchmark::State& state) {
    static const std::string text = realFile("motion/cmu/94_01.bvh");
    if (text.empty()) {  // comparable only with other runs without the data
        state.SetLabel("synthetic capture: no CMU 94_01 in the data folder");
    }
    auto b = parseBvh(text.empty() ? syntheticCapture(100) : text);
    auto clip = b ? buildClip(*b) : tl::unexpected(b.error());
    if (!clip) {
        state.SkipWithError(clip.error().message.c_str());
        return;
    }
    std::array<glm::dvec3, kClipPoints> pose{};
    double t = 0;
    for (auto _ : state) {
        sample(*clip, t, Wrap::Repeat, pose);
        benchmark::DoNotOptimize(pose.data());
        t += 0.0171;
    }
    state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
    state.counters["source_joints"] = clip->info.sourceJoints;
}
BENCHMARK(BM_SampleClipCmu31);

void BM_BuildClipCmu94(benchmark::State& state) {
    static const std::string text = realFile("motion/cmu/94_01.bvh");
    if (text.empty()) {  // comparable only with other runs without the data
        state.SetLabel("synthetic capture: no CMU 94_01 in the data folder");
    }
    auto b = parseBvh(text.empty() ? syntheticCapture(3600) : text);
    if (!b) {
        state.SkipWithError(b.error().message.c_str());
        return;
    }
    for (auto _ : state) {
        auto c = buildClip(*b);
        if (!c) {
            state.SkipWithError(c.error().message.c_str());
            break;
        }
        benchmark::DoNotOptimize(c->points.data());
    }
    state.counters["frames"] = b->frameCount;
}
BENCHMARK(BM_BuildClipCmu94)->Unit(benchmark::kMillisecond);

}  // namespace
