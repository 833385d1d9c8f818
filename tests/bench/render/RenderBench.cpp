// A 1920x1080 stage frame with 1 and 8 demo characters on this machine's OpenGL ES (llvmpipe on
// the development machine). Counters, per frame (medians over repetitions are what to report):
//   scene_ms   Stage::frame: advance, retarget, ARAP, parts, draw-list fill (CPU)
//   submit_ms  Renderer::draw: validation, buffer streaming, state, draw calls (CPU)
//   finish_ms  waiting in glFinish after the draw (the GPU's remaining work)
//   cpu_ms     scene_ms + submit_ms; gpu_ms = finish_ms (llvmpipe rasterizes in its own threads
//              from the draw calls on, so part of its work shows in submit_ms)
//   timer_ms   GL_TIME_ELAPSED around the draw (EXT_disjoint_timer_query), when plausible
//   calls/char draw calls of the characters' commands divided by the character count
// Run: render_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <EGL/egl.h>
#include <GLES3/gl3.h>
// clang-format off
#include <GLES2/gl2ext.h>
// clang-format on

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include <puppet/display/HeadlessDisplay.hpp>
#include <puppet/motion/ClipFile.hpp>
#include <puppet/render/Renderer.hpp>
#include <puppet/retarget/Retarget.hpp>
#include <puppet/scene/Character.hpp>
#include <puppet/scene/Stage.hpp>

#include "DemoCharacter.hpp"

