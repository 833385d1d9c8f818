#pragma once

// The fake camera: shows real images (a file, or a folder in name order) as a preview stream
// on the loop's clock, and takes stills at the images' full resolution. Every frame goes through
// an MJPEG encode and the real decoder, so the faults below exercise the code a USB camera
// exercises: a corrupt or truncated MJPEG frame (Dropped), a blank frame (decodes fine, all
// black), a stall (Timeout), a disconnect and a reconnect. After each still the next image is
// shown (the next drawing laid on the table).

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include <puppet/drivers/Camera.hpp>

namespace puppet::drivers {

class FakeCamera final : public Camera {
public:
    // Reads config.source; throws std::runtime_error if it holds no readable image.
    FakeCamera(EventLoop& loop, const FakeCameraConfig& config);
    // From images in memory (BGR).
    FakeCamera(EventLoop& loop, std::vector<cv::Mat> images, const FakeCameraConfig& config);
    ~FakeCamera() override;

    std::string_view backendName() const override { return "fake"; }
    std::string description() const override;
    bool connected() const override { return connected_; }
    Status startPreview() override;
    void stopPreview() override;
    bool previewWanted() const override { return wantPreview_; }
    Status captureStill(StillHandler done) override;

    // Faults on demand.
    void corruptNextFrame() { fault_ = Fault::Corrupt; }
    void truncateNextFrame() { fault_ = Fault::Truncate; }
    void blankNextFrame() { fault_ = Fault::Blank; }
    void stall() { stalled_ = true; }  // frames stop (the watchdog reports Timeout)
    void resume() { stalled_ = false; }
    void disconnect();
    void reconnect();

    std::size_t imageCount() const { return images_.size(); }
    std::size_t currentImage() const { return index_; }
    void select(std::size_t index);
    Size previewSize() const;
    struct Stats {
        std::uint64_t frames = 0;
        std::uint64_t dropped = 0;
        std::uint64_t timeouts = 0;
    };
    const Stats& stats() const { return stats_; }

private:
    enum class Fault { None, Corrupt, Truncate, Blank };
    void tick();
    void onWatchdog();
    void takeStill();
    const std::vector<std::uint8_t>& previewJpeg(std::size_t index);

    EventLoop& loop_;
    FakeCameraConfig config_;
    std::string source_;
    std::vector<cv::Mat> images_;
    std::vector<std::vector<std::uint8_t>> jpegs_;  // preview-size MJPEG per image, lazily
    std::vector<std::uint8_t> blankJpeg_;
    std::vector<std::uint8_t> scratch_;
    cv::Mat bgr_;
    std::size_t index_ = 0;
    bool connected_ = true;
    bool wantPreview_ = false;
    bool stalled_ = false;
    Fault fault_ = Fault::None;
    StillHandler pendingStill_;
    std::uint64_t sequence_ = 0;
    Timer frameTimer_;
    Timer watchdog_;
    Timer stillTimer_;
    Stats stats_;
};

}  // namespace puppet::drivers
