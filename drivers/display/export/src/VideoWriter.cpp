#include <algorithm>
#include <cctype>
#include <cmath>
#include <optional>

#include <puppet/base/BinaryIO.hpp>
#include <puppet/export/VideoWriter.hpp>

#include "Internal.hpp"

namespace puppet::video {

namespace {

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

// "'s'" built by appends (GCC 12 misreports "'" + std::string as overlapping memcpy).
std::string quoted(const std::string& s) {
    std::string r;
    r.reserve(s.size() + 2);
    r += '\'';
    r += s;
    r += '\'';
    return r;
}

// Finds the one integer conversion of a sequence pattern: its position, length and width.
struct Conversion {
    std::size_t at = 0, length = 0;
    int width = 0;
};

Result<Conversion> findConversion(const std::string& pattern) {
    std::optional<Conversion> found;
    for (std::size_t i = 0; i < pattern.size(); ++i) {
        if (pattern[i] != '%') {
            continue;
        }
        if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
            ++i;
            continue;
        }
        std::size_t j = i + 1;
        int width = 0;
        while (j < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[j]))) {
            width = width * 10 + (pattern[j] - '0');
            if (width > 12) {
                return fail(Errc::InvalidArgument, quoted(pattern) + ": number width over 12");
            }
            ++j;
        }
        if (j >= pattern.size() || pattern[j] != 'd') {
            return fail(Errc::InvalidArgument,
                        quoted(pattern) + ": only %d or %0Nd may appear (use %% for a '%')");
        }
        if (found) {
            return fail(Errc::InvalidArgument, quoted(pattern) + " has more than one %d");
        }
        found = Conversion{i, j + 1 - i, width};
        i = j;
    }
    if (!found) {
        return fail(Errc::InvalidArgument, quoted(pattern) + " has no %d for the frame number");
    }
    return *found;
}

// An MP4 or GIF written under a temporary name beside the output and renamed over it once
// finish() succeeds: an interrupted or failed render leaves the previous file as it was.
class ReplacingWriter final : public VideoWriter {
public:
    ReplacingWriter(std::unique_ptr<VideoWriter> inner, std::filesystem::path target,
                    std::filesystem::path temp)
        : inner_(std::move(inner)), target_(std::move(target)), temp_(std::move(temp)) {}
    ReplacingWriter(const ReplacingWriter&) = delete;
    ReplacingWriter& operator=(const ReplacingWriter&) = delete;
    ~ReplacingWriter() override {
        inner_.reset();  // closes the file first
        if (!renamed_) {
            std::error_code ec;
            std::filesystem::remove(temp_, ec);
        }
    }

    Status write(const FrameView& frame) override { return inner_->write(frame); }

    Status finish() override {
        if (renamed_) {
            return {};
        }
        if (auto st = inner_->finish(); !st) {
            return st;
        }
        std::error_code ec;
        std::filesystem::rename(temp_, target_, ec);
        if (ec) {
            return fail(Errc::IoError, "cannot replace " + target_.string() + ": " + ec.message());
        }
        renamed_ = true;
        return {};
    }

private:
    std::unique_ptr<VideoWriter> inner_;
    std::filesystem::path target_, temp_;
    bool renamed_ = false;
};

Result<std::unique_ptr<VideoWriter>> replacing(
    const std::filesystem::path& out,
    Result<std::unique_ptr<VideoWriter>> (*open)(const std::filesystem::path&, int, int,
                                                 const VideoOptions&),
    int width, int height, const VideoOptions& options) {
    std::error_code ec;
    if (std::filesystem::is_directory(out, ec)) {
        return fail(Errc::InvalidArgument, out.string() + " is a folder");
    }
    const auto temp = bin::tempPathBeside(out);
    auto inner = open(temp, width, height, options);
    if (!inner) {
        std::filesystem::remove(temp, ec);
        return inner;
    }
    return std::unique_ptr<VideoWriter>(new ReplacingWriter(std::move(*inner), out, temp));
}

}  // namespace

Result<Container> containerFor(const std::filesystem::path& out) {
    const std::string ext = lower(out.extension().string());
    const std::string name = out.filename().string();
    if (name.find('%') != std::string::npos) {
        if (ext != ".png") {
            return fail(Errc::InvalidArgument,
                        quoted(out.string()) + ": a numbered sequence must end in .png");
        }
        if (auto c = findConversion(out.string()); !c) {
            return tl::unexpected(c.error());
        }
        return Container::PngSequence;
    }
    if (ext == ".mp4") {
        return Container::Mp4;
    }
    if (ext == ".gif") {
        return Container::Gif;
    }
    if (ext == ".png") {
        return fail(Errc::InvalidArgument, quoted(out.string()) +
                                               ": a PNG output needs %04d in its name (one "
                                               "file per frame)");
    }
    return fail(Errc::InvalidArgument,
                quoted(out.string()) + ": unknown output type (.mp4, .gif or NAME%04d.png)");
}

Result<std::string> sequenceName(const std::string& pattern, std::int64_t number) {
    auto c = findConversion(pattern);
    if (!c) {
        return tl::unexpected(c.error());
    }
    const std::string magnitude = std::to_string(number < 0 ? -number : number);
    const std::size_t width = static_cast<std::size_t>(c->width);
    std::string digits;
    if (number < 0) {
        digits += '-';
    }
    if (width > magnitude.size()) {
        digits.append(width - magnitude.size(), '0');
    }
    digits += magnitude;
    std::string out;
    for (std::size_t i = 0; i < pattern.size(); ++i) {
        if (i == c->at) {
            out += digits;
            i += c->length - 1;
        } else if (pattern[i] == '%' && i + 1 < pattern.size() && pattern[i + 1] == '%') {
            out += '%';
            ++i;
        } else {
            out += pattern[i];
        }
    }
    return out;
}

Result<std::unique_ptr<VideoWriter>> openVideo(const std::filesystem::path& out, int width,
                                               int height, const VideoOptions& options) {
    constexpr int kMaxSide = 8192;
    if (width <= 0 || height <= 0 || width > kMaxSide || height > kMaxSide) {
        return fail(Errc::InvalidArgument, "video size " + std::to_string(width) + "x" +
                                               std::to_string(height) + " outside 1..8192");
    }
    if (!(options.fps > 0 && options.fps <= 240 && std::isfinite(options.fps))) {
        return fail(Errc::InvalidArgument, "fps must be within (0, 240]");
    }
    auto container = containerFor(out);
    if (!container) {
        return tl::unexpected(container.error());
    }
    switch (*container) {
        case Container::Mp4:
            if (options.transparent) {
                return fail(Errc::InvalidArgument,
                            "MP4 (H.264) has no transparency: use .gif or a PNG sequence");
            }
            return replacing(out, &detail::openMp4, width, height, options);
        case Container::Gif:
            return replacing(out, &detail::openGif, width, height, options);
        case Container::PngSequence:
            return detail::openPngSequence(out, width, height, options);
    }
    return fail(Errc::Internal, "unknown container");
}

}  // namespace puppet::video
