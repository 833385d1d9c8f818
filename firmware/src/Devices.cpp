#include <cstdlib>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/base/BinaryIO.hpp>
#include <puppet/base/ImageHeader.hpp>
#include <puppet/base/Log.hpp>
#include <puppet/display/Backends.hpp>
#include <puppet/display/Factory.hpp>
#include <puppet/display/Rotation.hpp>
#include <puppet/drivers/MemoryFileSystem.hpp>
#include <puppet/firmware/Devices.hpp>
#include <puppet/image/Read.hpp>

namespace puppet::firmware {

// --- the simulated camera ------------------------------------------------------------------

namespace {

// A table seen from above: a plain grey-brown surface, slightly mottled, no paper on it.
cv::Mat emptyTable(int w, int h) {
    cv::Mat3b m(h, w, cv::Vec3b(62, 82, 104));
    cv::Mat noise(h / 8 + 1, w / 8 + 1, CV_8UC3);
    cv::randu(noise, cv::Scalar::all(0), cv::Scalar::all(12));
    cv::Mat big;
    cv::resize(noise, big, m.size(), 0, 0, cv::INTER_CUBIC);
    cv::add(m, big, m);
    return m;
}

// An empty sheet of paper filling most of the view, lit a little unevenly.
cv::Mat blankSheet(int w, int h) {
    cv::Mat m = emptyTable(w, h);
    const cv::Point pts[4] = {
        {w / 14, h / 12}, {w * 13 / 14, h / 14}, {w * 15 / 16, h * 11 / 12}, {w / 16, h * 12 / 13}};
    cv::Mat1b sheet(h, w, std::uint8_t{0});
    cv::fillConvexPoly(sheet, pts, 4, cv::Scalar(255), cv::LINE_AA);
    cv::Mat3b& b = reinterpret_cast<cv::Mat3b&>(m);
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            const double k = sheet(y, x) / 255.0;
            if (k > 0) {
                const double light = 0.92 + 0.08 * (1.0 - static_cast<double>(x + y) / (w + h));
                const cv::Vec3d paper(236 * light, 242 * light, 246 * light);
                const cv::Vec3b t = b(y, x);
                for (int c = 0; c < 3; ++c) {
                    b(y, x)[c] = static_cast<std::uint8_t>(paper[c] * k + t[c] * (1 - k));
                }
            }
        }
    }
    return m;
}

}  // namespace

namespace {

std::vector<std::uint8_t> encodeJpeg(const cv::Mat& bgr) {
    std::vector<std::uint8_t> out;
    cv::imencode(".jpg", bgr, out, {cv::IMWRITE_JPEG_QUALITY, 92});
    return out;
}

// A copy for the preview stream: about twice the preview size.
cv::Mat previewCopy(const cv::Mat& bgr, int side) {
    const double s = std::min(1.0, 2.0 * side / std::max(bgr.cols, bgr.rows));
    cv::Mat out;
    cv::resize(bgr, out, {}, s, s, cv::INTER_AREA);
    return out;
}

}  // namespace

ScriptCamera::ScriptCamera(drivers::EventLoop& loop, drivers::FakeCameraConfig config,
                           int stillSide)
    : loop_(loop), config_(std::move(config)), stillSide_(std::max(256, stillSide)) {
    cv::Mat table = emptyTable(1280, 960);
    auto jpeg = encodeJpeg(table);
    lay(previewCopy(table, config_.preview.width), std::move(jpeg), table.size(), "empty table");
}

ScriptCamera::~ScriptCamera() {
    *alive_ = false;
    if (decoder_.joinable()) {
        decoder_.join();
    }
}

std::string ScriptCamera::description() const {
    return "simulated camera showing " + showing_ + (plugged_ ? "" : " [unplugged]");
}

void ScriptCamera::lay(cv::Mat preview, std::vector<std::uint8_t> jpeg, cv::Size size,
                       std::string what) {
    std::vector<cv::Mat> images{std::move(preview)};
    auto next = std::make_unique<drivers::FakeCamera>(loop_, std::move(images), config_);
    next->setFrameHandler([this](const drivers::Frame& f) { emitFrame(f); });
    next->setStatusHandler([this](const drivers::DeviceEvent& e) {
        // The wrapper reports plug and unplug itself; pass on everything else.
        if (e.kind != drivers::DeviceEventKind::Disconnected &&
            e.kind != drivers::DeviceEventKind::Reconnected) {
            report(e.kind, e.message, e.time);
        }
    });
    if (!plugged_) {
        next->disconnect();
    }
    fake_ = std::move(next);
    jpeg_ = std::make_shared<const std::vector<std::uint8_t>>(std::move(jpeg));
    sceneSize_ = size;
    showing_ = std::move(what);
    if (wantPreview_ && plugged_) {
        (void)fake_->startPreview();
    }
}

