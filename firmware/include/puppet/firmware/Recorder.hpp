#pragma once

// The simulated board's frame recorder: DIR/frames/%05d.png, written by a low-priority thread
// from a fixed pool of frame buffers (the frame loop copies into a free buffer and goes on; it
// waits only when every buffer is still being encoded). Frame numbers are the kiosk's frame
// numbers, so `--every N` leaves gaps of N.

#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <puppet/base/Result.hpp>
#include <puppet/display/Display.hpp>

namespace puppet::firmware {

// An RGB PNG of `image` (its alpha dropped), fast; the vectors are reusable scratch.
bool writePng(const std::filesystem::path& file, const display::Image& image,
              std::vector<std::uint8_t>& rows, std::vector<std::uint8_t>& packed,
              std::vector<std::uint8_t>& out);

class Recorder {
public:
    // Creates DIR (and DIR/frames). `buffers`: frames that may wait for encoding, each with
    // room for `frameBytes` (the display's RGBA size: reading a frame into a buffer then never
    // allocates). While `hold` (optional, called from the encoding thread) says so, encoding
    // waits unless every buffer is taken: the kiosk's real work (understanding a photo) goes
    // first.
    static Result<std::unique_ptr<Recorder>> open(const std::filesystem::path& dir,
                                                  std::size_t buffers = 12,
                                                  std::function<bool()> hold = {},
                                                  std::size_t frameBytes = 0);
    ~Recorder();  // writes what is queued, then joins
    Recorder(const Recorder&) = delete;
    Recorder& operator=(const Recorder&) = delete;

    // A buffer to read the next frame into (its capacity is reused); blocks while none is free.
    display::Image& acquire();
    // Queues the buffer from acquire() as frame `number`.
    void submit(std::uint64_t number);
    void flush();  // waits until everything queued is on disk

    std::uint64_t written() const;
    std::uint64_t failures() const;
    const std::filesystem::path& framesDir() const { return frames_; }

private:
    Recorder() = default;
    void run();

    std::filesystem::path frames_;
    std::vector<display::Image> pool_;
    std::vector<std::size_t> free_;
    // Queued frames: a ring of (buffer, frame number), as long as the pool (never grows).
    std::vector<std::pair<std::size_t, std::uint64_t>> queue_;
    std::size_t queueHead_ = 0, queued_ = 0;
    std::size_t acquired_ = SIZE_MAX;
    mutable std::mutex mutex_;
    std::condition_variable changed_;
    bool stop_ = false;
    std::uint64_t written_ = 0, failures_ = 0;
    std::function<bool()> hold_;
    std::thread thread_;
};

}  // namespace puppet::firmware
