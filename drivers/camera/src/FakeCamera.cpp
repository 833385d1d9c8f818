#include <algorithm>
#include <cctype>
#include <filesystem>
#include <span>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/base/Log.hpp>
#include <puppet/drivers/FakeCamera.hpp>
#include <puppet/drivers/FrameDecode.hpp>

namespace puppet::drivers {

namespace {

std::vector<cv::Mat> loadImages(const std::string& source) {
    namespace fs = std::filesystem;
    std::vector<fs::path> files;
    std::error_code ec;
    if (fs::is_directory(source, ec)) {
        for (const auto& e : fs::directory_iterator(source, ec)) {
            std::string ext = e.path().extension().string();
            std::transform(ext.begin(), ext.end(), ext.begin(),
                           [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
            if (e.is_regular_file() &&
                (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp")) {
                files.push_back(e.path());
            }
        }
        std::sort(files.begin(), files.end());
    } else {
        files.emplace_back(source);
    }
    std::vector<cv::Mat> images;
    for (const auto& f : files) {
        cv::Mat img = cv::imread(f.string(), cv::IMREAD_COLOR);
        if (img.empty()) {
            log::warning("camera", "fake camera: cannot read " + f.string());
            continue;
        }
        images.push_back(std::move(img));
    }
    if (images.empty()) {
        throw std::runtime_error("the fake camera found no readable image at '" + source + "'");
    }
    return images;
}

}  // namespace

FakeCamera::FakeCamera(EventLoop& loop, const FakeCameraConfig& config)
    : FakeCamera(loop, loadImages(config.source), config) {}

FakeCamera::FakeCamera(EventLoop& loop, std::vector<cv::Mat> images, const FakeCameraConfig& config)
    : loop_(loop),
      config_(config),
      source_(config.source.empty() ? "memory" : config.source),
      images_(std::move(images)),
      frameTimer_(loop, [this] { tick(); }),
      watchdog_(loop, [this] { onWatchdog(); }),
      stillTimer_(loop, [this] {
          if (pendingStill_) {
              auto done = std::move(pendingStill_);
              pendingStill_ = nullptr;
              done(fail(Errc::DeviceError, "no still frame from the fake camera in time"));
          }
      }) {
    if (images_.empty()) {
        throw std::runtime_error("the fake camera needs at least one image");
    }
    for (const auto& img : images_) {
        if (img.empty() || img.type() != CV_8UC3) {
            throw std::runtime_error("the fake camera's images must be 8-bit BGR");
        }
    }
    if (!(config_.fps > 0 && config_.fps <= 240) || config_.preview.width <= 0 ||
        config_.preview.height <= 0) {
        throw std::runtime_error(
            "the fake camera needs a frame rate in (0, 240] and a preview size");
    }
    jpegs_.resize(images_.size());
}

FakeCamera::~FakeCamera() = default;

Duration FakeCameraConfig::frameInterval() const {
    return std::chrono::duration_cast<Duration>(std::chrono::duration<double>(1.0 / fps));
}

std::string FakeCamera::description() const {
    return "fake camera (" + std::to_string(images_.size()) + " images from " + source_ + ")" +
           (connected_ ? "" : " [disconnected]");
}

Size FakeCamera::previewSize() const {
    const cv::Mat& img = images_[index_];
    const double s = std::min(static_cast<double>(config_.preview.width) / img.cols,
                              static_cast<double>(config_.preview.height) / img.rows);
    // Even sizes, like camera modes.
    return Size{std::max(2, static_cast<int>(img.cols * s) / 2 * 2),
                std::max(2, static_cast<int>(img.rows * s) / 2 * 2)};
}

const std::vector<std::uint8_t>& FakeCamera::previewJpeg(std::size_t index) {
    if (jpegs_[index].empty()) {
        const Size size = previewSize();
        cv::Mat small;
        cv::resize(images_[index], small, cv::Size(size.width, size.height), 0, 0, cv::INTER_AREA);
        cv::imencode(".jpg", small, jpegs_[index], {cv::IMWRITE_JPEG_QUALITY, 85});
    }
    return jpegs_[index];
}

void FakeCamera::select(std::size_t index) {
    if (index < images_.size()) {
        index_ = index;
        blankJpeg_.clear();
    }
}

Status FakeCamera::startPreview() {
    wantPreview_ = true;
    if (!connected_) {
        return fail(Errc::DeviceError,
                    "the fake camera is disconnected; the preview starts when it is back");
    }
    if (!frameTimer_.active()) {
        frameTimer_.start(config_.frameInterval());
    }
    watchdog_.start(config_.frameTimeout);
    return {};
}

void FakeCamera::stopPreview() {
    wantPreview_ = false;
    if (!pendingStill_) {
        frameTimer_.stop();
    }
    watchdog_.stop();
}

Status FakeCamera::captureStill(StillHandler done) {
    if (pendingStill_) {
        return fail(Errc::InvalidArgument, "a still is already being taken");
    }
    if (!connected_) {
        return fail(Errc::DeviceError, "the fake camera is disconnected");
    }
    pendingStill_ = std::move(done);
    stillTimer_.start(config_.stillTimeout);
    if (!frameTimer_.active()) {
        frameTimer_.start(config_.frameInterval());
    }
    return {};
}

void FakeCamera::takeStill() {
    std::vector<std::uint8_t> jpeg;
    cv::imencode(".jpg", images_[index_], jpeg, {cv::IMWRITE_JPEG_QUALITY, 95});
    Frame still;
    auto decoded = decodeFrame(PixelFormat::Mjpeg, jpeg, images_[index_].cols, images_[index_].rows,
                               0, still.bgr);
    still.time = loop_.now();
    still.sequence = sequence_++;
    stillTimer_.stop();
    auto done = std::move(pendingStill_);
    pendingStill_ = nullptr;
    select((index_ + 1) % images_.size());
    if (!decoded) {
        done(tl::unexpected(decoded.error()));
    } else {
        done(std::move(still));
    }
}

void FakeCamera::tick() {
    if (!connected_) {
        return;
    }
    if (wantPreview_ || pendingStill_) {
        frameTimer_.start(config_.frameInterval());
    }
    if (stalled_) {
        return;
    }
    if (pendingStill_) {
        takeStill();
        return;
    }
    if (!wantPreview_) {
        return;
    }
    const Size size = previewSize();
    std::span<const std::uint8_t> bytes = previewJpeg(index_);
    switch (fault_) {
        case Fault::Corrupt:
            scratch_.assign(bytes.begin(), bytes.end());
            std::fill_n(scratch_.begin() + 2, std::min<std::size_t>(scratch_.size() - 4, 600),
                        0x5a);
            bytes = scratch_;
            break;
        case Fault::Truncate:
            bytes = bytes.first(bytes.size() * 2 / 3);
            break;
        case Fault::Blank:
            if (blankJpeg_.empty()) {
                cv::imencode(".jpg", cv::Mat(size.height, size.width, CV_8UC3, cv::Scalar::all(0)),
                             blankJpeg_);
            }
            bytes = blankJpeg_;
            break;
        case Fault::None:
            break;
    }
    fault_ = Fault::None;
    const Instant now = loop_.now();
    const std::uint64_t seq = sequence_++;
    if (auto s = decodeFrame(PixelFormat::Mjpeg, bytes, size.width, size.height, 0, bgr_); !s) {
        ++stats_.dropped;
        reportDropped("camera frame " + std::to_string(seq) + " skipped: " + s.error().message,
                      now);
        return;
    }
    ++stats_.frames;
    decodedFrame();
    watchdog_.start(config_.frameTimeout);
    emitFrame(Frame{bgr_, now, seq});
}

void FakeCamera::onWatchdog() {
    if (!connected_ || !wantPreview_) {
        return;
    }
    ++stats_.timeouts;
    report(DeviceEventKind::Timeout,
           "no frame from the fake camera for " +
               std::to_string(static_cast<long long>(toMilliseconds(config_.frameTimeout))) + " ms",
           loop_.now());
    watchdog_.start(config_.frameTimeout);
}

void FakeCamera::disconnect() {
    if (!connected_) {
        return;
    }
    connected_ = false;
    frameTimer_.stop();
    watchdog_.stop();
    stillTimer_.stop();
    report(DeviceEventKind::Disconnected, "the fake camera was unplugged; the kiosk keeps running",
           loop_.now());
    if (pendingStill_) {
        auto done = std::move(pendingStill_);
        pendingStill_ = nullptr;
        done(fail(Errc::DeviceError, "the camera went away (unplugged)"));
    }
}

void FakeCamera::reconnect() {
    if (connected_) {
        return;
    }
    connected_ = true;
    report(DeviceEventKind::Reconnected, "the fake camera is back", loop_.now());
    if (wantPreview_) {
        (void)startPreview();
    }
}

}  // namespace puppet::drivers
