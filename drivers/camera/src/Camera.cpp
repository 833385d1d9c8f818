#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <string>
#include <vector>

#include <puppet/base/Log.hpp>
#include <puppet/drivers/Camera.hpp>
#include <puppet/drivers/FakeCamera.hpp>

#if PUPPET_HAVE_V4L2
#include <puppet/drivers/V4l2Camera.hpp>
#endif
#if PUPPET_HAVE_LIBCAMERA
#include <puppet/drivers/LibcameraCamera.hpp>
#endif

namespace puppet::drivers {

namespace {

int evenFloor(double v) {
    return std::max(2, static_cast<int>(std::floor(v / 2)) * 2);
}

int evenCeil(double v) {
    return std::max(2, static_cast<int>(std::ceil(v / 2 - 1e-9)) * 2);
}

bool empty(Size s) {
    return s.width <= 0 || s.height <= 0;
}

}  // namespace

Size stillSizeWithin(Size sensor, Size bound) {
    if (empty(sensor)) {
        return {};
    }
    if (empty(bound) || (sensor.width <= bound.width && sensor.height <= bound.height)) {
        return {sensor.width & ~1, sensor.height & ~1};
    }
    const double k = std::min(static_cast<double>(bound.width) / sensor.width,
                              static_cast<double>(bound.height) / sensor.height);
    return {std::min(evenFloor(sensor.width * k), bound.width & ~1),
            std::min(evenFloor(sensor.height * k), bound.height & ~1)};
}

Size previewSizeAtLeast(Size sensor, Size wanted) {
    if (empty(sensor)) {
        return {};
    }
    if (empty(wanted)) {
        return stillSizeWithin(sensor, {});
    }
    const double k = std::min(1.0, std::max(static_cast<double>(wanted.width) / sensor.width,
                                            static_cast<double>(wanted.height) / sensor.height));
    return {std::min(evenCeil(sensor.width * k), sensor.width & ~1),
            std::min(evenCeil(sensor.height * k), sensor.height & ~1)};
}

void Camera::report(DeviceEventKind kind, std::string message, Instant time) const {
    log::write(kind == DeviceEventKind::Reconnected || kind == DeviceEventKind::Connected
                   ? log::Level::Info
                   : log::Level::Warning,
               "camera", message);
    if (status_) {
        status_(DeviceEvent{kind, std::move(message), time});
    }
}

void Camera::reportDropped(std::string message, Instant time) {
    ++droppedRun_;
    if (reportedDrop_ && time - lastDropReport_ < kDroppedReportInterval) {
        ++droppedUnreported_;  // told with the next report
        return;
    }
    if (droppedUnreported_ > 0) {
        message = std::to_string(droppedUnreported_ + 1) +
                  " camera frames skipped since the last report (" + std::to_string(droppedRun_) +
                  " in a row); the latest: " + message;
    }
    droppedUnreported_ = 0;
    reportedDrop_ = true;
    lastDropReport_ = time;
    report(DeviceEventKind::Dropped, std::move(message), time);
}

void Camera::decodedFrame() {
    if (droppedRun_ > 1) {
        log::debug("camera",
                   "frames decode again after " + std::to_string(droppedRun_) + " damaged ones");
    }
    // Only the run ends: the count since the last report goes on, so a camera damaging every
    // other frame is reported once per interval too.
    droppedRun_ = 0;
}

WaitingCamera::WaitingCamera(EventLoop& loop, Opener open, std::string why, Duration interval)
    : loop_(loop),
      open_(std::move(open)),
      why_(std::move(why)),
      interval_(interval),
      timer_(loop, [this] { look(); }) {
    timer_.start(interval_);
}

std::string_view WaitingCamera::backendName() const {
    return inner_ ? inner_->backendName() : "null";
}

std::string WaitingCamera::description() const {
    if (inner_) {
        return inner_->description();
    }
    return "no camera (" + why_ + "); looking for one every " +
           std::to_string(
               std::chrono::duration_cast<std::chrono::milliseconds>(interval_).count()) +
           " ms";
}

Status WaitingCamera::startPreview() {
    wantPreview_ = true;
    return inner_ ? inner_->startPreview() : fail(Errc::NotFound, why_);
}

void WaitingCamera::stopPreview() {
    wantPreview_ = false;
    if (inner_) {
        inner_->stopPreview();
    }
}

Status WaitingCamera::captureStill(StillHandler done) {
    return inner_ ? inner_->captureStill(std::move(done)) : fail(Errc::NotFound, why_);
}

void WaitingCamera::look() {
    std::unique_ptr<Camera> found = lookFor<Camera>(open_, why_, "camera");
    if (!found) {
        timer_.start(interval_);
        return;
    }
    inner_ = std::move(found);
    inner_->setFrameHandler([this](const Frame& f) { emitFrame(f); });
    inner_->setStatusHandler([this](const DeviceEvent& e) { forward(e); });  // logged inside
    report(DeviceEventKind::Reconnected, "a camera was found: " + inner_->description(),
           loop_.now());
    if (wantPreview_) {
        if (auto s = inner_->startPreview(); !s) {
            report(DeviceEventKind::Error, "preview: " + s.error().message, loop_.now());
        }
    }
}

Opened<Camera> openCamera(EventLoop& loop, const CameraConfig& config) {
    using B = Backend<Camera, CameraConfig>;
    std::vector<B> backends;
#if PUPPET_HAVE_LIBCAMERA
    backends.push_back(B{"libcamera", true, [](EventLoop& l, const CameraConfig& c) {
                             return std::unique_ptr<Camera>(new LibcameraCamera(l, c.libcamera));
                         }});
#endif
#if PUPPET_HAVE_V4L2
    backends.push_back(B{"v4l2", true, [](EventLoop& l, const CameraConfig& c) {
                             return std::unique_ptr<Camera>(new V4l2Camera(l, c.v4l2));
                         }});
#endif
    backends.push_back(B{"fake", false, [](EventLoop& l, const CameraConfig& c) {
                             return std::unique_ptr<Camera>(new FakeCamera(l, c.fake));
                         }});
    backends.push_back(B{"null", false, [](EventLoop&, const CameraConfig&) {
                             return std::unique_ptr<Camera>(new NullCamera());
                         }});
    auto opened = openFirst<Camera, CameraConfig>(backends, config.backend, loop, config, "camera");
    if (opened.backend == "null" && !opened.failures.empty()) {
        std::string why = "no camera found";
        for (const auto& f : opened.failures) {
            why += "; " + f;
        }
        // The cameras that failed are tried again, quietly, until one works: the configured
        // one, and V4L2 (a USB camera plugged in later) after "auto" or "libcamera", cheap
        // first. libcamera only every kLibcameraRetryEvery-th look: each try starts and stops
        // a camera manager on the loop's thread and logs a line, and a camera on the CSI
        // connector needs a reboot anyway.
        std::vector<B> real;
        for (const B& b : backends) {
            const bool again = b.name == config.backend ||
                               (b.likely && b.name == "v4l2" &&
                                (config.backend == "auto" || config.backend == "libcamera"));
            if (b.name != "null" && again) {
                real.push_back(b);
            }
        }
        std::stable_partition(real.begin(), real.end(),
                              [](const B& b) { return b.name != "libcamera"; });
        if (real.empty()) {
            opened.device = std::make_unique<NullCamera>(why);
            return opened;
        }
        auto open = [&loop, config, real = std::move(real),
                     looks = std::uint64_t{0}](std::string& failure) mutable {
            std::unique_ptr<Camera> c;
            failure.clear();
            ++looks;
            for (const B& b : real) {
                if (b.name == "libcamera" && looks % kLibcameraRetryEvery != 0) {
                    continue;
                }
                try {
                    if ((c = b.make(loop, config))) {
                        return c;
                    }
                } catch (const std::exception& e) {
                    failure +=
                        (failure.empty() ? "" : "; ") + std::string(b.name) + ": " + e.what();
                }
            }
            return c;
        };
        opened.device = std::make_unique<WaitingCamera>(loop, std::move(open), why);
    }
    return opened;
}

}  // namespace puppet::drivers
