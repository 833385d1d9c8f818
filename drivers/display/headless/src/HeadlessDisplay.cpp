#include <algorithm>
#include <cstdio>
#include <mutex>
#include <string>

#include <puppet/base/Log.hpp>
#include <puppet/base/Text.hpp>
#include <puppet/display/HeadlessDisplay.hpp>

#include "Egl.hpp"

namespace puppet::display {

namespace egl {

namespace {

using GetPlatformDisplayExt = EGLDisplay (*)(EGLenum, void*, const EGLint*);
using QueryDevicesExt = EGLBoolean (*)(EGLint, EGLDeviceEXT*, EGLint*);

// Surfaceless first (Mesa), then the first EGL device.
Result<std::pair<EGLDisplay, std::string>> platformDisplay() {
    const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    auto getPlatformDisplay =
        reinterpret_cast<GetPlatformDisplayExt>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (getPlatformDisplay == nullptr) {
        return fail(Errc::Unsupported, "EGL has no eglGetPlatformDisplayEXT");
    }
    std::string tried;
    if (hasToken(client, "EGL_MESA_platform_surfaceless")) {
        EGLDisplay d =
            getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        if (d != EGL_NO_DISPLAY) {
            return std::pair{d, std::string("surfaceless")};
        }
        tried += "surfaceless: " + errorName(eglGetError()) + "; ";
    }
    if (hasToken(client, "EGL_EXT_platform_device")) {
        auto query = reinterpret_cast<QueryDevicesExt>(eglGetProcAddress("eglQueryDevicesEXT"));
        EGLDeviceEXT devices[8];
        EGLint count = 0;
        if (query != nullptr && query(8, devices, &count) == EGL_TRUE && count > 0) {
            EGLDisplay d = getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[0], nullptr);
            if (d != EGL_NO_DISPLAY) {
                return std::pair{d, std::string("device")};
            }
        }
        tried += "device: none usable; ";
    }
    return fail(Errc::Unsupported, "no headless EGL platform (" +
                                       (tried.empty() ? std::string("the client has neither "
                                                                    "EGL_MESA_platform_surfaceless "
                                                                    "nor EGL_EXT_platform_device")
                                                      : tried) +
                                       ")");
}

std::mutex connectionMutex;
std::weak_ptr<Connection> shared;

}  // namespace

std::string errorName(EGLint e) {
    switch (e) {
        case EGL_SUCCESS:
            return "EGL_SUCCESS";
        case EGL_NOT_INITIALIZED:
            return "EGL_NOT_INITIALIZED";
        case EGL_BAD_ACCESS:
            return "EGL_BAD_ACCESS";
        case EGL_BAD_ALLOC:
            return "EGL_BAD_ALLOC";
        case EGL_BAD_ATTRIBUTE:
            return "EGL_BAD_ATTRIBUTE";
        case EGL_BAD_CONFIG:
            return "EGL_BAD_CONFIG";
        case EGL_BAD_CONTEXT:
            return "EGL_BAD_CONTEXT";
        case EGL_BAD_DISPLAY:
            return "EGL_BAD_DISPLAY";
        case EGL_BAD_MATCH:
            return "EGL_BAD_MATCH";
        case EGL_BAD_PARAMETER:
            return "EGL_BAD_PARAMETER";
        case EGL_BAD_SURFACE:
            return "EGL_BAD_SURFACE";
        default:
            return "EGL error " + std::to_string(e);
    }
}

Result<std::shared_ptr<Connection>> Connection::get() {
    std::lock_guard lock(connectionMutex);
    if (auto c = shared.lock()) {
        return c;
    }
    auto d = platformDisplay();
    if (!d) {
        return tl::unexpected(d.error());
    }
    EGLint major = 0, minor = 0;
    if (eglInitialize(d->first, &major, &minor) != EGL_TRUE) {
        return fail(Errc::DeviceError,
                    "eglInitialize (" + d->second + "): " + errorName(eglGetError()));
    }
    auto c = std::shared_ptr<Connection>(new Connection(d->first, d->second));
    shared = c;
    return c;
}

Connection::~Connection() {
    eglTerminate(display_);
}

bool Connection::hasExtension(const char* name) const {
    return hasToken(eglQueryString(display_, EGL_EXTENSIONS), name);
}

void Context::reset() {
    if (ctx_ != EGL_NO_CONTEXT) {
        if (eglGetCurrentContext() == ctx_) {
            eglMakeCurrent(conn_->display(), EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        }
        eglDestroyContext(conn_->display(), ctx_);
        ctx_ = EGL_NO_CONTEXT;
    }
}

}  // namespace egl

namespace {

std::string hex(GLenum v) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "0x%04x", static_cast<unsigned>(v));
    return buf;
}

