#include <cstdio>
#include <fstream>
#include <pthread.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#include <zlib.h>

#include <puppet/base/Log.hpp>
#include <puppet/firmware/Recorder.hpp>

namespace puppet::firmware {

namespace {

void put32(std::vector<std::uint8_t>& out, std::uint32_t v) {
    for (int s = 24; s >= 0; s -= 8) {
        out.push_back(static_cast<std::uint8_t>(v >> s));
    }
}

void chunk(std::vector<std::uint8_t>& out, const char* type, const std::uint8_t* data,
           std::size_t n) {
    put32(out, static_cast<std::uint32_t>(n));
    const std::size_t start = out.size();
    out.insert(out.end(), type, type + 4);
    if (n > 0) {
        out.insert(out.end(), data, data + n);
    }
    const auto crc = crc32(0, out.data() + start, static_cast<uInt>(n + 4));
    put32(out, static_cast<std::uint32_t>(crc));
}

}  // namespace

bool writePng(const std::filesystem::path& file, const display::Image& img,
              std::vector<std::uint8_t>& rows, std::vector<std::uint8_t>& packed,
              std::vector<std::uint8_t>& out) {
    // RGB, 8 bit, the Sub filter on every row, deflate level 1 with run-length matching: about
    // three times faster than a default PNG encoder and within 10% of its size on these frames.
    const auto w = static_cast<std::size_t>(img.width), h = static_cast<std::size_t>(img.height);
    if (w == 0 || h == 0 || img.rgba.size() < w * h * 4) {
        return false;
    }
    rows.resize(h * (1 + 3 * w));
    for (std::size_t y = 0; y < h; ++y) {
        std::uint8_t* r = rows.data() + y * (1 + 3 * w);
        const std::uint8_t* p = img.rgba.data() + y * w * 4;
        r[0] = 1;  // Sub
        std::uint8_t prev[3] = {0, 0, 0};
        for (std::size_t x = 0; x < w; ++x) {
            for (std::size_t c = 0; c < 3; ++c) {
                const std::uint8_t v = p[4 * x + c];
                r[1 + 3 * x + c] = static_cast<std::uint8_t>(v - prev[c]);
                prev[c] = v;
            }
        }
    }
    packed.resize(compressBound(static_cast<uLong>(rows.size())));
    z_stream z{};
    if (deflateInit2(&z, 1, Z_DEFLATED, 15, 8, Z_RLE) != Z_OK) {
        return false;
    }
    z.next_in = rows.data();
    z.avail_in = static_cast<uInt>(rows.size());
    z.next_out = packed.data();
    z.avail_out = static_cast<uInt>(packed.size());
    const int r = deflate(&z, Z_FINISH);
    const std::size_t n = z.total_out;
    deflateEnd(&z);
    if (r != Z_STREAM_END) {
        return false;
    }
    out.clear();
    static constexpr std::uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    for (const std::uint8_t b : kSignature) {
        out.push_back(b);
    }
    std::uint8_t ihdr[13] = {};
    for (int k = 0; k < 4; ++k) {
        ihdr[k] = static_cast<std::uint8_t>(w >> (24 - 8 * k));
        ihdr[4 + k] = static_cast<std::uint8_t>(h >> (24 - 8 * k));
    }
    ihdr[8] = 8;  // bits per channel
    ihdr[9] = 2;  // RGB
    chunk(out, "IHDR", ihdr, sizeof ihdr);
    chunk(out, "IDAT", packed.data(), n);
    chunk(out, "IEND", nullptr, 0);
    std::ofstream f(file, std::ios::binary);
    f.write(reinterpret_cast<const char*>(out.data()), static_cast<std::streamsize>(out.size()));
    f.close();  // the buffered tail is written here: a full disk shows now, not in a destructor
    return !f.fail();
}

Result<std::unique_ptr<Recorder>> Recorder::open(const std::filesystem::path& dir,
                                                 std::size_t buffers, std::function<bool()> hold,
                                                 std::size_t frameBytes) {
    std::error_code ec;
    const std::filesystem::path frames = dir / "frames";
    std::filesystem::create_directories(frames, ec);
    if (ec) {
        return fail(Errc::IoError, "cannot create " + frames.string() + ": " + ec.message());
    }
    std::unique_ptr<Recorder> r(new Recorder());
    r->frames_ = frames;
    r->hold_ = std::move(hold);
    r->pool_.resize(std::max<std::size_t>(buffers, 2));
    for (display::Image& img : r->pool_) {
        img.rgba.reserve(frameBytes);
    }
    r->queue_.resize(r->pool_.size());
    r->free_.reserve(r->pool_.size());
    for (std::size_t i = 0; i < r->pool_.size(); ++i) {
        r->free_.push_back(i);
    }
    r->thread_ = std::thread([p = r.get()] { p->run(); });
    pthread_setname_np(r->thread_.native_handle(), "recorder");
    return r;
}

Recorder::~Recorder() {
    flush();
    {
        const std::lock_guard lock(mutex_);
        stop_ = true;
    }
    changed_.notify_all();
    thread_.join();
}

display::Image& Recorder::acquire() {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [this] { return !free_.empty(); });
    acquired_ = free_.back();
    free_.pop_back();
    return pool_[acquired_];
}

void Recorder::submit(std::uint64_t number) {
    {
        const std::lock_guard lock(mutex_);
        if (acquired_ == SIZE_MAX) {
            return;
        }
        queue_[(queueHead_ + queued_) % queue_.size()] = {acquired_, number};
        ++queued_;
        acquired_ = SIZE_MAX;
    }
    changed_.notify_all();
}

void Recorder::flush() {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [this] {
        return queued_ == 0 && free_.size() + (acquired_ != SIZE_MAX ? 1 : 0) == pool_.size();
    });
}

std::uint64_t Recorder::written() const {
    const std::lock_guard lock(mutex_);
    return written_;
}

std::uint64_t Recorder::failures() const {
    const std::lock_guard lock(mutex_);
    return failures_;
}

void Recorder::run() {
    // Encoding is the simulation's own cost, not the kiosk's: it yields to the kiosk's threads.
    setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 5);
    std::vector<std::uint8_t> rows, packed, file;
    while (true) {
        std::pair<std::size_t, std::uint64_t> job;
        {
            std::unique_lock lock(mutex_);
            changed_.wait(lock, [this] { return stop_ || queued_ > 0; });
            while (hold_ && !stop_ && queued_ < queue_.size() && hold_()) {
                changed_.wait_for(lock, std::chrono::milliseconds(5));
            }
            if (queued_ == 0) {
                return;
            }
            job = queue_[queueHead_];
            queueHead_ = (queueHead_ + 1) % queue_.size();
            --queued_;
        }
        const display::Image& img = pool_[job.first];
        char name[32];
        std::snprintf(name, sizeof name, "%05llu.png", static_cast<unsigned long long>(job.second));
        bool ok = false;
        try {  // out of memory for a frame loses that frame, not the kiosk
            ok = job.second > 0 && writePng(frames_ / name, img, rows, packed, file);
        } catch (const std::exception& e) {
            log::warning("recorder", std::string("frame ") + name + ": " + e.what());
        }
        {
            const std::lock_guard lock(mutex_);
            if (ok) {
                ++written_;
            } else {
                ++failures_;
            }
            free_.push_back(job.first);
        }
        if (!ok) {
            log::warning("recorder", "could not write frame " + std::to_string(job.second));
        }
        changed_.notify_all();
    }
}

}  // namespace puppet::firmware
