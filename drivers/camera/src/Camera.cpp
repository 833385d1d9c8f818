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

void Camera::report(DeviceEventKind kind, std::string message, Instant time) const {
    log::write(kind == DeviceEventKind::Reconnected || kind == DeviceEventKind::Connected
                   ? log::Level::Info
                   : log::Level::Warning,
               "camera", message);
    if (status_) {
        status_(DeviceEvent{kind, std::move(message), time});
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
        opened.device = std::make_unique<NullCamera>(why);
    }
    return opened;
}

}  // namespace puppet::drivers
