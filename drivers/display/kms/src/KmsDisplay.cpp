#include <string>
#include <utility>
#include <vector>

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLES2/gl2.h>

#include <puppet/base/Log.hpp>
#include <puppet/base/Text.hpp>
#include <puppet/display/KmsDisplay.hpp>
#include <puppet/display/kms/Presenter.hpp>

#include "DrmDevice.hpp"

namespace puppet::display {

namespace {

std::string eglError() {
    return "EGL error 0x" + std::to_string(eglGetError());
}

// EGL handles with RAII (destroyed in reverse order of creation by KmsDisplay's members).
struct EglDisplayHandle {
    EGLDisplay d = EGL_NO_DISPLAY;
    EglDisplayHandle() = default;
    EglDisplayHandle(const EglDisplayHandle&) = delete;
    EglDisplayHandle& operator=(const EglDisplayHandle&) = delete;
    ~EglDisplayHandle() {
        if (d != EGL_NO_DISPLAY) {
            eglMakeCurrent(d, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
            eglTerminate(d);
        }
    }
};
struct EglContextHandle {
    EGLDisplay d = EGL_NO_DISPLAY;
    EGLContext c = EGL_NO_CONTEXT;
    EglContextHandle() = default;
    EglContextHandle(const EglContextHandle&) = delete;
    EglContextHandle& operator=(const EglContextHandle&) = delete;
    ~EglContextHandle() {
        if (c != EGL_NO_CONTEXT) {
            eglMakeCurrent(d, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
            eglDestroyContext(d, c);
        }
    }
};
struct EglSurfaceHandle {
    EGLDisplay d = EGL_NO_DISPLAY;
    EGLSurface s = EGL_NO_SURFACE;
    EglSurfaceHandle() = default;
    EglSurfaceHandle(const EglSurfaceHandle&) = delete;
    EglSurfaceHandle& operator=(const EglSurfaceHandle&) = delete;
    ~EglSurfaceHandle() {
        if (s != EGL_NO_SURFACE) {
            eglMakeCurrent(d, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
            eglDestroySurface(d, s);
        }
    }
};

using GetPlatformDisplayExt = EGLDisplay (*)(EGLenum, void*, const EGLint*);

class KmsDisplay final : public Display {
public:
    static Result<std::unique_ptr<Display>> open(const DisplayConfig& config);
    ~KmsDisplay() override {
        presenter_.reset();  // the last flip is done
        if (device_) {
            device_->restoreCrtc();  // before the surface's buffers go (see restoreCrtc)
        }
    }

    std::string_view name() const override { return "kms"; }
    int width() const override { return logical_.width; }
    int height() const override { return logical_.height; }
    Rotation rotation() const override { return rotation_; }
    double refreshHz() const override { return device_->refreshHz(); }
    int pollFd() const override { return device_->eventFd(); }
    Status dispatch() override { return presenter_->dispatch(); }

    Result<Frame> beginFrame() override {
        if (presenter_->flipPending() && !device_->hasFreeBuffers()) {
            if (auto st = presenter_->awaitFlip(std::chrono::milliseconds(500)); !st) {
                return tl::unexpected(st.error());
            }
        }
        if (eglGetCurrentContext() != context_.c &&
            eglMakeCurrent(egl_.d, surface_.s, surface_.s, context_.c) != EGL_TRUE) {
            return fail(Errc::DeviceError, "eglMakeCurrent: " + eglError());
        }
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        Frame f;
        f.width = logical_.width;
        f.height = logical_.height;
        f.framebufferWidth = physical_.width;
        f.framebufferHeight = physical_.height;
        f.clipTransform = clipTransform(rotation_, false);
        f.srgb = srgb_;
        f.samples = samples_;
        f.stencilBits = stencilBits_;
        f.number = ++frames_;
        return f;
    }

    Status present() override {
        if (eglSwapBuffers(egl_.d, surface_.s) != EGL_TRUE) {
            return fail(Errc::DeviceError, "eglSwapBuffers: " + eglError());
        }
        return presenter_->present();
    }

private:
    KmsDisplay() = default;

