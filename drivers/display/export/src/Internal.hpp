#pragma once

// The writers behind openVideo() (private to the export library).

#include <filesystem>
#include <memory>

#include <puppet/export/VideoWriter.hpp>

namespace puppet::video::detail {

Result<std::unique_ptr<VideoWriter>> openGif(const std::filesystem::path& out, int width,
                                             int height, const VideoOptions& options);
Result<std::unique_ptr<VideoWriter>> openPngSequence(const std::filesystem::path& pattern,
                                                     int width, int height,
                                                     const VideoOptions& options);
Result<std::unique_ptr<VideoWriter>> openMp4(const std::filesystem::path& out, int width,
                                             int height, const VideoOptions& options);

}  // namespace puppet::video::detail
