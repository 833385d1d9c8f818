#pragma once

// OpenGL ES object handles with RAII, and the few GL helpers the renderer shares. Private to
// core/render. Every handle must be destroyed with its context current.

#include <GLES3/gl3.h>
// clang-format off
#include <GLES2/gl2ext.h>
// clang-format on

#include <string>
#include <utility>

#include <puppet/base/Result.hpp>

namespace puppet::render::gl {

// A GL name with its delete function.
template <void (*Delete)(GLuint)>
class Handle {
public:
    Handle() = default;
    explicit Handle(GLuint name) : name_(name) {}
    ~Handle() { reset(); }
    Handle(Handle&& o) noexcept : name_(std::exchange(o.name_, 0)) {}
    Handle& operator=(Handle&& o) noexcept {
        if (this != &o) {
            reset();
            name_ = std::exchange(o.name_, 0);
        }
        return *this;
    }
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;
    GLuint get() const { return name_; }
    explicit operator bool() const { return name_ != 0; }
    void reset() {
        if (name_ != 0) {
            Delete(name_);
            name_ = 0;
        }
    }
    // Lets go of the name without a GL call (its context is gone or not current).
    void forget() { name_ = 0; }

private:
    GLuint name_ = 0;
};

inline void deleteBuffer(GLuint n) {
    glDeleteBuffers(1, &n);
}
inline void deleteTexture(GLuint n) {
    glDeleteTextures(1, &n);
}
inline void deleteProgram(GLuint n) {
    glDeleteProgram(n);
}
inline void deleteShader(GLuint n) {
    glDeleteShader(n);
}

using Buffer = Handle<deleteBuffer>;
using Texture = Handle<deleteTexture>;
using Program = Handle<deleteProgram>;
using Shader = Handle<deleteShader>;

inline Buffer makeBuffer() {
    GLuint n = 0;
    glGenBuffers(1, &n);
    return Buffer(n);
}

inline Texture makeTexture() {
    GLuint n = 0;
    glGenTextures(1, &n);
    return Texture(n);
}

const char* errorName(GLenum e);

// Clears the error flags other code left set (GL keeps one per kind until it is read), so that
// the next glGetError answers for our own calls only. Returns the first such error, or
// GL_NO_ERROR.
GLenum drainErrors();

// The shader programs of the renderer.
enum class ProgramKind {
    Color,         // texel * u_color
    ColorEncode,   // the same, sRGB-encoded in the shader (non-sRGB framebuffer)
    MaskDiscard,   // no colour; discard where alpha < 0.5 (stencil writes, single-sampled)
    MaskCoverage,  // no colour; alpha-to-coverage around 0.5 (stencil writes, multisampled)
    Ids,           // u_color where alpha >= 0.5
    ColorDecode,   // texel decoded from sRGB in the shader (no sRGB textures, sRGB framebuffer)
};
inline constexpr int kProgramKinds = 6;

struct LinkedProgram {
    Program program;
    GLint transform = -1;  // uniform locations
    GLint color = -1;
    GLint texture = -1;
};

// Compiles and links one program (GLSL ES 1.00: runs on ES 2.0 and 3.x contexts).
// Attribute 0 is a_pos (vec2), attribute 1 is a_uv (vec2).
Result<LinkedProgram> buildProgram(ProgramKind kind);

}  // namespace puppet::render::gl
