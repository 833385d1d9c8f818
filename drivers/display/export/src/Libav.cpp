#include "Libav.hpp"

namespace puppet::video::detail {

Status encodeAndWrite(AVCodecContext& codec, AVFrame* frame, AVFormatContext& format,
                      AVStream& stream, AVPacket& packet, const char* what) {
    int err = avcodec_send_frame(&codec, frame);
    if (err < 0) {
        return fail(Errc::Internal, std::string(what) + " encode: " + avError(err));
    }
    while ((err = avcodec_receive_packet(&codec, &packet)) >= 0) {
        av_packet_rescale_ts(&packet, codec.time_base, stream.time_base);
        packet.stream_index = stream.index;
        if ((err = av_interleaved_write_frame(&format, &packet)) < 0) {
            return fail(Errc::IoError, std::string(what) + " write: " + avError(err));
        }
    }
    if (err != AVERROR(EAGAIN) && err != AVERROR_EOF) {
        return fail(Errc::Internal, std::string(what) + " encode: " + avError(err));
    }
    return {};
}

}  // namespace puppet::video::detail