Status ScriptCamera::show(const std::string& path) {
    auto read = bin::readFile(path, image::kMaxInputFileBytes);
    auto img =
        read ? image::decodeImage(*read, path) : Result<cv::Mat3b>(tl::unexpected(read.error()));
    if (!img) {
        log::error("camera", "camera show " + path + ": " + img.error().message);
        return tl::unexpected(img.error());
    }
    std::vector<std::uint8_t> bytes = std::move(*read);
    // The camera delivers JPEG: a photo stored as JPEG is its own still, anything else (PNG) is
    // encoded once, as the camera would.
    if (sniffImageFormat(bytes) != ImageFormat::Jpeg) {
        bytes = encodeJpeg(*img);
    }
    lay(previewCopy(*img, config_.preview.width), std::move(bytes), img->size(), path);
    return {};
}

void ScriptCamera::blank() {
    cv::Mat sheet = blankSheet(1600, 1200);
    auto jpeg = encodeJpeg(sheet);
    lay(previewCopy(sheet, config_.preview.width), std::move(jpeg), sheet.size(), "a blank sheet");
}

void ScriptCamera::unplug() {
    if (!plugged_) {
        return;
    }
    plugged_ = false;
    fake_->disconnect();
    report(drivers::DeviceEventKind::Disconnected, "the camera was unplugged", loop_.now());
}

void ScriptCamera::plug() {
    if (plugged_) {
        return;
    }
    plugged_ = true;
    fake_->reconnect();
    report(drivers::DeviceEventKind::Reconnected, "the camera is back", loop_.now());
}

Status ScriptCamera::startPreview() {
    wantPreview_ = true;
    if (!plugged_) {
        return fail(Errc::DeviceError,
                    "the camera is unplugged; the preview starts when it is back");
    }
    return fake_->startPreview();
}

void ScriptCamera::stopPreview() {
    wantPreview_ = false;
    fake_->stopPreview();
}

Status ScriptCamera::captureStill(drivers::StillHandler done) {
    if (!plugged_) {
        return fail(Errc::DeviceError, "the camera is unplugged");
    }
    if (stillPending_) {
        return fail(Errc::DeviceError, "a still is already being taken");
    }
    if (decoder_.joinable()) {
        decoder_.join();
    }
    stillPending_ = true;
    decoding_->store(true);
    // libjpeg scales by 1/2, 1/4, 1/8 while decoding: the smallest that keeps stillSide px.
    const int longSide = std::max(sceneSize_.width, sceneSize_.height);
    int flag = cv::IMREAD_COLOR;
    for (const auto& [div, f] :
         {std::pair{8, cv::IMREAD_REDUCED_COLOR_8}, std::pair{4, cv::IMREAD_REDUCED_COLOR_4},
          std::pair{2, cv::IMREAD_REDUCED_COLOR_2}}) {
        if (longSide / div >= stillSide_) {
            flag = f;
            break;
        }
    }
    const std::uint64_t seq = ++stills_;
    decoder_ =
        std::thread([this, jpeg = jpeg_, flag, seq, done = std::move(done),
                     alive = std::weak_ptr<bool>(alive_), busy = decoding_, l = &loop_]() mutable {
            cv::Mat bgr;
            try {  // an exception would end the kiosk from this thread
                bgr = cv::imdecode(*jpeg, flag);
            } catch (const std::exception&) {
                bgr.release();
            }
            // post() allocates its task; should even that fail, the flag is cleared here and
            // the kiosk's own still timeout answers the child.
            try {
                l->post([this, bgr, seq, done = std::move(done), alive, busy]() mutable {
                    busy->store(false);
                    auto a = alive.lock();
                    if (!a || !*a) {
                        return;
                    }
                    stillPending_ = false;
                    if (!plugged_) {
                        done(fail(Errc::DeviceError, "the camera went away (unplugged)"));
                    } else if (bgr.empty()) {
                        done(fail(Errc::Corrupt, "the still did not decode"));
                    } else {
                        done(drivers::Frame{bgr, loop_.now(), seq});
                    }
                });
            } catch (const std::exception&) {
                busy->store(false);
            }
        });
    return {};
}

