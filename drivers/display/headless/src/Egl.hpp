#pragma once

// EGL and GL framebuffer handles with RAII for the headless display (private).

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLES3/gl3.h>
// clang-format off
#include <GLES2/gl2ext.h>
// clang-format on

#include <memory>
#include <string>
#include <utility>

#include <puppet/base/Result.hpp>

namespace puppet::display::egl {

// One initialized EGLDisplay shared by every headless display of the process: eglTerminate
// would destroy every context on it, so it runs only when the last user goes.
class Connection {
public:
    static Result<std::shared_ptr<Connection>> get();
    ~Connection();
    Connection(const Connection&) = delete;
    Connection& operator=(const Connection&) = delete;
    EGLDisplay display() const { return display_; }
    const std::string& platform() const { return platform_; }
    bool hasExtension(const char* name) const;

private:
    Connection(EGLDisplay d, std::string platform) : display_(d), platform_(std::move(platform)) {}
    EGLDisplay display_;
    std::string platform_;
};

class Context {
public:
    Context() = default;
    Context(std::shared_ptr<Connection> c, EGLContext ctx) : conn_(std::move(c)), ctx_(ctx) {}
    ~Context() { reset(); }
    Context(Context&& o) noexcept
        : conn_(std::move(o.conn_)), ctx_(std::exchange(o.ctx_, EGL_NO_CONTEXT)) {}
    Context& operator=(Context&& o) noexcept {
        if (this != &o) {
            reset();
            conn_ = std::move(o.conn_);
            ctx_ = std::exchange(o.ctx_, EGL_NO_CONTEXT);
        }
        return *this;
    }
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;
    EGLContext get() const { return ctx_; }
    void reset();

private:
    std::shared_ptr<Connection> conn_;
    EGLContext ctx_ = EGL_NO_CONTEXT;
};

std::string errorName(EGLint e);

}  // namespace puppet::display::egl
