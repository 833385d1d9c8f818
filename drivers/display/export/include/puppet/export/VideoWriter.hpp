#pragma once

// Video export: MP4 (H.264 through libavcodec/libavformat) and GIF (libavfilter's palettegen and
// paletteuse: one palette for the whole animation, ordered dithering that stays still from frame
// to frame; libavcodec's encoder stores changed rectangles; optional 1-bit transparency), both
// when the build has ffmpeg, and PNG sequences ("%04d" in the file name). The container follows
// the output name.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include <puppet/base/Result.hpp>

namespace puppet::video {

enum class Container { Mp4, Gif, PngSequence };

// RGBA8, sRGB-encoded, premultiplied alpha (as the headless display reads it), rows top-down.
struct FrameView {
    const std::uint8_t* rgba = nullptr;
    int width = 0;
    int height = 0;
    int stride = 0;  // bytes per row
};

struct VideoOptions {
    double fps = 30.0;
    bool transparent = false;      // GIF and PNG keep alpha (GIF: 1 bit, at alpha 0.5)
    int quality = 20;              // MP4: x264 constant rate factor (0 best .. 51 worst)
    std::int64_t firstNumber = 0;  // PNG sequence: the number of the first file
    std::uint64_t maxGifBytes = std::uint64_t{1} << 30;  // GIF frames are kept until finish()
    // The frames to come, when known (0: unknown): a GIF whose frames could pass maxGifBytes is
    // then refused at open(), before any is rendered.
    std::int64_t frameCount = 0;
};

class VideoWriter {
public:
    virtual ~VideoWriter() = default;
    // Frames must all have the size given at open().
    virtual Status write(const FrameView& frame) = 0;
    // Completes the file(s). No write() after it.
    virtual Status finish() = 0;
};

// By name: *.mp4, *.gif, or a name with one %d / %0Nd conversion ending in .png.
Result<Container> containerFor(const std::filesystem::path& out);

Result<std::unique_ptr<VideoWriter>> openVideo(const std::filesystem::path& out, int width,
                                               int height, const VideoOptions& options);

// The file name of frame `number` in a PNG sequence pattern (validated by containerFor).
Result<std::string> sequenceName(const std::string& pattern, std::int64_t number);

}  // namespace puppet::video
