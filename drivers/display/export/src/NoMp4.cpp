// MP4 export in a build without ffmpeg: a clear refusal.

#include "Internal.hpp"

namespace puppet::video::detail {

Result<std::unique_ptr<VideoWriter>> openMp4(const std::filesystem::path&, int, int,
                                             const VideoOptions&) {
    return fail(Errc::Unsupported,
                "this build has no MP4 export (configure with libavcodec-dev, libavformat-dev, "
                "libswscale-dev): use .gif or a PNG sequence");
}

}  // namespace puppet::video::detail