void deleteFramebuffer(GLuint n) {
    glDeleteFramebuffers(1, &n);
}
void deleteRenderbuffer(GLuint n) {
    glDeleteRenderbuffers(1, &n);
}

template <void (*Delete)(GLuint)>
struct GlName {
    GLuint name = 0;
    GlName() = default;
    GlName(const GlName&) = delete;
    GlName& operator=(const GlName&) = delete;
    ~GlName() {
        if (name != 0) {
            Delete(name);
        }
    }
};
using Framebuffer = GlName<deleteFramebuffer>;
using Renderbuffer = GlName<deleteRenderbuffer>;

}  // namespace

struct HeadlessDisplay::Impl {
    HeadlessConfig config;
    Size logical;
    std::shared_ptr<egl::Connection> connection;
    egl::Context context;
    std::string version;
    int glesMajor = 2;
    int samples = 0;
    bool srgb = false;
    int stencilBits = 8;
    // Declared after the context: destroyed first, with the context made current.
    Framebuffer drawFbo, resolveFbo;
    Renderbuffer drawColor, drawStencil, resolveColor;
    std::uint64_t frames = 0;
    bool presented = false;

    ~Impl() {
        if (context.get() != EGL_NO_CONTEXT) {
            eglMakeCurrent(connection->display(), EGL_NO_SURFACE, EGL_NO_SURFACE, context.get());
        }
    }
    Status current() {
        if (eglGetCurrentContext() == context.get()) {
            return {};
        }
        if (eglMakeCurrent(connection->display(), EGL_NO_SURFACE, EGL_NO_SURFACE, context.get()) !=
            EGL_TRUE) {
            return fail(Errc::DeviceError, "eglMakeCurrent: " + egl::errorName(eglGetError()));
        }
        return {};
    }
    Status buildFramebuffers();
};

