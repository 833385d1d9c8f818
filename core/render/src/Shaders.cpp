// GLSL ES 1.00 shaders of the renderer (one vertex shader, a fragment shader per program kind).

#include <string>
#include <vector>

#include "Gl.hpp"

namespace puppet::render::gl {

namespace {

constexpr const char* kVertex = R"(
attribute vec2 a_pos;
attribute vec2 a_uv;
uniform mat4 u_transform;
varying highp vec2 v_uv;
void main() {
    v_uv = a_uv;
    gl_Position = u_transform * vec4(a_pos, 0.0, 1.0);
}
)";

// Texels arrive premultiplied and already linear (sRGB textures decode before filtering).
constexpr const char* kFragment = R"(
#ifdef GL_FRAGMENT_PRECISION_HIGH
precision highp float;
#else
precision mediump float;
#endif
uniform sampler2D u_tex;
uniform vec4 u_color;
varying vec2 v_uv;
#ifdef DECODE
vec3 decodeSrgb(vec3 e) {
    vec3 lo = e / 12.92;
    vec3 hi = pow((e + 0.055) / 1.055, vec3(2.4));
    return mix(lo, hi, step(vec3(0.04045), e));
}
#endif
#ifdef ENCODE
vec3 encodeSrgb(vec3 l) {
    vec3 lo = l * 12.92;
    vec3 hi = 1.055 * pow(l, vec3(1.0 / 2.4)) - 0.055;
    return mix(lo, hi, step(vec3(0.0031308), l));
}
#endif
void main() {
    vec4 t = texture2D(u_tex, v_uv);
#if defined(MASK_DISCARD)
    if (t.a < 0.5) discard;
    gl_FragColor = vec4(0.0);
#elif defined(MASK_COVERAGE)
    // Coverage ramps over the alpha band 1/3..2/3: about one texel of the mask's soft edge.
    gl_FragColor = vec4(0.0, 0.0, 0.0, clamp((t.a - 0.5) * 3.0 + 0.5, 0.0, 1.0));
#elif defined(IDS)
    if (t.a < 0.5) discard;
    gl_FragColor = u_color;
#else
#ifdef DECODE
    // Premultiplied in encoded space (the upload's): decode the colour, keep the coverage.
    if (t.a > 0.0) {
        t.rgb = decodeSrgb(clamp(t.rgb / t.a, 0.0, 1.0)) * t.a;
    }
#endif
    vec4 c = t * u_color;
#ifdef ENCODE
    if (c.a > 0.0) {
        c.rgb = encodeSrgb(clamp(c.rgb / c.a, 0.0, 1.0)) * c.a;
    }
#endif
    gl_FragColor = c;
#endif
}
)";

const char* defineFor(ProgramKind kind) {
    switch (kind) {
        case ProgramKind::Color:
            return "";
        case ProgramKind::ColorEncode:
            return "#define ENCODE 1\n";
        case ProgramKind::MaskDiscard:
            return "#define MASK_DISCARD 1\n";
        case ProgramKind::MaskCoverage:
            return "#define MASK_COVERAGE 1\n";
        case ProgramKind::Ids:
            return "#define IDS 1\n";
        case ProgramKind::ColorDecode:
            return "#define DECODE 1\n";
    }
    return "";
}

std::string infoLog(GLuint object, bool program) {
    GLint len = 0;
    if (program) {
        glGetProgramiv(object, GL_INFO_LOG_LENGTH, &len);
    } else {
        glGetShaderiv(object, GL_INFO_LOG_LENGTH, &len);
    }
    std::string log(static_cast<std::size_t>(len > 1 ? len : 1), '\0');
    if (program) {
        glGetProgramInfoLog(object, len, nullptr, log.data());
    } else {
        glGetShaderInfoLog(object, len, nullptr, log.data());
    }
    return log.c_str();
}

Result<Shader> compile(GLenum type, const std::string& source) {
    Shader shader(glCreateShader(type));
    if (!shader) {
        return fail(Errc::DeviceError, "glCreateShader failed");
    }
    const char* text = source.c_str();
    glShaderSource(shader.get(), 1, &text, nullptr);
    glCompileShader(shader.get());
    GLint ok = GL_FALSE;
    glGetShaderiv(shader.get(), GL_COMPILE_STATUS, &ok);
    if (ok != GL_TRUE) {
        return fail(Errc::DeviceError,
                    std::string("shader compile: ") + infoLog(shader.get(), false));
    }
    return shader;
}

}  // namespace

const char* errorName(GLenum e) {
    switch (e) {
        case GL_NO_ERROR:
            return "GL_NO_ERROR";
        case GL_INVALID_ENUM:
            return "GL_INVALID_ENUM";
        case GL_INVALID_VALUE:
            return "GL_INVALID_VALUE";
        case GL_INVALID_OPERATION:
            return "GL_INVALID_OPERATION";
        case GL_INVALID_FRAMEBUFFER_OPERATION:
            return "GL_INVALID_FRAMEBUFFER_OPERATION";
        case GL_OUT_OF_MEMORY:
            return "GL_OUT_OF_MEMORY";
        default:
            return "GL error";
    }
}

GLenum drainErrors() {
    GLenum first = GL_NO_ERROR;
    for (int i = 0; i < 16; ++i) {  // a lost context may answer an error for ever
        const GLenum e = glGetError();
        if (e == GL_NO_ERROR) {
            break;
        }
        first = first == GL_NO_ERROR ? e : first;
    }
    return first;
}

Result<LinkedProgram> buildProgram(ProgramKind kind) {
    const std::string prelude = "#version 100\n";
    auto vs = compile(GL_VERTEX_SHADER, prelude + kVertex);
    if (!vs) {
        return tl::unexpected(vs.error());
    }
    auto fs = compile(GL_FRAGMENT_SHADER, prelude + defineFor(kind) + kFragment);
    if (!fs) {
        return tl::unexpected(fs.error());
    }
    LinkedProgram p;
    p.program = Program(glCreateProgram());
    if (!p.program) {
        return fail(Errc::DeviceError, "glCreateProgram failed");
    }
    glAttachShader(p.program.get(), vs->get());
    glAttachShader(p.program.get(), fs->get());
    glBindAttribLocation(p.program.get(), 0, "a_pos");
    glBindAttribLocation(p.program.get(), 1, "a_uv");
    glLinkProgram(p.program.get());
    GLint ok = GL_FALSE;
    glGetProgramiv(p.program.get(), GL_LINK_STATUS, &ok);
    if (ok != GL_TRUE) {
        return fail(Errc::DeviceError, "shader link: " + infoLog(p.program.get(), true));
    }
    p.transform = glGetUniformLocation(p.program.get(), "u_transform");
    p.color = glGetUniformLocation(p.program.get(), "u_color");
    p.texture = glGetUniformLocation(p.program.get(), "u_tex");
    // A uniform the program needs that is not there would be set silently to nothing (a
    // location of -1 is ignored): nothing drawn, or all of it white.
    const bool usesColor = kind != ProgramKind::MaskDiscard && kind != ProgramKind::MaskCoverage;
    if (p.transform < 0 || p.texture < 0 || (usesColor && p.color < 0)) {
        return fail(Errc::DeviceError,
                    std::string("shader program ") + std::to_string(static_cast<int>(kind)) +
                        ": a uniform is missing (u_transform, u_tex or u_color)");
    }
    return p;
}

}  // namespace puppet::render::gl
