// MP4 and GIF export in a build without ffmpeg: clear refusals (PNG sequences still work).

#include "Internal.hpp"

namespace puppet::video::detail {

Result<std::unique_ptr<VideoWriter>> openMp4(const std::filesystem::path&, int, int,
                                             const VideoOptions&) {
    return fail(Errc::Unsupported,
                "this build has no MP4 export (configure with libavcodec-dev, libavformat-dev, "
                "libavfilter-dev, libswscale-dev): use a PNG sequence");
}

Result<std::unique_ptr<VideoWriter>> openGif(const std::filesystem::path&, int, int,
                                             const VideoOptions&) {
    return fail(Errc::Unsupported,
                "this build has no GIF export (configure with libavcodec-dev, libavformat-dev, "
                "libavfilter-dev, libswscale-dev): use a PNG sequence");
}

}  // namespace puppet::video::detail
