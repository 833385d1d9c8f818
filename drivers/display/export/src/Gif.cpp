// GIF through libavfilter, libavcodec and libavformat. The frames go into a filter graph that
// builds one palette for the whole animation (palettegen over every frame's colours) and maps
// each frame onto it with ordered dithering (paletteuse: a Bayer pattern, so still areas do not
// shimmer, and only the rectangle that changed is dithered again). libavcodec's GIF encoder
// stores each frame as the rectangle that changed, unchanged pixels transparent; libavformat's
// GIF muxer loops the animation forever. A frame equal to the one before lengthens that one.
//
// palettegen can only answer after the last frame, so the graph holds every frame until
// finish(): VideoOptions::maxGifBytes bounds that memory.

#include <cstdint>  // before libav's headers: UINT64_C

extern "C" {
#include <libavfilter/buffersink.h>
#include <libavfilter/buffersrc.h>
#include <libavutil/opt.h>
}

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>

#include <puppet/render/Color.hpp>

#include "Internal.hpp"
#include "Libav.hpp"

namespace puppet::video::detail {

namespace {

constexpr AVRational kCentiseconds{1, 100};  // GIF frame delays are in 1/100 s

// One palette for the animation, a transparent entry kept for unchanged and clear pixels,
// alpha cut at one half. bayer_scale 3 of 0..5: a fine pattern that still hides banding.
constexpr const char* kGraph =
    "split[a][b];"
    "[a]palettegen=max_colors=256:reserve_transparent=1:stats_mode=full[p];"
    "[b][p]paletteuse=dither=bayer:bayer_scale=3:diff_mode=rectangle:alpha_threshold=128";

class GifWriter final : public VideoWriter {
public:
    static Result<std::unique_ptr<VideoWriter>> open(const std::filesystem::path& path, int w,
                                                     int h, const VideoOptions& o) {
        av_log_set_level(AV_LOG_ERROR);
        const std::uint64_t frameBytes =
            static_cast<std::uint64_t>(w) * static_cast<std::uint64_t>(h) * 4;
        if (o.frameCount > 0 &&
            static_cast<std::uint64_t>(o.frameCount) > o.maxGifBytes / frameBytes) {
            return fail(Errc::TooLarge, std::to_string(o.frameCount) + " frames of " +
                                            std::to_string(w) + "x" + std::to_string(h) +
                                            " are over the GIF limit of " +
                                            std::to_string(o.maxGifBytes >> 20) + " MiB (at most " +
                                            std::to_string(o.maxGifBytes / frameBytes) +
                                            "): use MP4 or fewer/smaller frames");
        }
        std::unique_ptr<GifWriter> g(new GifWriter(path, w, h, o));
        if (auto st = g->buildGraph(); !st) {
            return tl::unexpected(st.error());
        }
        // Fail now, not after every frame was kept, when the file cannot be written.
        std::ofstream probe(path, std::ios::binary | std::ios::trunc);
        if (!probe) {
            return fail(Errc::IoError, "cannot write " + path.string());
        }
        return std::unique_ptr<VideoWriter>(g.release());
    }

    Status write(const FrameView& f) override {
        if (finished_) {
            return fail(Errc::InvalidArgument, "GIF already finished");
        }
        if (f.width != width_ || f.height != height_ || f.rgba == nullptr) {
            return fail(Errc::InvalidArgument, "GIF frame size differs from the animation's");
        }
        const std::uint64_t bytes =
            static_cast<std::uint64_t>(width_) * static_cast<std::uint64_t>(height_) * 4;
        if ((kept_ + 1) * bytes > options_.maxGifBytes) {
            return fail(Errc::TooLarge, "GIF over " + std::to_string(options_.maxGifBytes >> 20) +
                                            " MiB of frames: use MP4 or fewer/smaller frames");
        }
        FramePtr frame(av_frame_alloc());
        if (!frame) {
            return fail(Errc::Internal, "out of memory for a GIF frame");
        }
        frame->format = AV_PIX_FMT_RGBA;
        frame->width = width_;
        frame->height = height_;
        if (int err = av_frame_get_buffer(frame.get(), 0); err < 0) {
            return fail(Errc::Internal, "GIF frame buffer: " + avError(err));
        }
        for (int y = 0; y < height_; ++y) {
            const std::uint8_t* s = f.rgba + static_cast<std::ptrdiff_t>(y) * f.stride;
            std::uint8_t* d = frame->data[0] + static_cast<std::ptrdiff_t>(y) * frame->linesize[0];
            for (int x = 0; x < width_; ++x, s += 4, d += 4) {
                if (options_.transparent) {  // premultiplied in, straight 1-bit alpha out
                    d[0] = render::unpremultiplySrgb(s[0], s[3]);
                    d[1] = render::unpremultiplySrgb(s[1], s[3]);
                    d[2] = render::unpremultiplySrgb(s[2], s[3]);
                    d[3] = s[3] >= 128 ? 255 : 0;
                } else {
                    d[0] = s[0];
                    d[1] = s[1];
                    d[2] = s[2];
                    d[3] = 255;
                }
            }
        }
        const std::int64_t due = endOfFrame(frames_++);
        if (last_ && samePixels(*last_, *frame)) {
            lastEnd_ = due;  // a repeat: the frame before stays up longer
            return {};
        }
        frame->pts = lastEnd_;
        lastEnd_ = due;
        if (int err =
                av_buffersrc_add_frame_flags(source_, frame.get(), AV_BUFFERSRC_FLAG_KEEP_REF);
            err < 0) {
            return fail(Errc::Internal, "GIF palette filter: " + avError(err));
        }
        last_ = std::move(frame);
        ++kept_;
        return {};
    }

