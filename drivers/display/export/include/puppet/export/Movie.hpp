#pragma once

// Rendering a stage into a video, frame by frame, headless: the loop behind `puppet render`
// and tools/readme-gif.

#include <cstdint>
#include <functional>

#include <puppet/base/Result.hpp>
#include <puppet/display/HeadlessDisplay.hpp>
#include <puppet/export/VideoWriter.hpp>
#include <puppet/render/Renderer.hpp>
#include <puppet/scene/Stage.hpp>

namespace puppet::video {

struct FrameRange {
    std::int64_t first = 0;  // output frame numbers, [first, end)
    std::int64_t end = 1;
};

// Frame f shows the stage at f / fps seconds.
struct MovieOptions {
    FrameRange frames;
    double fps = 30.0;
};

// Called after each frame with (frames done, frames in total); false stops the movie.
using ProgressFn = std::function<bool(std::int64_t done, std::int64_t total)>;

// Renders frames [first, end) of `stage` on `display` (its size is the video's) with
// `renderer` (created in the display's context) into `writer`, then finishes the writer.
// Stopped by `progress`: Errc::Cancelled, the writer not finished (an MP4 or a GIF is not
// published; a PNG sequence keeps the frames written).
Status renderMovie(scene::Stage& stage, display::HeadlessDisplay& display,
                   render::Renderer& renderer, VideoWriter& writer, const MovieOptions& options,
                   const ProgressFn& progress = {});

// A one-line progress bar on stderr, drawn only when stderr is a terminal.
class ProgressBar {
public:
    explicit ProgressBar(std::string label);
    ~ProgressBar();  // ends the line if one was drawn
    void operator()(std::int64_t done, std::int64_t total);
    bool active() const { return tty_; }

private:
    std::string label_;
    bool tty_ = false;
    bool drawn_ = false;
    int lastPercent_ = -1;
};

}  // namespace puppet::video