// --- the simulated buttons ------------------------------------------------------------------

namespace {
std::vector<std::string> namesOf(const std::vector<drivers::ButtonLine>& lines) {
    std::vector<std::string> out;
    for (const auto& l : lines) {
        out.push_back(l.name);
    }
    return out;
}
}  // namespace

SimButtons::SimButtons(drivers::EventLoop& loop, const std::vector<drivers::ButtonLine>& lines,
                       drivers::ButtonTiming timing, std::vector<Step> steps)
    : loop_(loop),
      debouncer_(loop, namesOf(lines), timing),
      steps_(std::move(steps)),
      start_(loop.now()),
      timer_(loop, [this] { fire(); }) {
    debouncer_.setHandler([this](const drivers::ButtonEvent& e) { emit(e); });
    if (!steps_.empty()) {
        timer_.startAt(start_ + steps_.front().at);
    }
}

void SimButtons::fire() {
    if (next_ >= steps_.size()) {
        return;
    }
    const Step& s = steps_[next_++];
    debouncer_.onLevel(s.button, s.pressed, start_ + s.at);
    if (next_ < steps_.size()) {
        timer_.startAt(start_ + steps_[next_].at);
    }
}

// --- the power switch ------------------------------------------------------------------------

void PowerSwitchFileSystem::enter() {
    ++calls_;
    if (remaining_) {
        if (*remaining_ == 0) {
            // The lights go out between two system calls.
            std::_Exit(kExitCode);
        }
        --*remaining_;
    }
}

drivers::SysResult<int> PowerSwitchFileSystem::openForWrite(const std::string& p) {
    enter();
    return inner_->openForWrite(p);
}
drivers::SysResult<std::size_t> PowerSwitchFileSystem::write(int fd,
                                                             std::span<const std::uint8_t> b) {
    enter();
    return inner_->write(fd, b);
}
drivers::SysStatus PowerSwitchFileSystem::fsync(int fd) {
    enter();
    return inner_->fsync(fd);
}
drivers::SysStatus PowerSwitchFileSystem::close(int fd) {
    enter();
    return inner_->close(fd);
}
drivers::SysStatus PowerSwitchFileSystem::rename(const std::string& a, const std::string& b) {
    enter();
    return inner_->rename(a, b);
}
drivers::SysStatus PowerSwitchFileSystem::unlink(const std::string& p) {
    enter();
    return inner_->unlink(p);
}
drivers::SysStatus PowerSwitchFileSystem::makeDirectory(const std::string& p) {
    enter();
    return inner_->makeDirectory(p);
}
drivers::SysStatus PowerSwitchFileSystem::fsyncDirectory(const std::string& p) {
    enter();
    return inner_->fsyncDirectory(p);
}
drivers::SysResult<std::vector<std::uint8_t>> PowerSwitchFileSystem::readFile(const std::string& p,
                                                                              std::uint64_t m) {
    enter();
    return inner_->readFile(p, m);
}
drivers::SysResult<std::vector<drivers::DirEntry>> PowerSwitchFileSystem::listDirectory(
    const std::string& p) {
    enter();
    return inner_->listDirectory(p);
}

// --- composition -------------------------------------------------------------------------------

std::vector<drivers::ButtonLine> buttonLines(const BoardConfig& board) {
    std::vector<drivers::ButtonLine> out;
    for (const ButtonSettings& b : board.buttons.buttons) {
        out.push_back({b.name, b.line, b.activeLow});
    }
    return out;
}

drivers::CameraConfig cameraConfig(const BoardConfig& board) {
    drivers::CameraConfig cc;
    cc.backend = board.camera.backends.empty() ? "auto" : board.camera.backends.front();
    cc.v4l2.device = board.camera.device;
    cc.v4l2.preview = {board.camera.previewWidth, board.camera.previewHeight};
    cc.v4l2.previewFps = board.camera.previewFps;
    cc.v4l2.maxStill = {board.camera.stillWidth, board.camera.stillHeight};
    cc.libcamera.cameraId = cc.backend == "libcamera" ? board.camera.device : std::string();
    cc.libcamera.preview = {board.camera.previewWidth, board.camera.previewHeight};
    cc.libcamera.still = {board.camera.stillWidth, board.camera.stillHeight};
    cc.fake.source = board.camera.device;
    return cc;
}

