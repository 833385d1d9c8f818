#pragma once

// The composition root: the only code that names concrete drivers. For each device kind it
// tries the board config's backends in order, then the likely ones, then null (headless and
// null for the display), so the kiosk always starts; every failure is kept for the staff screen.
//
// The simulated board (backend "script" for camera, buttons and touch) runs on fakes driven by
// a session script (Script.hpp): a camera that shows image files (drivers' FakeCamera, whose
// frames go through MJPEG and the real decoder), the scripted buttons through the real
// debouncer, and a fake evdev device whose input_event records go through the real touch driver.

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <puppet/display/Display.hpp>
#include <puppet/drivers/Buttons.hpp>
#include <puppet/drivers/Camera.hpp>
#include <puppet/drivers/EventLoop.hpp>
#include <puppet/drivers/FakeCamera.hpp>
#include <puppet/drivers/FakeTouchDevice.hpp>
#include <puppet/drivers/FileSystem.hpp>
#include <puppet/drivers/Gallery.hpp>
#include <puppet/drivers/Touch.hpp>
#include <puppet/firmware/BoardConfig.hpp>
#include <puppet/firmware/Script.hpp>

namespace puppet::firmware {

using Duration = drivers::Duration;

// The simulated camera: what the script puts under it. Each "camera show" lays a new photo on
// the table; before any, it sees an empty table. The preview stream is drivers' FakeCamera over
// a reduced copy (its frames go through MJPEG and the real decoder). A still is the photo's own
// JPEG file decoded on the camera's thread, as a USB document camera's MJPEG still is, with
// libjpeg's DCT scaling down to the smallest size whose longer side is still at least
// `stillSide` px (a 4032 x 3024 photo decodes at 2016 x 1512 for 2048); the scene's size as
// shown and the decoded size are both in the still's description.
class ScriptCamera final : public drivers::Camera {
public:
    ScriptCamera(drivers::EventLoop& loop, drivers::FakeCameraConfig config, int stillSide);
    ~ScriptCamera() override;

    std::string_view backendName() const override { return "script"; }
    std::string description() const override;
    bool connected() const override { return plugged_; }
    Status startPreview() override;
    void stopPreview() override;
    bool previewWanted() const override { return wantPreview_; }
    Status captureStill(drivers::StillHandler done) override;

    Status show(const std::string& path);
    void blank();  // an empty sheet of paper
    void unplug();
    void plug();
    const std::string& showing() const { return showing_; }
    cv::Size sceneSize() const { return sceneSize_; }  // of the photo as laid, px
    // A still is being decoded (real work: the simulated clock must not skip it).
    bool busy() const { return decoding_->load(); }

private:
    void lay(cv::Mat preview, std::vector<std::uint8_t> jpeg, cv::Size size, std::string what);

    drivers::EventLoop& loop_;
    drivers::FakeCameraConfig config_;
    int stillSide_;
    std::unique_ptr<drivers::FakeCamera> fake_;
    std::shared_ptr<const std::vector<std::uint8_t>> jpeg_;  // the scene as the camera encodes it
    cv::Size sceneSize_;
    std::string showing_ = "empty table";
    bool plugged_ = true;
    bool wantPreview_ = false;
    bool stillPending_ = false;
    std::uint64_t stills_ = 0;
    std::shared_ptr<std::atomic<bool>> decoding_ = std::make_shared<std::atomic<bool>>(false);
    std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);
    std::thread decoder_;
};

// The simulated buttons: the session's button lines replayed through drivers' real debouncer,
// one edge per loop round (the next edge's timer is armed after this one is applied), so that
// when the loop is late the debouncer's settle timer of a press still runs before the release:
// a short press is never lost to a slow frame.
class SimButtons final : public drivers::Buttons {
public:
    struct Step {
        Duration at{};  // since the session started
        std::size_t button = 0;
        bool pressed = false;
    };
    SimButtons(drivers::EventLoop& loop, const std::vector<drivers::ButtonLine>& lines,
               drivers::ButtonTiming timing, std::vector<Step> steps);
    std::string_view backendName() const override { return "script"; }
    const std::vector<std::string>& names() const override { return debouncer_.names(); }
    bool pressed(std::size_t button) const override { return debouncer_.pressed(button); }

private:
    void fire();
    drivers::EventLoop& loop_;
    drivers::ButtonDebouncer debouncer_;
    std::vector<Step> steps_;
    std::size_t next_ = 0;
    drivers::Instant start_;
    drivers::Timer timer_;
};