    Status finish() override {
        if (finished_) {
            return {};
        }
        finished_ = true;
        if (!last_) {
            return fail(Errc::InvalidArgument, "GIF with no frames");
        }
        const std::int64_t finalDelay = lastEnd_ - last_->pts;
        last_.reset();
        if (int err = av_buffersrc_add_frame_flags(source_, nullptr, 0); err < 0) {
            return fail(Errc::Internal, "GIF palette filter: " + avError(err));
        }
        if (auto st = openOutput(finalDelay); !st) {
            return st;
        }
        FramePtr mapped(av_frame_alloc());
        if (!mapped) {
            return fail(Errc::Internal, "out of memory for a GIF frame");
        }
        for (;;) {
            const int err = av_buffersink_get_frame(sink_, mapped.get());
            if (err == AVERROR_EOF) {
                break;
            }
            if (err < 0) {
                return fail(Errc::Internal, "GIF palette filter: " + avError(err));
            }
            const Status st = encode(mapped.get());
            av_frame_unref(mapped.get());
            if (!st) {
                return st;
            }
        }
        graph_.reset();  // the kept frames go now
        if (auto st = encode(nullptr); !st) {
            return st;
        }
        if (int err = av_write_trailer(format_.get()); err < 0) {
            return fail(Errc::IoError, "GIF trailer: " + avError(err));
        }
        format_.reset();  // closes the file
        return {};
    }

private:
    GifWriter(std::filesystem::path path, int w, int h, const VideoOptions& o)
        : path_(std::move(path)), width_(w), height_(h), options_(o) {}

    Status buildGraph() {
        graph_.reset(avfilter_graph_alloc());
        if (!graph_) {
            return fail(Errc::Internal, "out of memory for the GIF filter graph");
        }
        const std::string args = "video_size=" + std::to_string(width_) + "x" +
                                 std::to_string(height_) +
                                 ":pix_fmt=" + std::to_string(AV_PIX_FMT_RGBA) +
                                 ":time_base=1/100" + ":pixel_aspect=1/1";
        const AVFilter* buffer = avfilter_get_by_name("buffer");
        const AVFilter* buffersink = avfilter_get_by_name("buffersink");
        if (buffer == nullptr || buffersink == nullptr ||
            avfilter_get_by_name("palettegen") == nullptr ||
            avfilter_get_by_name("paletteuse") == nullptr) {
            return fail(Errc::Unsupported, "this libavfilter has no palettegen/paletteuse");
        }
        int err = avfilter_graph_create_filter(&source_, buffer, "in", args.c_str(), nullptr,
                                               graph_.get());
        if (err >= 0) {
            err = avfilter_graph_create_filter(&sink_, buffersink, "out", nullptr, nullptr,
                                               graph_.get());
        }
        const AVPixelFormat pal8 = AV_PIX_FMT_PAL8;  // the sink's only format
        if (err >= 0) {
            err = av_opt_set_bin(sink_, "pix_fmts", reinterpret_cast<const std::uint8_t*>(&pal8),
                                 sizeof pal8, AV_OPT_SEARCH_CHILDREN);
        }
        if (err < 0) {
            return fail(Errc::Internal, "GIF filter graph: " + avError(err));
        }
        // The description's open input is fed by "in", its open output feeds "out".
        AVFilterInOut* outputs = avfilter_inout_alloc();
        AVFilterInOut* inputs = avfilter_inout_alloc();
        if (outputs == nullptr || inputs == nullptr) {
            avfilter_inout_free(&outputs);
            avfilter_inout_free(&inputs);
            return fail(Errc::Internal, "out of memory for the GIF filter graph");
        }
        outputs->name = av_strdup("in");
        outputs->filter_ctx = source_;
        inputs->name = av_strdup("out");
        inputs->filter_ctx = sink_;
        err = avfilter_graph_parse_ptr(graph_.get(), kGraph, &inputs, &outputs, nullptr);
        avfilter_inout_free(&outputs);
        avfilter_inout_free(&inputs);
        if (err >= 0) {
            err = avfilter_graph_config(graph_.get(), nullptr);
        }
        if (err < 0) {
            return fail(Errc::Internal, "GIF filter graph: " + avError(err));
        }
        return {};
    }

