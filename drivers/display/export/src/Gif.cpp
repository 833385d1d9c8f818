// GIF89a encoder: frames are kept until finish(), then one global palette is built by median
// cut over a 15-bit histogram of every frame (Heckbert 1982), pixels are mapped with a 4x4
// ordered dither (a fixed pattern, so still areas do not shimmer) and each frame stores only
// the rectangle that changed, unchanged pixels transparent. LZW as in the GIF89a spec
// (variable code size 9..12 bits, clear code when the table is full).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <string>
#include <vector>

#include <puppet/render/Color.hpp>

#include "Internal.hpp"

namespace puppet::video::detail {

namespace {

constexpr std::uint8_t kTransparent = 255;  // palette index reserved for "no pixel here"
constexpr int kPaletteColors = 255;

struct Rgb {
    std::uint8_t r = 0, g = 0, b = 0;
};

// ---- palette -----------------------------------------------------------------------------------

struct Histogram {
    std::vector<std::uint64_t> count, r, g, b;  // 32768 bins (5 bits per channel)
    Histogram() : count(32768), r(32768), g(32768), b(32768) {}
    void add(std::uint8_t cr, std::uint8_t cg, std::uint8_t cb) {
        const std::size_t bin =
            (std::size_t{cr} >> 3) << 10 | (std::size_t{cg} >> 3) << 5 | (cb >> 3);
        ++count[bin];
        r[bin] += cr;
        g[bin] += cg;
        b[bin] += cb;
    }
};

std::vector<Rgb> medianCut(const Histogram& h, int colors) {
    std::vector<std::uint32_t> bins;
    for (std::uint32_t i = 0; i < 32768; ++i) {
        if (h.count[i] > 0) {
            bins.push_back(i);
        }
    }
    auto channel = [](std::uint32_t bin, int c) {
        return static_cast<int>((bin >> (10 - 5 * c)) & 31u);
    };
    struct Box {
        std::size_t begin, end;
        std::uint64_t weight;
        int axis, extent;
    };
    auto measure = [&](std::size_t begin, std::size_t end) {
        Box box{begin, end, 0, 0, 0};
        int lo[3] = {31, 31, 31}, hi[3] = {0, 0, 0};
        for (std::size_t i = begin; i < end; ++i) {
            box.weight += h.count[bins[i]];
            for (int c = 0; c < 3; ++c) {
                lo[c] = std::min(lo[c], channel(bins[i], c));
                hi[c] = std::max(hi[c], channel(bins[i], c));
            }
        }
        // Green weighs most, then red (rough perceptual weights).
        static constexpr int kWeight[3] = {3, 4, 2};
        for (int c = 0; c < 3; ++c) {
            const int e = (hi[c] - lo[c]) * kWeight[c];
            if (e > box.extent) {
                box.extent = e;
                box.axis = c;
            }
        }
        return box;
    };
    std::vector<Box> boxes;
    if (!bins.empty()) {
        boxes.push_back(measure(0, bins.size()));
    }
    while (static_cast<int>(boxes.size()) < colors) {
        std::size_t pick = boxes.size();
        double best = 0;
        for (std::size_t i = 0; i < boxes.size(); ++i) {
            const double score = static_cast<double>(boxes[i].extent) *
                                 std::sqrt(static_cast<double>(boxes[i].weight));
            if (boxes[i].end - boxes[i].begin > 1 && score > best) {
                best = score;
                pick = i;
            }
        }
        if (pick == boxes.size()) {
            break;  // every box is one bin
        }
        const Box box = boxes[pick];
        std::sort(bins.begin() + static_cast<std::ptrdiff_t>(box.begin),
                  bins.begin() + static_cast<std::ptrdiff_t>(box.end),
                  [&](std::uint32_t a, std::uint32_t b) {
                      return channel(a, box.axis) < channel(b, box.axis);
                  });
        std::uint64_t acc = 0;
        std::size_t cut = box.begin + 1;
        for (std::size_t i = box.begin; i < box.end - 1; ++i) {
            acc += h.count[bins[i]];
            cut = i + 1;
            if (acc * 2 >= box.weight) {
                break;
            }
        }
        boxes[pick] = measure(box.begin, cut);
        boxes.push_back(measure(cut, box.end));
    }
    std::vector<Rgb> palette;
    for (const Box& box : boxes) {
        std::uint64_t n = 0, r = 0, g = 0, b = 0;
        for (std::size_t i = box.begin; i < box.end; ++i) {
            n += h.count[bins[i]];
            r += h.r[bins[i]];
            g += h.g[bins[i]];
            b += h.b[bins[i]];
        }
        palette.push_back({static_cast<std::uint8_t>((r + n / 2) / n),
                           static_cast<std::uint8_t>((g + n / 2) / n),
                           static_cast<std::uint8_t>((b + n / 2) / n)});
    }
    if (palette.empty()) {
        palette.push_back({0, 0, 0});
    }
    return palette;
}

// Nearest palette entry for 6-bit-per-channel cells, computed on first use.
class InverseMap {
public:
    explicit InverseMap(const std::vector<Rgb>& palette)
        : palette_(palette), cells_(std::size_t{1} << 18, 0xffff) {}
    std::uint8_t operator()(int r, int g, int b) {
        const std::size_t cell =
            std::size_t(r >> 2) << 12 | std::size_t(g >> 2) << 6 | std::size_t(b >> 2);
        std::uint16_t& v = cells_[cell];
        if (v == 0xffff) {
            const int cr = (r & ~3) + 2, cg = (g & ~3) + 2, cb = (b & ~3) + 2;
            int best = 0;
            long bestD = -1;
            for (std::size_t i = 0; i < palette_.size(); ++i) {
                const long dr = cr - palette_[i].r, dg = cg - palette_[i].g,
                           db = cb - palette_[i].b;
                const long d = 3 * dr * dr + 4 * dg * dg + 2 * db * db;
                if (bestD < 0 || d < bestD) {
                    bestD = d;
                    best = static_cast<int>(i);
                }
            }
            v = static_cast<std::uint16_t>(best);
        }
        return static_cast<std::uint8_t>(v);
    }

private:
    const std::vector<Rgb>& palette_;
    std::vector<std::uint16_t> cells_;
};

// ---- LZW ---------------------------------------------------------------------------------------

class LzwEncoder {
public:
    LzwEncoder() : table_(std::size_t{1} << 20, 0) {}

