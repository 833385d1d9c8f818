#pragma once

// The board's camera module through libcamera (0.0.3 on Debian 12; built when
// PUPPET_HAVE_LIBCAMERA). One configuration with a Viewfinder stream (the preview) and a
// StillCapture stream (full resolution); the still buffer rides on one request when a still is
// wanted, so the preview never stops. libcamera completes requests on its own thread: each
// completion goes into a fixed ring and an eventfd wakes the loop, which handles it there (no
// allocation per frame; a request that is no longer ours is never touched). A removed camera is
// reported (Disconnected) and set up again when libcamera sees it return. libcamera stays inside
// LibcameraCamera.cpp.

#include <memory>
#include <string>
#include <vector>

#include <puppet/drivers/Camera.hpp>

namespace puppet::drivers {

class LibcameraCamera final : public Camera {
public:
    // Throws std::runtime_error when libcamera lists no (matching) camera or it cannot be set up.
    LibcameraCamera(EventLoop& loop, const LibcameraConfig& config);
    ~LibcameraCamera() override;

    std::string_view backendName() const override { return "libcamera"; }
    std::string description() const override;
    bool connected() const override;
    Status startPreview() override;
    void stopPreview() override;
    bool previewWanted() const override;
    Status captureStill(StillHandler done) override;

    // The cameras libcamera lists here (for diagnostics and hw tests).
    static std::vector<std::string> listCameras();

    struct Impl;

private:
    std::shared_ptr<Impl> impl_;
};

}  // namespace puppet::drivers
