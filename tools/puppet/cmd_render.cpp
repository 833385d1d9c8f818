// `puppet render FILE.rig FILE.bvh|FILE.clip [--camera SPEC] [--mode story|stage] [--size WxH]
// [--frames A:B] [--fps N] [--characters N] [--transparent] -o OUT`: renders the rig playing the
// clip, headless (Mesa's software renderer here, the GPU on the board), into an MP4 (H.264), a
// GIF or a PNG sequence (%04d in OUT). Frame f shows time f / fps; --frames is half-open.

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <signal.h>
#include <string>
#include <unistd.h>
#include <vector>

#include <CLI/CLI.hpp>

#include <puppet/display/HeadlessDisplay.hpp>
#include <puppet/export/Movie.hpp>
#include <puppet/export/VideoWriter.hpp>
#include <puppet/motion/ClipBuilder.hpp>
#include <puppet/render/Renderer.hpp>
#include <puppet/retarget/Retarget.hpp>
#include <puppet/rig/RigFile.hpp>
#include <puppet/scene/Camera.hpp>
#include <puppet/scene/Character.hpp>
#include <puppet/scene/CharacterModel.hpp>
#include <puppet/scene/Stage.hpp>

#include "Command.hpp"

namespace {

using namespace puppet;

// A movie is at most an hour long and ends within a day of the clip's start: a mistyped
// --frames (or a clip of many hours) must not fill the disk.
constexpr double kMaxMovieSeconds = 3600;
constexpr double kMaxEndSeconds = 24 * 3600;

// The signal that asked the movie to stop (SIGINT, SIGTERM or SIGHUP), 0 while none has: the
// movie stops after its frame, an MP4 or a GIF is not published and leaves no temporary file
// (a PNG sequence keeps the frames already written). A second one, or one while the movie is
// being finished, ends the program as usual (SA_RESETHAND; restored after the frames).
volatile std::sig_atomic_t gStop = 0;
constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP};

void onStopSignal(int sig) {
    gStop = sig;
}

void catchStopSignals(bool on) {
    struct sigaction sa {};
    sa.sa_handler = on ? onStopSignal : SIG_DFL;
    sa.sa_flags = on ? static_cast<int>(SA_RESETHAND | SA_RESTART) : 0;
    sigemptyset(&sa.sa_mask);
    for (int sig : kStopSignals) {
        sigaction(sig, &sa, nullptr);
    }
}

int failWith(int code, const std::string& what, const std::string& message) {
    return cli::report("render", code, what, message);
}

bool parseSize(const std::string& text, int& w, int& h) {
    char x = 0;
    char tail = 0;
    return std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &tail) == 3 &&
           (x == 'x' || x == 'X') && w > 0 && h > 0 && w <= 8192 && h <= 8192;
}

bool parseFrames(const std::string& text, std::int64_t& a, std::int64_t& b) {
    long long x = 0, y = 0;
    char colon = 0, tail = 0;
    if (std::sscanf(text.c_str(), "%lld%c%lld%c", &x, &colon, &y, &tail) != 3 || colon != ':') {
        return false;
    }
    a = x;
    b = y;
    return a >= 0 && b > a;
}