    // Appends the image data (min code size 8) as sub-blocks to `out`.
    void encode(const std::vector<std::uint8_t>& indices, std::vector<std::uint8_t>& out) {
        out.push_back(8);
        block_.clear();
        acc_ = 0;
        bits_ = 0;
        reset();
        emit(kClear);
        if (!indices.empty()) {
            std::uint32_t cur = indices[0];
            for (std::size_t i = 1; i < indices.size(); ++i) {
                const std::uint32_t key = cur << 8 | indices[i];
                const std::uint16_t hit = table_[key];
                if (hit != 0) {
                    cur = hit;
                    continue;
                }
                emit(cur);
                if (next_ < 4096) {
                    table_[key] = static_cast<std::uint16_t>(next_);
                    used_.push_back(key);
                    if (next_ == (1u << size_) && size_ < 12) {
                        ++size_;
                    }
                    ++next_;
                } else {
                    emit(kClear);
                    reset();
                }
                cur = indices[i];
            }
            emit(cur);
        }
        emit(kEnd);
        if (bits_ > 0) {
            push(static_cast<std::uint8_t>(acc_ & 0xffu));
        }
        flushBlock(out);
        out.push_back(0);  // block terminator
    }

private:
    static constexpr std::uint32_t kClear = 256, kEnd = 257;

    void reset() {
        for (std::uint32_t k : used_) {
            table_[k] = 0;
        }
        used_.clear();
        size_ = 9;
        next_ = 258;
    }
    void emit(std::uint32_t code) {
        acc_ |= std::uint64_t{code} << bits_;
        bits_ += size_;
        while (bits_ >= 8) {
            push(static_cast<std::uint8_t>(acc_ & 0xffu));
            acc_ >>= 8;
            bits_ -= 8;
        }
    }
    void push(std::uint8_t byte) { block_.push_back(byte); }
    void flushBlock(std::vector<std::uint8_t>& out) {
        for (std::size_t i = 0; i < block_.size(); i += 255) {
            const std::size_t n = std::min<std::size_t>(255, block_.size() - i);
            out.push_back(static_cast<std::uint8_t>(n));
            out.insert(out.end(), block_.begin() + static_cast<std::ptrdiff_t>(i),
                       block_.begin() + static_cast<std::ptrdiff_t>(i + n));
        }
    }