Status HeadlessDisplay::Impl::buildFramebuffers() {
    const int w = config.size.width, h = config.size.height;
    const bool es3 = glesMajor >= 3;
    const auto* ext = reinterpret_cast<const char*>(glGetString(GL_EXTENSIONS));  // may be null
    auto has = [&](const char* e) {
        return hasToken(ext, e);
    };
    GLenum colorFormat = GL_RGBA4;
    if (es3) {
        colorFormat = config.srgb ? GL_SRGB8_ALPHA8 : GL_RGBA8;
    } else if (has("GL_OES_rgb8_rgba8")) {
        colorFormat = GL_RGBA8_OES;
    } else {
        log::warning("display",
                     "headless: OpenGL ES 2.0 without GL_OES_rgb8_rgba8: the frames "
                     "have 4 bits per channel (visible banding)");
    }
    srgb = es3 && config.srgb;
    GLenum stencilFormat = GL_STENCIL_INDEX8;
    if (es3) {
        stencilFormat = GL_DEPTH24_STENCIL8;
    } else if (has("GL_OES_packed_depth_stencil")) {
        stencilFormat = GL_DEPTH24_STENCIL8_OES;
    }
    samples = 0;
    if (es3 && config.samples > 1) {
        GLint maxSamples = 0;
        glGetIntegerv(GL_MAX_SAMPLES, &maxSamples);
        samples = std::min(config.samples, static_cast<int>(maxSamples));
        if (samples < 2) {
            samples = 0;
        }
    }
    auto storage = [&](GLuint rb, GLenum format, int n) {
        glBindRenderbuffer(GL_RENDERBUFFER, rb);
        if (n > 1) {
            glRenderbufferStorageMultisample(GL_RENDERBUFFER, n, format, w, h);
        } else {
            glRenderbufferStorage(GL_RENDERBUFFER, format, w, h);
        }
    };
    glGenFramebuffers(1, &drawFbo.name);
    glGenRenderbuffers(1, &drawColor.name);
    glGenRenderbuffers(1, &drawStencil.name);
    storage(drawColor.name, colorFormat, samples);
    storage(drawStencil.name, stencilFormat, samples);
    glBindFramebuffer(GL_FRAMEBUFFER, drawFbo.name);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                              drawColor.name);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_STENCIL_ATTACHMENT, GL_RENDERBUFFER,
                              drawStencil.name);
    if (stencilFormat != GL_STENCIL_INDEX8) {
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER,
                                  drawStencil.name);
    }
    GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE) {
        return fail(Errc::DeviceError,
                    "headless framebuffer incomplete (status " + hex(status) + ")");
    }
    if (samples > 1) {
        glGenFramebuffers(1, &resolveFbo.name);
        glGenRenderbuffers(1, &resolveColor.name);
        storage(resolveColor.name, colorFormat, 0);
        glBindFramebuffer(GL_FRAMEBUFFER, resolveFbo.name);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                                  resolveColor.name);
        status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
        if (status != GL_FRAMEBUFFER_COMPLETE) {
            return fail(Errc::DeviceError, "headless resolve framebuffer incomplete");
        }
    }
    if (const GLenum err = glGetError(); err != GL_NO_ERROR) {
        return fail(Errc::DeviceError, "headless framebuffer " + std::to_string(w) + "x" +
                                           std::to_string(h) + ": GL error " + hex(err));
    }
    return {};
}

