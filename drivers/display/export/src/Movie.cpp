#include <algorithm>
#include <cstdio>
#include <string>
#include <unistd.h>

#include <puppet/export/Movie.hpp>

namespace puppet::video {

Status renderMovie(scene::Stage& stage, display::HeadlessDisplay& display,
                   render::Renderer& renderer, VideoWriter& writer, const MovieOptions& options,
                   const ProgressFn& progress) {
    if (options.frames.end <= options.frames.first || options.frames.first < 0) {
        return fail(Errc::InvalidArgument, "frames " + std::to_string(options.frames.first) + ":" +
                                               std::to_string(options.frames.end) +
                                               " select nothing");
    }
    if (!(options.fps > 0)) {
        return fail(Errc::InvalidArgument, "fps must be > 0");
    }
    scene::DrawList list;
    display::Image image;
    const std::int64_t total = options.frames.end - options.frames.first;
    for (std::int64_t f = options.frames.first; f < options.frames.end; ++f) {
        const double seconds = static_cast<double>(f) / options.fps;
        if (auto st = stage.frame(seconds, display.width(), display.height(), list); !st) {
            return fail(st.error().code, "frame " + std::to_string(f) + ": " + st.error().message);
        }
        auto frame = display.beginFrame();
        if (!frame) {
            return tl::unexpected(frame.error());
        }
        render::RenderTarget target;
        target.width = frame->framebufferWidth;
        target.height = frame->framebufferHeight;
        target.clipTransform = frame->clipTransform;
        target.srgb = frame->srgb;
        target.samples = frame->samples;
        target.stencilBits = frame->stencilBits;
        if (auto st = renderer.draw(list, target); !st) {
            return fail(st.error().code, "frame " + std::to_string(f) + ": " + st.error().message);
        }
        if (auto st = display.present(); !st) {
            return st;
        }
        if (auto st = display.read(image); !st) {
            return st;
        }
        FrameView view{image.rgba.data(), image.width, image.height, image.width * 4};
        if (auto st = writer.write(view); !st) {
            return st;
        }
        if (progress && !progress(f - options.frames.first + 1, total)) {
            return fail(Errc::Cancelled, "stopped after " +
                                             std::to_string(f - options.frames.first + 1) + " of " +
                                             std::to_string(total) + " frames");
        }
    }
    return writer.finish();
}

ProgressBar::ProgressBar(std::string label) : label_(std::move(label)), tty_(isatty(2) == 1) {}

ProgressBar::~ProgressBar() {
    if (drawn_) {
        std::fputc('\n', stderr);
    }
}

void ProgressBar::operator()(std::int64_t done, std::int64_t total) {
    if (!tty_ || total <= 0) {
        return;
    }
    const int percent = static_cast<int>(done * 100 / total);
    if (percent == lastPercent_ && done != total) {
        return;
    }
    lastPercent_ = percent;
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(done * kWidth / total);
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.append(static_cast<std::size_t>(kWidth - filled), '.');
    std::fprintf(stderr, "\r%s [%s] %3d%% %lld/%lld frames", label_.c_str(), bar.c_str(), percent,
                 static_cast<long long>(done), static_cast<long long>(total));
    std::fflush(stderr);
    drawn_ = true;
}

}  // namespace puppet::video