// The gallery's file system with a power switch: after cutAfter(n), the n+1-th call ends the
// process at once (std::_Exit, no destructors, no flush: like pulling the plug between two
// system calls).
class PowerSwitchFileSystem final : public drivers::FileSystem {
public:
    explicit PowerSwitchFileSystem(std::unique_ptr<drivers::FileSystem> inner)
        : inner_(std::move(inner)) {}
    static constexpr int kExitCode = 137;  // what a shell reports for SIGKILL

    void cutAfter(std::uint64_t calls) { remaining_ = calls; }
    std::uint64_t calls() const { return calls_; }

    drivers::SysResult<int> openForWrite(const std::string& path) override;
    drivers::SysResult<std::size_t> write(int fd, std::span<const std::uint8_t> bytes) override;
    drivers::SysStatus fsync(int fd) override;
    drivers::SysStatus close(int fd) override;
    drivers::SysStatus rename(const std::string& from, const std::string& to) override;
    drivers::SysStatus unlink(const std::string& path) override;
    drivers::SysStatus makeDirectory(const std::string& path) override;
    drivers::SysStatus fsyncDirectory(const std::string& path) override;
    drivers::SysResult<std::vector<std::uint8_t>> readFile(const std::string& path,
                                                           std::uint64_t maxBytes) override;
    drivers::SysResult<std::vector<drivers::DirEntry>> listDirectory(
        const std::string& path) override;

private:
    void enter();
    std::unique_ptr<drivers::FileSystem> inner_;
    std::optional<std::uint64_t> remaining_;
    std::uint64_t calls_ = 0;
};

// The display of a scripted session, with a fault switch: while failing, every frame fails to
// begin (as a display whose DRM master was taken or whose flips time out); all else is the
// display's own.
class ScriptDisplay final : public display::Display {
public:
    explicit ScriptDisplay(std::unique_ptr<display::Display> inner) : inner_(std::move(inner)) {}
    void setFailing(bool failing) { failing_ = failing; }

    std::string_view name() const override { return inner_->name(); }
    int width() const override { return inner_->width(); }
    int height() const override { return inner_->height(); }
    display::Rotation rotation() const override { return inner_->rotation(); }
    double refreshHz() const override { return inner_->refreshHz(); }
    Result<display::Frame> beginFrame() override;
    Status present() override { return inner_->present(); }
    int pollFd() const override { return inner_->pollFd(); }
    Status dispatch() override { return inner_->dispatch(); }
    bool canRead() const override { return inner_->canRead(); }
    Status read(display::Image& out) override { return inner_->read(out); }

private:
    std::unique_ptr<display::Display> inner_;
    bool failing_ = false;
};

// Everything the kiosk runs on.
struct Devices {
    std::unique_ptr<display::Display> display;
    std::vector<std::string> displayAttempts;
    std::unique_ptr<drivers::Camera> camera;
    std::string cameraBackend;
    std::unique_ptr<drivers::Buttons> buttons;
    std::string buttonsBackend;
    std::unique_ptr<drivers::Touchscreen> touch;
    std::string touchBackend;
    std::unique_ptr<drivers::FileSystem> galleryFs;
    PowerSwitchFileSystem* powerSwitch = nullptr;  // in galleryFs, simulated board only
    std::unique_ptr<drivers::Gallery> gallery;
    std::string galleryBackend;         // "posix" or "memory"
    std::vector<std::string> problems;  // every backend that failed, and why

    // The simulated board's fakes (null on real boards).
    ScriptCamera* scriptCamera = nullptr;
    ScriptDisplay* scriptDisplay = nullptr;  // in display, when a script drives the session
    std::unique_ptr<drivers::FakeTouchDevice> fakeTouch;
};

// Opens every device of `board`. `script`: the session that drives "script" backends (its
// button lines feed the scripted buttons). Never fails: a device that cannot open is null.
Devices openDevices(drivers::EventLoop& loop, const BoardConfig& board, const Script* script);
// The same in two steps: the display first (the kiosk warms its renderer up on it), then the
// rest (the scripted devices start their clocks when they open).
void openDisplayDevice(Devices& d, const BoardConfig& board);
void openOtherDevices(drivers::EventLoop& loop, Devices& d, const BoardConfig& board,
                      const Script* script);

// Button timing, names and lines of the board as the drivers want them.
std::vector<drivers::ButtonLine> buttonLines(const BoardConfig& board);
// The camera settings of a board that does not script its camera, as openCamera() wants them:
// V4L2 takes the largest still the camera offers within the board's `still`; libcamera the
// sensor's whole picture within it and a preview of the sensor's aspect at least the board's
// `preview` (LibcameraConfig).
drivers::CameraConfig cameraConfig(const BoardConfig& board);

}  // namespace puppet::firmware