HeadlessDisplay::HeadlessDisplay(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
HeadlessDisplay::~HeadlessDisplay() = default;

Result<std::unique_ptr<HeadlessDisplay>> HeadlessDisplay::open(const HeadlessConfig& config) {
    constexpr int kMaxSide = 16384;
    if (config.size.width <= 0 || config.size.height <= 0 || config.size.width > kMaxSide ||
        config.size.height > kMaxSide) {
        return fail(Errc::InvalidArgument,
                    "headless display size " + std::to_string(config.size.width) + "x" +
                        std::to_string(config.size.height) + " outside 1..16384");
    }
    auto impl = std::make_unique<Impl>();
    impl->config = config;
    impl->logical = logicalSize(config.size, config.rotation);
    auto conn = egl::Connection::get();
    if (!conn) {
        return tl::unexpected(conn.error());
    }
    impl->connection = *conn;
    EGLDisplay d = impl->connection->display();
    if (!impl->connection->hasExtension("EGL_KHR_surfaceless_context")) {
        return fail(Errc::Unsupported, "EGL lacks EGL_KHR_surfaceless_context");
    }
    if (eglBindAPI(EGL_OPENGL_ES_API) != EGL_TRUE) {
        return fail(Errc::Unsupported, "eglBindAPI(OpenGL ES): " + egl::errorName(eglGetError()));
    }
    // A context without a config (EGL_KHR_no_config_context), else any ES-renderable config.
    EGLConfig cfg = EGL_NO_CONFIG_KHR;
    if (!impl->connection->hasExtension("EGL_KHR_no_config_context") &&
        !impl->connection->hasExtension("EGL_MESA_configless_context")) {
        const EGLint want[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_ES2_BIT, EGL_NONE};
        EGLint n = 0;
        if (eglChooseConfig(d, want, &cfg, 1, &n) != EGL_TRUE || n < 1) {
            return fail(Errc::Unsupported, "no EGL config for OpenGL ES");
        }
    }
    for (int major = std::clamp(config.glesMajor, 2, 3); major >= 2; --major) {
        const EGLint attrs[] = {EGL_CONTEXT_MAJOR_VERSION, major, EGL_NONE};
        EGLContext ctx = eglCreateContext(d, cfg, EGL_NO_CONTEXT, attrs);
        if (ctx != EGL_NO_CONTEXT) {
            impl->context = egl::Context(impl->connection, ctx);
            break;
        }
    }
    if (impl->context.get() == EGL_NO_CONTEXT) {
        return fail(Errc::Unsupported,
                    "eglCreateContext (OpenGL ES): " + egl::errorName(eglGetError()));
    }
    if (auto st = impl->current(); !st) {
        return tl::unexpected(st.error());
    }
    const auto* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
    impl->version = version != nullptr ? version : "";
    if (std::sscanf(impl->version.c_str(), "OpenGL ES %d", &impl->glesMajor) != 1) {
        impl->glesMajor = 2;
    }
    // Mesa answers a 2.0 request with a compatible 3.x context: keep to 2.0 formats anyway.
    impl->glesMajor = std::min(impl->glesMajor, std::clamp(config.glesMajor, 2, 3));
    if (auto st = impl->buildFramebuffers(); !st) {
        return tl::unexpected(st.error());
    }
    log::info("display", "headless " + std::to_string(config.size.width) + "x" +
                             std::to_string(config.size.height) + " on " +
                             impl->connection->platform() + ", " + impl->version + ", " +
                             std::to_string(impl->samples) + " samples");
    return std::unique_ptr<HeadlessDisplay>(new HeadlessDisplay(std::move(impl)));
}

int HeadlessDisplay::width() const {
    return impl_->logical.width;
}
int HeadlessDisplay::height() const {
    return impl_->logical.height;
}
Rotation HeadlessDisplay::rotation() const {
    return impl_->config.rotation;
}
double HeadlessDisplay::refreshHz() const {
    return impl_->config.refreshHz;
}
const std::string& HeadlessDisplay::glVersion() const {
    return impl_->version;
}
int HeadlessDisplay::samples() const {
    return impl_->samples;
}

Status HeadlessDisplay::makeCurrent() {
    return impl_->current();
}

Result<Frame> HeadlessDisplay::beginFrame() {
    Impl& m = *impl_;
    if (auto st = m.current(); !st) {
        return tl::unexpected(st.error());
    }
    glBindFramebuffer(GL_FRAMEBUFFER, m.drawFbo.name);
    Frame f;
    f.width = m.logical.width;
    f.height = m.logical.height;
    f.framebufferWidth = m.config.size.width;
    f.framebufferHeight = m.config.size.height;
    // Flipped vertically so that glReadPixels' bottom-up rows come out top-down.
    f.clipTransform = clipTransform(m.config.rotation, true);
    f.srgb = m.srgb;
    f.samples = m.samples;
    f.stencilBits = m.stencilBits;
    f.number = ++m.frames;
    return f;
}

Status HeadlessDisplay::present() {
    Impl& m = *impl_;
    if (auto st = m.current(); !st) {
        return st;
    }
    if (m.samples > 1) {
        const int w = m.config.size.width, h = m.config.size.height;
        glBindFramebuffer(GL_READ_FRAMEBUFFER, m.drawFbo.name);
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, m.resolveFbo.name);
        glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
        glBindFramebuffer(GL_FRAMEBUFFER, m.drawFbo.name);
    }
    glFlush();
    if (const GLenum err = glGetError(); err != GL_NO_ERROR) {
        return fail(Errc::DeviceError, "headless present: GL error " + std::to_string(err));
    }
    m.presented = true;
    return {};
}

Status HeadlessDisplay::read(Image& out) {
    Impl& m = *impl_;
    if (!m.presented) {
        return fail(Errc::InvalidArgument, "headless read: no frame presented yet");
    }
    if (auto st = m.current(); !st) {
        return st;
    }
    const int w = m.config.size.width, h = m.config.size.height;
    out.width = w;
    out.height = h;
    out.rgba.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4);
    glBindFramebuffer(GL_FRAMEBUFFER, m.samples > 1 ? m.resolveFbo.name : m.drawFbo.name);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, out.rgba.data());
    glBindFramebuffer(GL_FRAMEBUFFER, m.drawFbo.name);
    if (const GLenum err = glGetError(); err != GL_NO_ERROR) {
        return fail(Errc::DeviceError, "headless read: GL error " + std::to_string(err));
    }
    return {};
}

}  // namespace puppet::display