namespace {

bool wants(const std::vector<std::string>& list, std::string_view name) {
    for (const auto& n : list) {
        if (n == name) {
            return true;
        }
    }
    return false;
}

void openDisplayFor(Devices& d, const BoardConfig& board) {
    display::DisplayConfig dc;
    dc.backend = "auto";
    dc.size = {board.display.width, board.display.height};
    auto rot = display::parseRotation(board.display.rotation);
    dc.rotation = rot ? *rot : display::Rotation::R0;
    dc.samples = board.display.samples;
    dc.refreshHz = board.display.refreshHz;
    dc.paced = false;  // the kiosk's frame timer paces the null display
    dc.kmsDevice = board.display.kmsDevice;
    dc.kmsConnector = board.display.kmsConnector;
    dc.kmsMode = board.display.kmsMode;
    // The board's order, from the backends this build has (display::builtinBackends: KMS and
    // headless EGL when their libraries were found); a named one that is not built says so.
    const std::vector<display::Backend> builtin = display::builtinBackends();
    std::vector<display::Backend> backends;
    auto add = [&](const std::string& name) {
        for (const display::Backend& b : builtin) {
            if (b.name == name) {
                backends.push_back(b);
                return;
            }
        }
        if (name != "null") {
            backends.push_back(
                {name,
                 [name](
                     const display::DisplayConfig&) -> Result<std::unique_ptr<display::Display>> {
                     return fail(Errc::Unsupported,
                                 "the " + name + " display is not built into this firmware");
                 }});
        }
    };
    for (const std::string& b : board.display.backends) {
        add(b);
    }
    if (!wants(board.display.backends, "headless")) {
        add("headless");  // before null: a picture in memory beats none
    }
    std::vector<display::OpenAttempt> attempts;
    d.display = display::openDisplay(dc, backends, &attempts);
    for (const auto& a : attempts) {
        if (!a.error.empty()) {
            d.problems.push_back("display " + a.backend + ": " + a.error);
        }
        d.displayAttempts.push_back(a.backend + (a.error.empty() ? "" : " (" + a.error + ")"));
    }
}

}  // namespace

Devices openDevices(drivers::EventLoop& loop, const BoardConfig& board, const Script* script) {
    Devices d;
    openDisplayDevice(d, board);
    openOtherDevices(loop, d, board, script);
    return d;
}

void openDisplayDevice(Devices& d, const BoardConfig& board) {
    openDisplayFor(d, board);
}

Result<display::Frame> ScriptDisplay::beginFrame() {
    if (failing_) {
        return fail(Errc::DeviceError, "the display does not take frames (scripted fault)");
    }
    return inner_->beginFrame();
}