int runRender(int argc, char** argv) {
    CLI::App app{"Render a rig playing a motion clip into an MP4, a GIF or PNG frames (headless)."};
    std::string rigPath, clipPath, cameraSpec, mode = "stage", size = "1280x720", frames, out;
    double fps = 30;
    int characters = 1, samples = 4, quality = 20;
    bool transparent = false;
    app.add_option("RIG", rigPath, "rig file (puppet rig)")->required();
    app.add_option("CLIP", clipPath, "motion: a .bvh file or a .clip file")->required();
    app.add_option("-o,--output", out, "OUT.mp4, OUT.gif or OUT%04d.png")->required();
    app.add_option("--camera", cameraSpec,
                   "stage camera: yaw=DEG[,pitch=DEG][,orbit=SECONDS][,distance=M][,height=M]"
                   "[,fov=DEG][,follow=0|1][,keys=t:yaw:pitch:dist;...][,path=FILE]; yaw 0 "
                   "faces the clip's initial front; follows the characters unless follow=0");
    app.add_option("--mode", mode,
                   "stage (3D floor, moving camera) or story (the drawing's own "
                   "page, fixed camera)")
        ->check(CLI::IsMember({"stage", "story"}));
    app.add_option("--size", size, "frame size WxH (even sides for MP4)");
    app.add_option("--frames", frames,
                   "output frames A:B (half-open; default: one loop of the clip)");
    app.add_option("--fps", fps, "output frame rate")->check(CLI::Range(1.0, 120.0));
    app.add_option("--characters", characters, "characters on the stage, side by side")
        ->check(CLI::Range(1, 16));
    app.add_flag("--transparent", transparent,
                 "characters only, on transparency (GIF, PNG); no backdrop, floor or shadows");
    app.add_option("--samples", samples, "multisampling for smooth edges (0 for none)")
        ->check(CLI::Range(0, 16));
    app.add_option("--quality", quality, "MP4: x264 CRF, 0 (best) .. 51")->check(CLI::Range(0, 51));
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? cli::kExitOk : cli::kExitUsage;
    }

    // Usage first, before any loading.
    if (!std::isfinite(fps)) {  // CLI::Range lets NaN through
        return failWith(cli::kExitUsage, "--fps", "must be a number within 1..120");
    }
    int width = 0, height = 0;
    if (!parseSize(size, width, height)) {
        return failWith(cli::kExitUsage, "--size", "'" + size + "' is not WxH within 1..8192");
    }
    std::int64_t first = 0, end = 0;
    if (!frames.empty() && !parseFrames(frames, first, end)) {
        return failWith(cli::kExitUsage, "--frames", "'" + frames + "' is not A:B with 0 <= A < B");
    }
    if (!frames.empty() && (static_cast<double>(end - first) > kMaxMovieSeconds * fps ||
                            static_cast<double>(end) > kMaxEndSeconds * fps)) {
        // (The default, one loop of the clip, is bounded below, once the clip is read.)
        return failWith(cli::kExitUsage, "--frames",
                        "'" + frames + "': at most an hour of frames (" +
                            std::to_string(static_cast<std::int64_t>(kMaxMovieSeconds * fps)) +
                            " at this --fps), ending within a day");
    }
    auto container = video::containerFor(out);
    if (!container) {
        return failWith(cli::kExitUsage, "-o", container.error().message);
    }
    if (transparent && *container == video::Container::Mp4) {
        return failWith(cli::kExitUsage, "--transparent", "MP4 has no transparency");
    }
    if (mode == "story" && characters > 1) {
        return failWith(cli::kExitUsage, "--characters",
                        "story mode plays one character over its own page");
    }
    auto camera = scene::parseCameraSpec(cameraSpec, /*followByDefault=*/true);
    if (!camera) {
        return failWith(cli::kExitUsage, "--camera", camera.error().message);
    }

    const auto rig = rig::load(rigPath);
    if (!rig) {
        return failWith(cli::kExitBadInput, rigPath, rig.error().message);
    }
    const auto model = scene::CharacterModel::create(*rig);
    if (!model) {
        return failWith(cli::kExitBadInput, rigPath, model.error().message);
    }
    const scene::StageMode stageMode =
        mode == "story" ? scene::StageMode::Story : scene::StageMode::Stage;
    if (stageMode == scene::StageMode::Story && rig->background < 0) {
        return failWith(cli::kExitBadInput, rigPath,
                        "this rig has no page with the figure inpainted out (story mode)");
    }
    const auto clip = motion::loadMotion(clipPath);
    if (!clip) {
        return failWith(
            clip.error().code == Errc::Unsupported ? cli::kExitUsage : cli::kExitBadInput, clipPath,
            clip.error().message);
    }
    const auto binding = retarget::bindClip(*clip);
    if (!binding) {
        return failWith(cli::kExitBadInput, clipPath, binding.error().message);
    }
    if (frames.empty()) {
        first = 0;
        // One loop, [0, duration): the loop closes on the clip's last frame, so a frame at the
        // duration would show the first pose again and a looping GIF would stall on it.
        end = std::max<std::int64_t>(
            1, static_cast<std::int64_t>(std::ceil(clip->duration() * fps - 1e-9)));
        if (static_cast<double>(end) > kMaxMovieSeconds * fps) {
            return failWith(cli::kExitUsage, clipPath,
                            "one loop of this clip is longer than an hour of video: choose the "
                            "frames with --frames A:B");
        }
    }

    scene::StageOptions stageOptions;
    stageOptions.mode = stageMode;
    stageOptions.camera = *camera;
    stageOptions.transparent = transparent;
    scene::Stage stage(stageOptions);
    std::vector<std::unique_ptr<scene::Character>> cast;
    const auto n = static_cast<std::size_t>(characters);
    for (std::size_t i = 0; i < n; ++i) {
        scene::CharacterOptions options;
        options.start =
            stageMode == scene::StageMode::Story ? glm::dvec3(0.0) : scene::Stage::spot(i, n);
        options.clipOffset = 0.37 * static_cast<double>(i);  // not all in step
        cast.push_back(std::make_unique<scene::Character>(*model, options));
        cast.back()->play(*clip, *binding);
        stage.add(*cast.back());
    }

    display::HeadlessConfig displayConfig;
    displayConfig.size = {width, height};
    displayConfig.samples = samples;
    auto display = display::HeadlessDisplay::open(displayConfig);
    if (!display) {
        return failWith(cli::kExitBadInput, "headless OpenGL ES", display.error().message);
    }
    if (auto st = (*display)->makeCurrent(); !st) {
        return failWith(cli::kExitBadInput, "headless OpenGL ES", st.error().message);
    }
    auto renderer = render::Renderer::create();
    if (!renderer) {
        return failWith(cli::kExitBadInput, "renderer", renderer.error().message);
    }
    video::VideoOptions videoOptions;
    videoOptions.fps = fps;
    videoOptions.transparent = transparent;
    videoOptions.quality = quality;
    videoOptions.firstNumber = first;
    videoOptions.frameCount = end - first;
    auto writer = video::openVideo(out, width, height, videoOptions);
    if (!writer) {
        return failWith(
            writer.error().code == Errc::InvalidArgument ? cli::kExitUsage : cli::kExitBadInput,
            out, writer.error().message);
    }
    video::MovieOptions movie;
    movie.frames = {first, end};
    movie.fps = fps;
    int status = cli::kExitOk;
    catchStopSignals(true);
    {
        video::ProgressBar bar("rendering " + std::filesystem::path(out).filename().string());
        auto st = video::renderMovie(stage, **display, **renderer, **writer, movie,
                                     [&bar](std::int64_t done, std::int64_t total) {
                                         bar(done, total);
                                         return gStop == 0;
                                     });
        catchStopSignals(false);
        if (!st && st.error().code == Errc::Cancelled) {
            // 128 + the signal, as a shell reports a program it ended.
            status =
                failWith(128 + static_cast<int>(gStop), out, st.error().message + ", on a signal");
        } else if (!st) {
            status = failWith(cli::kExitBadInput, out, st.error().message);
        }
    }
    writer->reset();    // an unfinished movie removes its temporary file here
    renderer->reset();  // with its context current
    return status;
}

const cli::Register reg{
    {"render", "render a rig playing a clip into MP4, GIF or PNG frames", &runRender}};

}  // namespace
