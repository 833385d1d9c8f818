// MP4 with H.264 (libx264 when libavcodec has it, else any H.264 encoder), BT.709 limited
// range 4:2:0 as players expect; frames converted from RGBA with libswscale.

extern "C" {
#include <libswscale/swscale.h>

#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
}

#include <memory>
#include <string>

#include "Internal.hpp"
#include "Libav.hpp"

namespace puppet::video::detail {

namespace {

struct SwsDeleter {
    void operator()(SwsContext* s) const { sws_freeContext(s); }
};

class Mp4Writer final : public VideoWriter {
public:
    static Result<std::unique_ptr<VideoWriter>> open(const std::filesystem::path& path, int w,
                                                     int h, const VideoOptions& o) {
        if (w % 2 != 0 || h % 2 != 0) {
            return fail(Errc::InvalidArgument,
                        "MP4 (H.264 4:2:0) needs an even width and "
                        "height, got " +
                            std::to_string(w) + "x" + std::to_string(h));
        }
        av_log_set_level(AV_LOG_ERROR);
        std::unique_ptr<Mp4Writer> m(new Mp4Writer());
        m->width_ = w;
        m->height_ = h;
        AVFormatContext* fmt = nullptr;
        int err = avformat_alloc_output_context2(&fmt, nullptr, "mp4", path.string().c_str());
        if (err < 0 || fmt == nullptr) {
            return fail(Errc::Unsupported, "libavformat has no mp4 muxer: " + avError(err));
        }
        m->format_.reset(fmt);
        const AVCodec* codec = avcodec_find_encoder_by_name("libx264");
        if (codec == nullptr) {
            codec = avcodec_find_encoder(AV_CODEC_ID_H264);
        }
        if (codec == nullptr) {
            return fail(Errc::Unsupported, "this libavcodec has no H.264 encoder");
        }
        m->codec_.reset(avcodec_alloc_context3(codec));
        AVCodecContext* c = m->codec_.get();
        const AVRational rate = av_d2q(o.fps, 100000);
        c->width = w;
        c->height = h;
        c->time_base = av_inv_q(rate);
        c->framerate = rate;
        c->pix_fmt = AV_PIX_FMT_YUV420P;
        c->gop_size = std::max(1, static_cast<int>(o.fps * 2));
        c->max_b_frames = 2;
        c->color_range = AVCOL_RANGE_MPEG;
        c->colorspace = AVCOL_SPC_BT709;
        c->color_primaries = AVCOL_PRI_BT709;
        c->color_trc = AVCOL_TRC_IEC61966_2_1;
        if (fmt->oformat->flags & AVFMT_GLOBALHEADER) {
            c->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
        }
        if (std::string(codec->name) == "libx264") {
            av_opt_set(c->priv_data, "preset", "medium", 0);
            av_opt_set(c->priv_data, "crf", std::to_string(o.quality).c_str(), 0);
        }
        if ((err = avcodec_open2(c, codec, nullptr)) < 0) {
            return fail(Errc::Unsupported,
                        std::string("cannot open ") + codec->name + ": " + avError(err));
        }
        m->stream_ = avformat_new_stream(fmt, nullptr);
        if (m->stream_ == nullptr) {
            return fail(Errc::Internal, "avformat_new_stream failed");
        }
        m->stream_->time_base = c->time_base;
        m->stream_->avg_frame_rate = rate;
        avcodec_parameters_from_context(m->stream_->codecpar, c);
        if ((err = avio_open(&fmt->pb, path.string().c_str(), AVIO_FLAG_WRITE)) < 0) {
            return fail(Errc::IoError, "cannot write " + path.string() + ": " + avError(err));
        }
        AVDictionary* opts = nullptr;
        av_dict_set(&opts, "movflags", "+faststart", 0);
        err = avformat_write_header(fmt, &opts);
        av_dict_free(&opts);
        if (err < 0) {
            return fail(Errc::IoError, "mp4 header: " + avError(err));
        }
        m->frame_.reset(av_frame_alloc());
        m->packet_.reset(av_packet_alloc());
        m->frame_->format = c->pix_fmt;
        m->frame_->width = w;
        m->frame_->height = h;
        if ((err = av_frame_get_buffer(m->frame_.get(), 0)) < 0) {
            return fail(Errc::Internal, "frame buffer: " + avError(err));
        }
        m->sws_.reset(sws_getContext(w, h, AV_PIX_FMT_RGBA, w, h, AV_PIX_FMT_YUV420P,
                                     SWS_BICUBIC | SWS_ACCURATE_RND | SWS_FULL_CHR_H_INT, nullptr,
                                     nullptr, nullptr));
        if (!m->sws_) {
            return fail(Errc::Unsupported, "swscale cannot convert RGBA to YUV420P");
        }
        const int* bt709 = sws_getCoefficients(SWS_CS_ITU709);
        sws_setColorspaceDetails(m->sws_.get(), bt709, 1, bt709, 0, 0, 1 << 16, 1 << 16);
        m->open_ = true;
        return std::unique_ptr<VideoWriter>(m.release());
    }

    ~Mp4Writer() override {
        if (open_ && !finished_) {  // not when open() failed half-way: no packet, no header
            (void)finish();
        }
    }

    Status write(const FrameView& f) override {
        if (finished_) {
            return fail(Errc::InvalidArgument, "MP4 already finished");
        }
        if (f.width != width_ || f.height != height_ || f.rgba == nullptr) {
            return fail(Errc::InvalidArgument, "MP4 frame size differs from the video's");
        }
        int err = av_frame_make_writable(frame_.get());
        if (err < 0) {
            return fail(Errc::Internal, "frame not writable: " + avError(err));
        }
        const std::uint8_t* src[1] = {f.rgba};
        const int srcStride[1] = {f.stride};
        sws_scale(sws_.get(), src, srcStride, 0, height_, frame_->data, frame_->linesize);
        frame_->pts = next_++;
        return send(frame_.get());
    }

    Status finish() override {
        if (finished_) {
            return {};
        }
        finished_ = true;
        if (auto st = send(nullptr); !st) {
            return st;
        }
        const int err = av_write_trailer(format_.get());
        if (err < 0) {
            return fail(Errc::IoError, "mp4 trailer: " + avError(err));
        }
        return {};
    }

private:
    Mp4Writer() = default;

    Status send(AVFrame* frame) {
        return encodeAndWrite(*codec_, frame, *format_, *stream_, *packet_, "MP4");
    }

    int width_ = 0, height_ = 0;
    std::int64_t next_ = 0;
    bool open_ = false;  // open() got to the end
    bool finished_ = false;
    FormatPtr format_;
    CodecPtr codec_;
    AVStream* stream_ = nullptr;  // owned by format_
    FramePtr frame_;
    PacketPtr packet_;
    std::unique_ptr<SwsContext, SwsDeleter> sws_;
};

}  // namespace

Result<std::unique_ptr<VideoWriter>> openMp4(const std::filesystem::path& out, int width,
                                             int height, const VideoOptions& options) {
    return Mp4Writer::open(out, width, height, options);
}

}  // namespace puppet::video::detail