void openOtherDevices(drivers::EventLoop& loop, Devices& d, const BoardConfig& board,
                      const Script* script) {
    // A script can make the display fail (its "display fail|ok" lines).
    if (script != nullptr && d.display) {
        auto sd = std::make_unique<ScriptDisplay>(std::move(d.display));
        d.scriptDisplay = sd.get();
        d.display = std::move(sd);
    }
    // Buttons.
    const drivers::ButtonTiming timing{std::chrono::milliseconds(board.buttons.debounceMs),
                                       std::chrono::milliseconds(board.buttons.longPressMs)};
    if (wants(board.buttons.backends, "script")) {
        const auto lines = buttonLines(board);
        std::vector<SimButtons::Step> steps;
        std::vector<std::string> unknown;
        if (script != nullptr) {
            for (const ScriptEvent& e : script->events) {
                if (e.device != ScriptDevice::Button) {
                    continue;
                }
                std::size_t i = 0;
                while (i < lines.size() && lines[i].name != e.name) {
                    ++i;
                }
                if (i == lines.size()) {
                    unknown.push_back("script line " + std::to_string(e.line) + ": no button " +
                                      e.name + " on this board");
                    continue;
                }
                steps.push_back({std::chrono::milliseconds(e.atMs), i, e.action == "press"});
            }
        }
        d.buttons = std::make_unique<SimButtons>(loop, lines, timing, std::move(steps));
        d.buttonsBackend = "script";
        for (auto& u : unknown) {
            d.problems.push_back("buttons: " + u);
        }
    } else {
        drivers::ButtonsConfig bc;
        bc.backend = board.buttons.backends.empty() ? "auto" : board.buttons.backends.front();
        bc.gpio.chip = board.buttons.chip;
        bc.gpio.bias = board.buttons.bias == "pull-up"     ? drivers::LineBias::PullUp
                       : board.buttons.bias == "pull-down" ? drivers::LineBias::PullDown
                       : board.buttons.bias == "disabled"  ? drivers::LineBias::Disabled
                                                           : drivers::LineBias::AsIs;
        bc.gpio.buttons = buttonLines(board);
        bc.gpio.timing = timing;
        auto opened = drivers::openButtons(loop, bc);
        d.buttons = std::move(opened.device);
        d.buttonsBackend = opened.backend;
        for (auto& f : opened.failures) {
            d.problems.push_back("buttons " + f);
        }
        for (const auto& p : d.buttons->problems()) {
            d.problems.push_back("buttons: " + p);
        }
    }

    // Camera.
    const int displayW = d.display->width(), displayH = d.display->height();
    if (wants(board.camera.backends, "script")) {
        drivers::FakeCameraConfig fc;
        fc.preview = {board.camera.previewWidth, board.camera.previewHeight};
        fc.fps = board.camera.previewFps;
        auto cam = std::make_unique<ScriptCamera>(loop, fc, 1600);
        d.scriptCamera = cam.get();
        d.camera = std::move(cam);
        d.cameraBackend = "script";
    } else {
        auto opened = drivers::openCamera(loop, cameraConfig(board));
        d.camera = std::move(opened.device);
        d.cameraBackend = opened.backend;
        for (auto& f : opened.failures) {
            d.problems.push_back("camera " + f);
        }
    }

    // Touchscreen.
    drivers::TouchConfig tc;
    tc.calibration.matrix = board.touch.calibration;
    tc.calibration.rotation = board.touch.rotation;
    tc.calibration.displayWidth = displayW;
    tc.calibration.displayHeight = displayH;
    if (wants(board.touch.backends, "script")) {
        d.fakeTouch = std::make_unique<drivers::FakeTouchDevice>(loop.clock());
        try {
            d.touch = std::make_unique<drivers::EvdevTouchscreen>(loop, d.fakeTouch->opener(), tc);
            d.touchBackend = "script";
        } catch (const std::exception& e) {
            d.problems.push_back(std::string("touch script: ") + e.what());
            d.touch = std::make_unique<drivers::NullTouchscreen>();
            d.touchBackend = "null";
        }
    } else {
        tc.backend = board.touch.backends.empty() ? "auto" : board.touch.backends.front();
        tc.evdev.device = board.touch.device;
        tc.evdev.nameMatch = board.touch.nameMatch;
        auto opened = drivers::openTouchscreen(loop, tc);
        d.touch = std::move(opened.device);
        d.touchBackend = opened.backend;
        for (auto& f : opened.failures) {
            d.problems.push_back("touch " + f);
        }
    }

    // Gallery: the board's folder, else memory (nothing survives a restart, and staff see why).
    drivers::GalleryConfig gc;
    gc.root = board.storage.gallery;
    gc.maxEntries = board.storage.maxEntries;
    gc.maxTotalBytes = board.storage.maxBytes;
    {
        std::error_code ec;
        const std::filesystem::path root(gc.root);
        if (root.has_parent_path()) {
            std::filesystem::create_directories(root.parent_path(), ec);
        }
        auto fs = std::make_unique<PowerSwitchFileSystem>(drivers::makePosixFileSystem());
        PowerSwitchFileSystem* sw = fs.get();
        auto g = drivers::Gallery::open(*fs, gc);
        if (g) {
            d.galleryFs = std::move(fs);
            d.powerSwitch = sw;
            d.gallery = std::move(*g);
            d.galleryBackend = "posix";
        } else {
            d.problems.push_back("gallery " + gc.root + ": " + g.error().message +
                                 " (characters are kept in memory only)");
            log::error("gallery", d.problems.back());
            auto mem = std::make_unique<drivers::MemoryFileSystem>();
            gc.root = "/gallery";
            auto m = drivers::Gallery::open(*mem, gc);
            d.galleryFs = std::move(mem);
            if (m) {
                d.gallery = std::move(*m);
            }
            d.galleryBackend = "memory";
        }
    }
    for (const auto& p : d.problems) {
        log::warning("devices", p);
    }
}

}  // namespace puppet::firmware
