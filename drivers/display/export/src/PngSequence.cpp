// PNG sequence: one file per frame, named by the pattern's %d (OpenCV's PNG encoder).

#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <puppet/render/Color.hpp>

#include "Internal.hpp"

namespace puppet::video::detail {

namespace {

class PngSequenceWriter final : public VideoWriter {
public:
    PngSequenceWriter(std::string pattern, int w, int h, const VideoOptions& o)
        : pattern_(std::move(pattern)),
          width_(w),
          height_(h),
          options_(o),
          next_(o.firstNumber),
          image_(h, w, o.transparent ? CV_8UC4 : CV_8UC3) {}

    Status write(const FrameView& f) override {
        if (f.width != width_ || f.height != height_ || f.rgba == nullptr) {
            return fail(Errc::InvalidArgument, "PNG frame size differs from the sequence's");
        }
        for (int y = 0; y < height_; ++y) {
            const std::uint8_t* s = f.rgba + static_cast<std::ptrdiff_t>(y) * f.stride;
            std::uint8_t* d = image_.ptr<std::uint8_t>(y);
            for (int x = 0; x < width_; ++x, s += 4) {
                if (options_.transparent) {  // straight alpha for the file
                    d[0] = render::unpremultiplySrgb(s[2], s[3]);
                    d[1] = render::unpremultiplySrgb(s[1], s[3]);
                    d[2] = render::unpremultiplySrgb(s[0], s[3]);
                    d[3] = s[3];
                    d += 4;
                } else {
                    d[0] = s[2];
                    d[1] = s[1];
                    d[2] = s[0];
                    d += 3;
                }
            }
        }
        auto name = sequenceName(pattern_, next_);
        if (!name) {
            return tl::unexpected(name.error());
        }
        const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, 6};
        bool ok = false;
        try {
            ok = cv::imwrite(*name, image_, params);
        } catch (const cv::Exception& e) {
            return fail(Errc::IoError, "cannot write " + *name + ": " + e.what());
        }
        if (!ok) {
            return fail(Errc::IoError, "cannot write " + *name);
        }
        ++next_;
        return {};
    }

    Status finish() override { return {}; }

private:
    std::string pattern_;
    int width_, height_;
    VideoOptions options_;
    std::int64_t next_;
    cv::Mat image_;
};

}  // namespace

Result<std::unique_ptr<VideoWriter>> openPngSequence(const std::filesystem::path& pattern,
                                                     int width, int height,
                                                     const VideoOptions& options) {
    const auto dir = pattern.parent_path();
    std::error_code ec;
    if (!dir.empty() && !std::filesystem::is_directory(dir, ec)) {
        return fail(Errc::NotFound, "folder " + dir.string() + " does not exist");
    }
    return std::unique_ptr<VideoWriter>(
        new PngSequenceWriter(pattern.string(), width, height, options));
}

}  // namespace puppet::video::detail