    Status openOutput(std::int64_t finalDelay) {
        const AVCodec* codec = avcodec_find_encoder(AV_CODEC_ID_GIF);
        if (codec == nullptr) {
            return fail(Errc::Unsupported, "this libavcodec has no GIF encoder");
        }
        codec_.reset(avcodec_alloc_context3(codec));
        AVCodecContext* c = codec_.get();
        if (c == nullptr) {
            return fail(Errc::Internal, "out of memory for the GIF encoder");
        }
        c->width = width_;
        c->height = height_;
        c->pix_fmt = AV_PIX_FMT_PAL8;
        c->time_base = kCentiseconds;
        int err = avcodec_open2(c, codec, nullptr);
        if (err < 0) {
            return fail(Errc::Unsupported, "cannot open the GIF encoder: " + avError(err));
        }
        AVFormatContext* fmt = nullptr;
        err = avformat_alloc_output_context2(&fmt, nullptr, "gif", path_.string().c_str());
        if (err < 0 || fmt == nullptr) {
            return fail(Errc::Unsupported, "libavformat has no GIF muxer: " + avError(err));
        }
        format_.reset(fmt);
        stream_ = avformat_new_stream(fmt, nullptr);
        if (stream_ == nullptr) {
            return fail(Errc::Internal, "avformat_new_stream failed");
        }
        stream_->time_base = kCentiseconds;
        avcodec_parameters_from_context(stream_->codecpar, c);
        if ((err = avio_open(&fmt->pb, path_.string().c_str(), AVIO_FLAG_WRITE)) < 0) {
            return fail(Errc::IoError, "cannot write " + path_.string() + ": " + avError(err));
        }
        AVDictionary* opts = nullptr;
        av_dict_set(&opts, "loop", "0", 0);  // forever
        av_dict_set(&opts, "final_delay", std::to_string(finalDelay).c_str(), 0);
        err = avformat_write_header(fmt, &opts);
        av_dict_free(&opts);
        if (err < 0) {
            return fail(Errc::IoError, "GIF header: " + avError(err));
        }
        packet_.reset(av_packet_alloc());
        if (!packet_) {
            return fail(Errc::Internal, "out of memory for a GIF packet");
        }
        return {};
    }

    Status encode(AVFrame* frame) {
        return encodeAndWrite(*codec_, frame, *format_, *stream_, *packet_, "GIF");
    }

    // Where frame i ends, in centiseconds: rounded so the total stays on time, and at least 2
    // cs per frame (many viewers show shorter delays as 10 cs).
    std::int64_t endOfFrame(std::uint64_t i) const {
        const auto at = [&](std::uint64_t k) {
            return std::llround(static_cast<double>(k) * 100.0 / options_.fps);
        };
        return std::max<std::int64_t>(lastEnd_ + 2, at(i + 1));
    }

    bool samePixels(const AVFrame& a, const AVFrame& b) const {
        const auto row = static_cast<std::size_t>(width_) * 4;
        for (int y = 0; y < height_; ++y) {
            if (std::memcmp(a.data[0] + static_cast<std::ptrdiff_t>(y) * a.linesize[0],
                            b.data[0] + static_cast<std::ptrdiff_t>(y) * b.linesize[0], row) != 0) {
                return false;
            }
        }
        return true;
    }

    std::filesystem::path path_;
    int width_, height_;
    VideoOptions options_;
    FilterGraphPtr graph_;
    AVFilterContext* source_ = nullptr;  // owned by graph_
    AVFilterContext* sink_ = nullptr;    // owned by graph_
    FramePtr last_;                      // the last frame sent, to merge repeats
    std::uint64_t frames_ = 0;           // written, repeats included
    std::uint64_t kept_ = 0;             // held by the graph
    std::int64_t lastEnd_ = 0;           // cs: where the last frame sent ends
    bool finished_ = false;
    FormatPtr format_;
    CodecPtr codec_;
    AVStream* stream_ = nullptr;  // owned by format_
    PacketPtr packet_;
};

}  // namespace

Result<std::unique_ptr<VideoWriter>> openGif(const std::filesystem::path& out, int width,
                                             int height, const VideoOptions& options) {
    if (width > 65535 || height > 65535) {
        return fail(Errc::InvalidArgument, "GIF sides are at most 65535 px");
    }
    return GifWriter::open(out, width, height, options);
}

}  // namespace puppet::video::detail