    std::vector<std::uint16_t> table_;  // (prefix << 8 | byte) -> code, 0 = none
    std::vector<std::uint32_t> used_;
    std::vector<std::uint8_t> block_;
    std::uint64_t acc_ = 0;
    std::uint32_t bits_ = 0, size_ = 9, next_ = 258;
};

void put16(std::vector<std::uint8_t>& out, int v) {
    out.push_back(static_cast<std::uint8_t>(v & 0xff));
    out.push_back(static_cast<std::uint8_t>((v >> 8) & 0xff));
}

// ---- writer ------------------------------------------------------------------------------------

class GifWriter final : public VideoWriter {
public:
    GifWriter(std::filesystem::path out, int w, int h, const VideoOptions& o)
        : path_(std::move(out)), width_(w), height_(h), options_(o) {}

    Status write(const FrameView& f) override {
        if (f.width != width_ || f.height != height_ || f.rgba == nullptr) {
            return fail(Errc::InvalidArgument, "GIF frame size differs from the animation's");
        }
        const std::size_t bytes =
            static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_) * 4;
        if ((frames_.size() + 1) * bytes > options_.maxGifBytes) {
            return fail(Errc::TooLarge, "GIF over " + std::to_string(options_.maxGifBytes >> 20) +
                                            " MiB of frames: use MP4 or fewer/smaller frames");
        }
        std::vector<std::uint8_t> frame(bytes);
        for (int y = 0; y < height_; ++y) {
            const std::uint8_t* s = f.rgba + static_cast<std::ptrdiff_t>(y) * f.stride;
            std::uint8_t* d = frame.data() + static_cast<std::size_t>(y * width_) * 4;
            for (int x = 0; x < width_; ++x, s += 4, d += 4) {
                if (options_.transparent) {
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
        frames_.push_back(std::move(frame));
        return {};
    }

    Status finish() override {
        if (frames_.empty()) {
            return fail(Errc::InvalidArgument, "GIF with no frames");
        }
        Histogram hist;
        for (const auto& f : frames_) {
            for (std::size_t i = 0; i < f.size(); i += 4) {
                if (f[i + 3] != 0) {
                    hist.add(f[i], f[i + 1], f[i + 2]);
                }
            }
        }
        const std::vector<Rgb> palette = medianCut(hist, kPaletteColors);
        InverseMap nearest(palette);

        std::vector<std::uint8_t> out = {'G', 'I', 'F', '8', '9', 'a'};
        put16(out, width_);
        put16(out, height_);
        out.push_back(0xf7);  // global colour table, 8 bits per primary, 256 entries
        out.push_back(kTransparent);
        out.push_back(0);
        for (int i = 0; i < 256; ++i) {
            const Rgb c =
                i < static_cast<int>(palette.size()) ? palette[static_cast<std::size_t>(i)] : Rgb{};
            out.push_back(c.r);
            out.push_back(c.g);
            out.push_back(c.b);
        }
        const std::uint8_t loop[] = {0x21, 0xff, 0x0b, 'N', 'E',  'T',  'S',  'C',  'A', 'P',
                                     'E',  '2',  '.',  '0', 0x03, 0x01, 0x00, 0x00, 0x00};
        out.insert(out.end(), std::begin(loop), std::end(loop));

        // 4x4 Bayer thresholds, centred: offsets in [-7.5, 7.5] 8-bit units.
        static constexpr int kBayer[16] = {0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5};
        const std::size_t n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
        std::vector<std::uint8_t> index(n), previous(n, kTransparent), rect;
        LzwEncoder lzw;
        std::size_t lastDelayAt = 0;
        int lastDelay = 0;
        for (std::size_t fi = 0; fi < frames_.size(); ++fi) {
            const auto& f = frames_[fi];
            for (int y = 0; y < height_; ++y) {
                for (int x = 0; x < width_; ++x) {
                    const std::size_t p = static_cast<std::size_t>(y * width_ + x);
                    if (f[p * 4 + 3] == 0) {
                        index[p] = kTransparent;
                        continue;
                    }
                    const int d = kBayer[(y & 3) * 4 + (x & 3)] - 8;
                    auto ch = [&](int c) {
                        return std::clamp(int{f[p * 4 + static_cast<std::size_t>(c)]} + d, 0, 255);
                    };
                    index[p] = nearest(ch(0), ch(1), ch(2));
                }
            }
            const int delay = delayOf(fi);
            // The rectangle that changed (opaque animations draw over the previous frame).
            int x0 = 0, y0 = 0, x1 = width_ - 1, y1 = height_ - 1;
            const bool delta = !options_.transparent && fi > 0;
            if (delta) {
                x0 = width_;
                y0 = height_;
                x1 = -1;
                y1 = -1;
                for (int y = 0; y < height_; ++y) {
                    for (int x = 0; x < width_; ++x) {
                        const std::size_t p = static_cast<std::size_t>(y * width_ + x);
                        if (index[p] != previous[p]) {
                            x0 = std::min(x0, x);
                            x1 = std::max(x1, x);
                            y0 = std::min(y0, y);
                            y1 = std::max(y1, y);
                        }
                    }
                }
                if (x1 < 0) {  // nothing changed: show the previous frame longer
                    lastDelay += delay;
                    out[lastDelayAt] = static_cast<std::uint8_t>(lastDelay & 0xff);
                    out[lastDelayAt + 1] = static_cast<std::uint8_t>((lastDelay >> 8) & 0xff);
                    continue;
                }
            }
            const int rw = x1 - x0 + 1, rh = y1 - y0 + 1;
            rect.resize(static_cast<std::size_t>(rw) * static_cast<std::size_t>(rh));
            for (int y = 0; y < rh; ++y) {
                for (int x = 0; x < rw; ++x) {
                    const std::size_t p = static_cast<std::size_t>((y + y0) * width_ + x + x0);
                    rect[static_cast<std::size_t>(y * rw + x)] =
                        delta && index[p] == previous[p] ? kTransparent : index[p];
                }
            }
            std::swap(previous, index);
            // Graphic control: disposal 1 (keep) for deltas, 2 (restore background) with alpha.
            out.push_back(0x21);
            out.push_back(0xf9);
            out.push_back(4);
            out.push_back(static_cast<std::uint8_t>((options_.transparent ? 2 : 1) << 2 | 1));
            lastDelayAt = out.size();
            lastDelay = delay;
            put16(out, delay);
            out.push_back(kTransparent);
            out.push_back(0);
            out.push_back(0x2c);
            put16(out, x0);
            put16(out, y0);
            put16(out, rw);
            put16(out, rh);
            out.push_back(0);
            lzw.encode(rect, out);
        }
        out.push_back(0x3b);
        frames_.clear();
        std::ofstream file(path_, std::ios::binary | std::ios::trunc);
        if (!file) {
            return fail(Errc::IoError, "cannot write " + path_.string());
        }
        file.write(reinterpret_cast<const char*>(out.data()),
                   static_cast<std::streamsize>(out.size()));
        if (!file) {
            return fail(Errc::IoError, "write failed: " + path_.string());
        }
        return {};
    }

private:
    // Centiseconds of frame i, rounding so the total stays on time.
    int delayOf(std::size_t i) const {
        const auto at = [&](std::size_t k) {
            return static_cast<int>(std::lround(static_cast<double>(k) * 100.0 / options_.fps));
        };
        return std::max(2, at(i + 1) - at(i));
    }

    std::filesystem::path path_;
    int width_, height_;
    VideoOptions options_;
    std::vector<std::vector<std::uint8_t>> frames_;
};

}  // namespace

Result<std::unique_ptr<VideoWriter>> openGif(const std::filesystem::path& out, int width,
                                             int height, const VideoOptions& options) {
    if (width > 65535 || height > 65535) {
        return fail(Errc::InvalidArgument, "GIF sides are at most 65535 px");
    }
    std::ofstream probe(out, std::ios::binary | std::ios::trunc);
    if (!probe) {
        return fail(Errc::IoError, "cannot write " + out.string());
    }
    return std::unique_ptr<VideoWriter>(new GifWriter(out, width, height, options));
}

}  // namespace puppet::video::detail