namespace {

using namespace puppet;
using Clock = std::chrono::steady_clock;

double ms(Clock::duration d) {
    return std::chrono::duration<double, std::milli>(d).count();
}

motion::Clip benchClip() {
#ifdef PUPPET_CLIP_DIR
    const auto file = std::filesystem::path(PUPPET_CLIP_DIR) / "dance.clip";
    if (auto c = motion::loadClip(file)) {
        return std::move(*c);
    }
#endif
    return testing::standingClip(false);
}

struct TimerQuery {
    PFNGLBEGINQUERYEXTPROC begin = nullptr;
    PFNGLENDQUERYEXTPROC end = nullptr;
    PFNGLGETQUERYOBJECTUI64VEXTPROC getResult = nullptr;
    GLuint query = 0;
    bool available = false;
    TimerQuery() {
        const auto* ext = reinterpret_cast<const char*>(glGetString(GL_EXTENSIONS));
        available = ext != nullptr &&
                    std::string(ext).find("GL_EXT_disjoint_timer_query") != std::string::npos;
        if (available) {
            getResult = reinterpret_cast<PFNGLGETQUERYOBJECTUI64VEXTPROC>(
                eglGetProcAddress("glGetQueryObjectui64vEXT"));
            begin = reinterpret_cast<PFNGLBEGINQUERYEXTPROC>(eglGetProcAddress("glBeginQueryEXT"));
            end = reinterpret_cast<PFNGLENDQUERYEXTPROC>(eglGetProcAddress("glEndQueryEXT"));
            available = getResult != nullptr && begin != nullptr && end != nullptr;
        }
        if (available) {
            glGenQueries(1, &query);
        }
    }
    ~TimerQuery() {
        if (query != 0) {
            glDeleteQueries(1, &query);
        }
    }
};

void frame1080(benchmark::State& state) {
    const auto characters = static_cast<std::size_t>(state.range(0));
    display::HeadlessConfig config;
    config.size = {1920, 1080};
    config.samples = static_cast<int>(state.range(1));
    auto display = display::HeadlessDisplay::open(config);
    if (!display) {
        state.SkipWithError(display.error().message.c_str());
        return;
    }
    (void)(*display)->makeCurrent();
    render::RendererOptions ro;
    ro.maxAnisotropy = static_cast<float>(state.range(2));
    auto renderer = render::Renderer::create(ro);
    auto demo = testing::demoRig();
    if (!renderer || !demo) {
        state.SkipWithError("renderer or demo rig failed");
        return;
    }
    const motion::Clip clip = benchClip();
    const auto binding = retarget::bindClip(clip);
    scene::StageOptions so;
    so.camera = *scene::parseCameraSpec("yaw=20,orbit=12,distance=4.5,follow=1");
    scene::Stage stage(so);
    std::vector<std::unique_ptr<scene::Character>> cast;
    for (std::size_t i = 0; i < characters; ++i) {
        scene::CharacterOptions co;
        co.start = scene::Stage::spot(i, characters);
        co.clipOffset = 0.3 * static_cast<double>(i);
        cast.push_back(std::make_unique<scene::Character>(*(*demo)->model, co));
        cast.back()->play(clip, *binding);
        stage.add(*cast.back());
    }
    // Stage layers drawn before the characters: backdrop, floor, one shadow each.
    const std::size_t stageCommands = 2 + characters;
    TimerQuery timer;
    scene::DrawList list;
    double sceneMs = 0, submitMs = 0, gpuMs = 0, finishMs = 0, callsPerChar = 0;
    std::int64_t frames = 0;
    double t = 0;
    for (auto _ : state) {
        const auto t0 = Clock::now();
        if (!stage.frame(t, 1920, 1080, list)) {
            state.SkipWithError("stage frame failed");
            return;
        }
        const auto t1 = Clock::now();
        auto f = (*display)->beginFrame();
        render::RenderTarget target;
        target.width = f->framebufferWidth;
        target.height = f->framebufferHeight;
        target.clipTransform = f->clipTransform;
        target.srgb = f->srgb;
        target.samples = f->samples;
        target.stencilBits = f->stencilBits;
        if (timer.available) {
            timer.begin(GL_TIME_ELAPSED_EXT, timer.query);
        }
        const auto t2 = Clock::now();
        if (!(*renderer)->draw(list, target)) {
            state.SkipWithError("draw failed");
            return;
        }
        const auto t3 = Clock::now();
        if (timer.available) {
            timer.end(GL_TIME_ELAPSED_EXT);
        }
        (void)(*display)->present();
        glFinish();
        const auto t4 = Clock::now();
        if (timer.available) {
            GLuint64 ns = 0;
            timer.getResult(timer.query, GL_QUERY_RESULT_EXT, &ns);
            gpuMs += static_cast<double>(ns) * 1e-6;
        }
        sceneMs += ms(t1 - t0);
        submitMs += ms(t3 - t2);
        finishMs += ms(t4 - t3);
        const auto& st = (*renderer)->stats();
        callsPerChar +=
            static_cast<double>(
                st.drawCalls -
                std::min<std::uint32_t>(st.drawCalls, static_cast<std::uint32_t>(stageCommands))) /
            static_cast<double>(characters);
        ++frames;
        t += 1.0 / 30.0;
    }
    const auto n = static_cast<double>(frames);
    state.counters["scene_ms"] = sceneMs / n;
    state.counters["submit_ms"] = submitMs / n;
    state.counters["finish_ms"] = finishMs / n;
    // llvmpipe answers the timer query with values that are not elapsed times (hundreds of
    // seconds): report it only where it is plausible.
    if (timer.available && gpuMs / n < 5.0 * (submitMs + finishMs) / n) {
        state.counters["timer_ms"] = gpuMs / n;
    }
    state.counters["cpu_ms"] = (sceneMs + submitMs) / n;
    state.counters["gpu_ms"] = finishMs / n;
    state.counters["calls/char"] = callsPerChar / n;
    state.counters["triangles"] = static_cast<double>((*renderer)->stats().triangles);
    (void)(*display)->makeCurrent();
    renderer->reset();
}

BENCHMARK(frame1080)
    ->ArgNames({"characters", "samples", "aniso"})
    ->Args({1, 4, 1})  // what the kiosk draws: 4x MSAA, trilinear
    ->Args({8, 4, 1})
    ->Args({1, 0, 1})  // no multisampling
    ->Args({1, 4, 4})  // with 4x anisotropic filtering (expensive on llvmpipe)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

}  // namespace