    // Members in creation order; destroyed in reverse (presenter, surface, context, display,
    // then the DRM device with its GBM surface).
    std::unique_ptr<kms::DrmDevice> device_;
    EglDisplayHandle egl_;
    EglContextHandle context_;
    EglSurfaceHandle surface_;
    std::unique_ptr<kms::Presenter> presenter_;
    Size physical_, logical_;
    Rotation rotation_ = Rotation::R0;
    bool srgb_ = false;
    int samples_ = 0;
    int stencilBits_ = 0;
    std::uint64_t frames_ = 0;
};

Result<std::unique_ptr<Display>> KmsDisplay::open(const DisplayConfig& config) {
    auto device = kms::DrmDevice::open(config);
    if (!device) {
        return tl::unexpected(device.error());
    }
    std::unique_ptr<KmsDisplay> k(new KmsDisplay());
    k->device_ = std::move(*device);
    k->rotation_ = config.rotation;
    k->physical_ = {k->device_->width(), k->device_->height()};
    k->logical_ = logicalSize(k->physical_, config.rotation);

    const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!hasToken(client, "EGL_KHR_platform_gbm") && !hasToken(client, "EGL_MESA_platform_gbm")) {
        return fail(Errc::Unsupported, "EGL has no GBM platform");
    }
    auto getPlatformDisplay =
        reinterpret_cast<GetPlatformDisplayExt>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (getPlatformDisplay == nullptr) {
        return fail(Errc::Unsupported, "EGL has no eglGetPlatformDisplayEXT");
    }
    k->egl_.d = getPlatformDisplay(EGL_PLATFORM_GBM_KHR, k->device_->gbm(), nullptr);
    EGLint major = 0, minor = 0;
    if (k->egl_.d == EGL_NO_DISPLAY || eglInitialize(k->egl_.d, &major, &minor) != EGL_TRUE) {
        return fail(Errc::DeviceError, "EGL on GBM: " + eglError());
    }
    if (eglBindAPI(EGL_OPENGL_ES_API) != EGL_TRUE) {
        return fail(Errc::Unsupported, "eglBindAPI(OpenGL ES): " + eglError());
    }
    // A window config whose native visual is the GBM surface's format, multisampled if we can.
    EGLConfig chosen = nullptr;
    for (const int samples : {config.samples, 0}) {
        const EGLint want[] = {EGL_SURFACE_TYPE,
                               EGL_WINDOW_BIT,
                               EGL_RED_SIZE,
                               8,
                               EGL_GREEN_SIZE,
                               8,
                               EGL_BLUE_SIZE,
                               8,
                               EGL_ALPHA_SIZE,
                               0,
                               EGL_STENCIL_SIZE,
                               8,
                               EGL_SAMPLES,
                               samples > 1 ? samples : 0,
                               EGL_RENDERABLE_TYPE,
                               EGL_OPENGL_ES2_BIT,
                               EGL_NONE};
        EGLint count = 0;
        if (eglChooseConfig(k->egl_.d, want, nullptr, 0, &count) != EGL_TRUE || count <= 0) {
            continue;
        }
        std::vector<EGLConfig> configs(static_cast<std::size_t>(count));
        eglChooseConfig(k->egl_.d, want, configs.data(), count, &count);
        for (EGLConfig c : configs) {
            EGLint visual = 0;
            eglGetConfigAttrib(k->egl_.d, c, EGL_NATIVE_VISUAL_ID, &visual);
            if (static_cast<std::uint32_t>(visual) == k->device_->format()) {
                chosen = c;
                eglGetConfigAttrib(k->egl_.d, c, EGL_SAMPLES, &k->samples_);
                eglGetConfigAttrib(k->egl_.d, c, EGL_STENCIL_SIZE, &k->stencilBits_);
                break;
            }
        }
        if (chosen != nullptr) {
            break;
        }
    }
    if (chosen == nullptr) {
        return fail(Errc::Unsupported, "no EGL config matches the XRGB8888 scanout format");
    }
    k->context_.d = k->egl_.d;
    for (int glesMajor : {3, 2}) {
        const EGLint attrs[] = {EGL_CONTEXT_MAJOR_VERSION, glesMajor, EGL_NONE};
        k->context_.c = eglCreateContext(k->egl_.d, chosen, EGL_NO_CONTEXT, attrs);
        if (k->context_.c != EGL_NO_CONTEXT) {
            break;
        }
    }
    if (k->context_.c == EGL_NO_CONTEXT) {
        return fail(Errc::DeviceError, "eglCreateContext: " + eglError());
    }
    k->surface_.d = k->egl_.d;
    const auto window = reinterpret_cast<EGLNativeWindowType>(k->device_->surface());
    if (hasToken(eglQueryString(k->egl_.d, EGL_EXTENSIONS), "EGL_KHR_gl_colorspace")) {
        const EGLint srgb[] = {EGL_GL_COLORSPACE_KHR, EGL_GL_COLORSPACE_SRGB_KHR, EGL_NONE};
        k->surface_.s = eglCreateWindowSurface(k->egl_.d, chosen, window, srgb);
        k->srgb_ = k->surface_.s != EGL_NO_SURFACE;
    }
    if (k->surface_.s == EGL_NO_SURFACE) {
        k->surface_.s = eglCreateWindowSurface(k->egl_.d, chosen, window, nullptr);
    }
    if (k->surface_.s == EGL_NO_SURFACE) {
        return fail(Errc::DeviceError, "eglCreateWindowSurface: " + eglError());
    }
    if (eglMakeCurrent(k->egl_.d, k->surface_.s, k->surface_.s, k->context_.c) != EGL_TRUE) {
        return fail(Errc::DeviceError, "eglMakeCurrent: " + eglError());
    }
    eglSwapInterval(k->egl_.d, 1);
    k->presenter_ = std::make_unique<kms::Presenter>(*k->device_);
    log::info("display", "kms " + k->device_->description() +
                             (k->presenter_->atomic() ? " atomic" : " legacy") + ", " +
                             std::to_string(k->samples_) + " samples" + (k->srgb_ ? ", sRGB" : "") +
                             ", rotation " + std::to_string(degrees(config.rotation)));
    return std::unique_ptr<Display>(k.release());
}

}  // namespace

Result<std::unique_ptr<Display>> openKmsDisplay(const DisplayConfig& config) {
    return KmsDisplay::open(config);
}

}  // namespace puppet::display
