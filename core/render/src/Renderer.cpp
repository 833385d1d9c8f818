#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <unordered_map>
#include <vector>

#include <glm/gtc/type_ptr.hpp>

#include <puppet/base/Log.hpp>
#include <puppet/base/Text.hpp>
#include <puppet/render/Color.hpp>
#include <puppet/render/Renderer.hpp>

#include "Gl.hpp"

namespace puppet::render {

namespace {

constexpr std::uint32_t kNone = 0xffffffffu;

std::string glString(GLenum name) {
    const auto* s = reinterpret_cast<const char*>(glGetString(name));
    return s != nullptr ? std::string(s) : std::string();
}

bool isPowerOfTwo(int v) {
    return v > 0 && (v & (v - 1)) == 0;
}

int mipLevels(int w, int h) {
    int levels = 1;
    for (int m = std::max(w, h); m > 1; m >>= 1) {
        ++levels;
    }
    return levels;
}

// Draw state two commands must share to go out in one draw call.
bool sameBatch(const scene::DrawCmd& a, const scene::DrawCmd& b, Shading shading) {
    return a.texture == b.texture && a.transform == b.transform &&
           a.stencilWrite == b.stencilWrite && a.stencilTest == b.stencilTest && !b.clearStencil &&
           a.opacity == b.opacity && a.tint == b.tint &&
           (shading != Shading::Ids || a.id == b.id) && a.firstIndex + a.indexCount == b.firstIndex;
}

}  // namespace

struct Renderer::Impl {
    struct CachedTexture {
        gl::Texture texture;
        std::size_t bytes = 0;
        std::uint64_t lastFrame = 0;
        int width = 0, height = 0, levels = 1;  // as stored on the GPU
        bool stale = false;                     // refresh(): the pixels changed, same size
    };
    struct ProgramState {
        gl::LinkedProgram linked;
        std::uint32_t transform = kNone;  // index last loaded into u_transform
        glm::vec4 color{-1.0f};
    };

    RendererOptions options;
    Capabilities caps;
    FrameStats stats;
    bool warnedStrayError = false;  // errors other code left: logged once a renderer
    bool warnedNoStencil = false;   // the missing-stencil warning is logged once a renderer
    bool abandoned = false;         // abandon(): no GL objects, no GL calls
    bool gammaSpace = false;        // no sRGB textures: everything stays encoded (approximate)
    std::array<ProgramState, gl::kProgramKinds> programs;
    gl::Buffer vbo, ibo;
    std::size_t vboCapacity = 0, iboCapacity = 0;  // bytes
    std::unordered_map<std::uint64_t, CachedTexture> textures;
    std::size_t resident = 0;
    std::uint64_t frame = 0;
    std::vector<std::uint8_t> scratch, half;  // upload conversion buffers
    std::vector<GLuint> listTextures;         // GL name per DrawList::textures entry
    glm::mat4 clip{1.0f};
    bool identityClip = true;

    // Converts and uploads ref's pixels: into out's own storage when out already holds a
    // texture of that size (refresh, no allocation), else into a new texture.
    Status upload(const scene::TextureRef& ref, CachedTexture& out);
    Status convertAndUpload(const scene::TextureRef& ref, CachedTexture& out);
    Status resolveTextures(const scene::DrawList& list);
    void streamBuffers(const scene::DrawList& list);
    void evictOverBudget();
    void use(gl::ProgramKind kind, const scene::DrawList& list, std::uint32_t transform,
             const glm::vec4& color);
};

// The conversion buffers stay allocated for textures up to 2048 x 2048 (refreshed ones, such as
// the camera preview, then allocate nothing); a larger upload's (a full still: 49 MB) are
// given back at once instead of being held for the life of the kiosk.
constexpr std::size_t kKeptScratchBytes = std::size_t{2048} * 2048 * 4;

Status Renderer::Impl::upload(const scene::TextureRef& ref, CachedTexture& out) {
    Status st = convertAndUpload(ref, out);
    for (auto* b : {&scratch, &half}) {
        if (b->capacity() > kKeptScratchBytes) {
            std::vector<std::uint8_t>().swap(*b);
        }
    }
    return st;
}

Status Renderer::Impl::convertAndUpload(const scene::TextureRef& ref, CachedTexture& out) {
    int w = ref.width, h = ref.height;
    scratch.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4);
    if (gammaSpace) {
        for (int y = 0; y < h; ++y) {
            const std::uint8_t* s = ref.pixels + static_cast<std::ptrdiff_t>(y) * ref.stride;
            std::uint8_t* d = scratch.data() + static_cast<std::size_t>(y * w) * 4;
            for (int x = 0; x < w; ++x, s += 4, d += 4) {
                const unsigned a = s[3];
                d[0] = static_cast<std::uint8_t>((s[2] * a + 127) / 255);
                d[1] = static_cast<std::uint8_t>((s[1] * a + 127) / 255);
                d[2] = static_cast<std::uint8_t>((s[0] * a + 127) / 255);
                d[3] = s[3];
            }
        }
    } else {
        premultiplyTexture(ref, scratch);
    }
    // Larger than the GPU takes: halve (in linear light) until it fits; UVs are unaffected.
    while (w > caps.maxTextureSize || h > caps.maxTextureSize) {
        const int hw = (w + 1) / 2, hh = (h + 1) / 2;
        half.resize(static_cast<std::size_t>(hw) * static_cast<std::size_t>(hh) * 4);
        halveRgba(scratch, w, h, half);
        std::swap(scratch, half);
        scratch.resize(static_cast<std::size_t>(hw) * static_cast<std::size_t>(hh) * 4);
        w = hw;
        h = hh;
    }
    const bool es3 = caps.glesMajor >= 3;
    const bool pot = isPowerOfTwo(w) && isPowerOfTwo(h);
    int levels = 1;
    if (options.mipmaps && (es3 ? caps.mipmapSrgb || gammaSpace : pot && gammaSpace)) {
        levels = mipLevels(w, h);
    }
    if (out.texture && out.width == w && out.height == h && out.levels == levels) {
        glBindTexture(GL_TEXTURE_2D, out.texture.get());
        glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
        glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, w, h,
                        es3          ? GL_RGBA
                        : gammaSpace ? GL_RGBA
                                     : GL_SRGB_ALPHA_EXT,
                        GL_UNSIGNED_BYTE, scratch.data());
        if (levels > 1) {
            glGenerateMipmap(GL_TEXTURE_2D);
        }
        if (const GLenum err = glGetError(); err != GL_NO_ERROR) {
            return fail(Errc::DeviceError, std::string("texture refresh: ") + gl::errorName(err));
        }
        ++stats.uploads;
        return {};
    }
    out.texture = gl::makeTexture();
    out.width = w;
    out.height = h;
    out.levels = levels;
    glBindTexture(GL_TEXTURE_2D, out.texture.get());
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    if (es3) {
        glTexStorage2D(GL_TEXTURE_2D, levels, gammaSpace ? GL_RGBA8 : GL_SRGB8_ALPHA8, w, h);
        glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, scratch.data());
    } else {
        const GLenum fmt = gammaSpace ? GL_RGBA : GL_SRGB_ALPHA_EXT;
        glTexImage2D(GL_TEXTURE_2D, 0, static_cast<GLint>(fmt), w, h, 0, fmt, GL_UNSIGNED_BYTE,
                     scratch.data());
    }
    if (levels > 1) {
        glGenerateMipmap(GL_TEXTURE_2D);
    }
    const bool repeat = ref.repeat && (es3 || pot);
    const GLint wrap = repeat ? GL_REPEAT : GL_CLAMP_TO_EDGE;
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, wrap);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, wrap);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER,
                    levels > 1 ? GL_LINEAR_MIPMAP_LINEAR : GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    if (caps.anisotropic && levels > 1 && options.maxAnisotropy > 1.0f) {
        glTexParameterf(GL_TEXTURE_2D, GL_TEXTURE_MAX_ANISOTROPY_EXT, options.maxAnisotropy);
    }
    const GLenum err = glGetError();
    if (err != GL_NO_ERROR) {
        out.texture.reset();
        return fail(Errc::DeviceError, std::string("texture upload ") + std::to_string(w) + "x" +
                                           std::to_string(h) + ": " + gl::errorName(err));
    }
    const std::size_t base = static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4;
    out.bytes = levels > 1 ? base + base / 3 : base;
    ++stats.uploads;
    return {};
}

Status Renderer::Impl::resolveTextures(const scene::DrawList& list) {
    listTextures.resize(list.textures.size());
    for (std::size_t i = 0; i < list.textures.size(); ++i) {
        const scene::TextureRef& ref = list.textures[i];
        auto it = textures.find(ref.key);
        if (it != textures.end() && it->second.stale) {
            it->second.stale = false;
            const std::size_t before = it->second.bytes;
            if (auto st = upload(ref, it->second); !st) {
                resident -= before;
                textures.erase(it);
                return st;
            }
            resident = resident - before + it->second.bytes;
        }
        if (it == textures.end()) {
            CachedTexture entry;
            if (auto st = upload(ref, entry); !st) {
                return st;
            }
            resident += entry.bytes;
            it = textures.emplace(ref.key, std::move(entry)).first;
        }
        it->second.lastFrame = frame;
        listTextures[i] = it->second.texture.get();
    }
    return {};
}

void Renderer::Impl::streamBuffers(const scene::DrawList& list) {
    const std::size_t vbytes = list.vertices.size() * sizeof(scene::Vertex);
    const std::size_t ibytes = list.indices.size() * sizeof(std::uint32_t);
    glBindBuffer(GL_ARRAY_BUFFER, vbo.get());
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo.get());
    // Orphan the old storage each frame (no wait on the GPU), growing geometrically.
    if (vbytes > vboCapacity) {
        vboCapacity = std::max(vbytes, vboCapacity * 2);
    }
    if (ibytes > iboCapacity) {
        iboCapacity = std::max(ibytes, iboCapacity * 2);
    }
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vboCapacity), nullptr, GL_STREAM_DRAW);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(iboCapacity), nullptr,
                 GL_STREAM_DRAW);
    if (vbytes > 0) {
        glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(vbytes), list.vertices.data());
    }
    if (ibytes > 0) {
        glBufferSubData(GL_ELEMENT_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(ibytes),
                        list.indices.data());
    }
    glEnableVertexAttribArray(0);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, sizeof(scene::Vertex), nullptr);
    glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, sizeof(scene::Vertex),
                          reinterpret_cast<const void*>(offsetof(scene::Vertex, u)));
}

void Renderer::Impl::evictOverBudget() {
    while (resident > options.textureBudgetBytes) {
        auto oldest = textures.end();
        for (auto it = textures.begin(); it != textures.end(); ++it) {
            if (it->second.lastFrame < frame &&
                (oldest == textures.end() || it->second.lastFrame < oldest->second.lastFrame)) {
                oldest = it;
            }
        }
        if (oldest == textures.end()) {
            return;  // everything resident is in use this frame
        }
        resident -= oldest->second.bytes;
        textures.erase(oldest);
        ++stats.evictions;
    }
}

void Renderer::Impl::use(gl::ProgramKind kind, const scene::DrawList& list, std::uint32_t transform,
                         const glm::vec4& color) {
    ProgramState& p = programs[static_cast<std::size_t>(kind)];
    glUseProgram(p.linked.program.get());
    if (p.transform != transform) {
        const glm::mat4 m =
            identityClip ? list.transforms[transform] : clip * list.transforms[transform];
        glUniformMatrix4fv(p.linked.transform, 1, GL_FALSE, glm::value_ptr(m));
        p.transform = transform;
    }
    if (p.linked.color >= 0 && p.color != color) {
        glUniform4fv(p.linked.color, 1, glm::value_ptr(color));
        p.color = color;
    }
}

Renderer::Renderer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Renderer::~Renderer() = default;

void Renderer::abandon() {
    Impl& m = *impl_;
    m.abandoned = true;
    for (auto& [key, t] : m.textures) {
        t.texture.forget();
    }
    m.textures.clear();
    m.resident = 0;
    for (auto& p : m.programs) {
        p.linked.program.forget();
    }
    m.vbo.forget();
    m.ibo.forget();
    m.vboCapacity = m.iboCapacity = 0;
}

Result<std::unique_ptr<Renderer>> Renderer::create(const RendererOptions& options) {
    auto impl = std::make_unique<Impl>();
    impl->options = options;
    Capabilities& caps = impl->caps;
    caps.version = glString(GL_VERSION);
    caps.renderer = glString(GL_RENDERER);
    if (caps.version.empty()) {
        return fail(Errc::DeviceError, "renderer: no current OpenGL ES context");
    }
    // "OpenGL ES M.m ..."
    if (std::sscanf(caps.version.c_str(), "OpenGL ES %d.%d", &caps.glesMajor, &caps.glesMinor) !=
        2) {
        caps.glesMajor = 2;
        caps.glesMinor = 0;
    }
    if (options.emulateGles2 && caps.glesMajor > 2) {
        caps.glesMajor = 2;
        caps.glesMinor = 0;
    }
    const auto* ext = reinterpret_cast<const char*>(glGetString(GL_EXTENSIONS));  // may be null
    const bool es3 = caps.glesMajor >= 3;
    if (!es3 && !hasToken(ext, "GL_OES_element_index_uint")) {
        return fail(Errc::Unsupported,
                    "renderer: OpenGL ES 2.0 without GL_OES_element_index_uint (32-bit indices)");
    }
    caps.srgbTextures = es3 || hasToken(ext, "GL_EXT_sRGB");
    caps.mipmapSrgb = es3;
    caps.anisotropic = hasToken(ext, "GL_EXT_texture_filter_anisotropic");
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &caps.maxTextureSize);
    if (caps.maxTextureSize <= 0) {
        caps.maxTextureSize = 2048;
    }
    if (const GLenum stray = gl::drainErrors(); stray != GL_NO_ERROR) {
        log::warning("render", std::string("an OpenGL ES error left by earlier calls, not the "
                                           "renderer's: ") +
                                   gl::errorName(stray));
    }
    impl->gammaSpace = !caps.srgbTextures;
    if (impl->gammaSpace) {
        log::warning("render", "no sRGB textures: blending on encoded values (approximate)");
    }
    for (int k = 0; k < gl::kProgramKinds; ++k) {
        auto p = gl::buildProgram(static_cast<gl::ProgramKind>(k));
        if (!p) {
            return tl::unexpected(p.error());
        }
        auto& state = impl->programs[static_cast<std::size_t>(k)];
        state.linked = std::move(*p);
        glUseProgram(state.linked.program.get());
        glUniform1i(state.linked.texture, 0);
    }
    impl->vbo = gl::makeBuffer();
    impl->ibo = gl::makeBuffer();
    impl->textures.reserve(64);
    if (const GLenum err = glGetError(); err != GL_NO_ERROR) {
        return fail(Errc::DeviceError, std::string("renderer setup: ") + gl::errorName(err));
    }
    log::info("render", "OpenGL ES " + std::to_string(caps.glesMajor) + "." +
                            std::to_string(caps.glesMinor) + " on " + caps.renderer);
    return std::unique_ptr<Renderer>(new Renderer(std::move(impl)));
}

Status Renderer::draw(const scene::DrawList& list, const RenderTarget& target, Shading shading) {
    if (impl_->abandoned) {
        return fail(Errc::DeviceError, "renderer: its OpenGL ES context was abandoned");
    }
    if (target.width <= 0 || target.height <= 0) {
        return fail(Errc::InvalidArgument, "renderer: empty target " +
                                               std::to_string(target.width) + "x" +
                                               std::to_string(target.height));
    }
    if (auto st = scene::validate(list); !st) {
        return st;
    }
    Impl& m = *impl_;
    if (const GLenum stray = gl::drainErrors(); stray != GL_NO_ERROR && !m.warnedStrayError) {
        log::warning("render", std::string("an OpenGL ES error left by other code before a "
                                           "frame (not counted against it): ") +
                                   gl::errorName(stray));
        m.warnedStrayError = true;
    }
    ++m.frame;
    m.stats = FrameStats{};
    m.stats.commands = static_cast<std::uint32_t>(list.commands.size());
    m.clip = target.clipTransform;
    m.identityClip = target.clipTransform == glm::mat4(1.0f);
    for (auto& p : m.programs) {
        p.transform = kNone;  // the transforms are this list's
    }
    if (m.caps.glesMajor >= 3) {
        glBindVertexArray(0);
    }
    if (auto st = m.resolveTextures(list); !st) {
        return st;
    }
    m.streamBuffers(list);

    const bool ids = shading == Shading::Ids;
    const bool encode = !target.srgb && !m.gammaSpace;
    const bool hasStencil = target.stencilBits > 0;
    glViewport(0, 0, target.width, target.height);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glDisable(GL_SCISSOR_TEST);
    glDisable(GL_DITHER);
    glDisable(GL_SAMPLE_ALPHA_TO_COVERAGE);
    glActiveTexture(GL_TEXTURE0);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glStencilMask(0xff);
    glDisable(GL_STENCIL_TEST);

    glm::vec4 clear = ids ? glm::vec4(0.0f) : list.clearColor;
    if (!ids && !target.srgb) {
        const float a = clear.a;
        for (int c = 0; c < 3; ++c) {
            clear[c] = a > 0 ? linearToSrgb(clear[c] / a) * a : 0.0f;
        }
    }
    glClearColor(clear.r, clear.g, clear.b, clear.a);
    glClearStencil(0);
    glClear(GL_COLOR_BUFFER_BIT | (hasStencil ? GL_STENCIL_BUFFER_BIT : 0u));
    if (ids) {
        glDisable(GL_BLEND);
    } else {
        glEnable(GL_BLEND);
        glBlendEquation(GL_FUNC_ADD);
        glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    }

    GLuint boundTexture = 0;
    const auto& cmds = list.commands;
    // A stencil clear waits for the next command that uses the stencil: a hidden part's
    // reference (a back view hides many) then costs no full-screen clear.
    bool clearPending = false;
    for (std::size_t i = 0; i < cmds.size();) {
        const scene::DrawCmd& cmd = cmds[i];
        clearPending = clearPending || cmd.clearStencil;
        const glm::vec4 color = cmd.tint * cmd.opacity;
        const bool write = cmd.stencilWrite != 0;
        if (!cmd.visible || cmd.indexCount == 0 || (!write && !ids && color == glm::vec4(0.0f))) {
            ++m.stats.skipped;
            ++i;
            continue;
        }
        if (clearPending && hasStencil && (write || cmd.stencilTest != 0)) {
            glStencilMask(0xff);
            glClear(GL_STENCIL_BUFFER_BIT);
            ++m.stats.stencilClears;
            clearPending = false;
        }
        std::uint32_t count = cmd.indexCount;
        std::size_t next = i + 1;
        while (next < cmds.size() && cmds[next].visible && cmds[next].indexCount > 0 &&
               sameBatch(cmds[next - 1], cmds[next], shading)) {
            count += cmds[next].indexCount;
            ++next;
        }
        const std::size_t batched = next - i;
        i = next;
        if ((write || cmd.stencilTest != 0) && !hasStencil) {
            if (!m.warnedNoStencil) {  // once, not every frame
                log::warning("render", "the framebuffer has no stencil: enclosed parts unclipped");
                m.warnedNoStencil = true;
            }
            m.stats.stencilMissing = true;
            if (write) {
                m.stats.skipped += static_cast<std::uint32_t>(batched);
                continue;
            }
        }
        gl::ProgramKind kind = gl::ProgramKind::Color;
        glm::vec4 uniformColor = color;
        if (write) {
            kind =
                target.samples > 1 ? gl::ProgramKind::MaskCoverage : gl::ProgramKind::MaskDiscard;
        } else if (ids) {
            kind = gl::ProgramKind::Ids;
            for (int c = 0; c < 3; ++c) {
                const auto b = static_cast<std::uint8_t>((cmd.id >> (8 * c)) & 0xffu);
                uniformColor[c] = target.srgb ? srgbToLinear(b) : static_cast<float>(b) / 255.0f;
            }
            uniformColor.a = 1.0f;
        } else if (encode) {
            kind = gl::ProgramKind::ColorEncode;
        } else if (m.gammaSpace && !target.srgb) {
            // Texels and blending stay encoded here: the linear tint is encoded to match (a
            // product of encoded values is nearly the encoded product), as the clear colour is.
            const float a = uniformColor.a;
            for (int c = 0; c < 3; ++c) {
                uniformColor[c] = a > 0 ? linearToSrgb(uniformColor[c] / a) * a : 0.0f;
            }
        } else if (m.gammaSpace) {
            // Encoded texels into a framebuffer that encodes on write: decode them first (they
            // came out encoded twice, far too light).
            kind = gl::ProgramKind::ColorDecode;
        }
        if (hasStencil && (write || cmd.stencilTest != 0)) {
            glEnable(GL_STENCIL_TEST);
            if (write && cmd.stencilTest != 0) {
                // test -> write where both pass: invert exactly the bits that differ.
                glStencilFunc(GL_EQUAL, cmd.stencilTest, 0xff);
                glStencilOp(GL_KEEP, GL_KEEP, GL_INVERT);
                glStencilMask(static_cast<GLuint>(cmd.stencilTest ^ cmd.stencilWrite));
            } else if (write) {
                glStencilFunc(GL_ALWAYS, cmd.stencilWrite, 0xff);
                glStencilOp(GL_KEEP, GL_KEEP, GL_REPLACE);
                glStencilMask(0xff);
            } else {
                glStencilFunc(GL_EQUAL, cmd.stencilTest, 0xff);
                glStencilOp(GL_KEEP, GL_KEEP, GL_KEEP);
                glStencilMask(0);
            }
        } else {
            glDisable(GL_STENCIL_TEST);
        }
        if (write) {
            glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
            if (kind == gl::ProgramKind::MaskCoverage) {
                glEnable(GL_SAMPLE_ALPHA_TO_COVERAGE);
            }
        }
        const GLuint tex = m.listTextures[cmd.texture];
        if (tex != boundTexture) {
            glBindTexture(GL_TEXTURE_2D, tex);
            boundTexture = tex;
        }
        m.use(kind, list, cmd.transform, uniformColor);
        glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(count), GL_UNSIGNED_INT,
                       reinterpret_cast<const void*>(std::uintptr_t{cmd.firstIndex} * 4u));
        ++m.stats.drawCalls;
        m.stats.triangles += count / 3;
        if (write) {
            glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
            glDisable(GL_SAMPLE_ALPHA_TO_COVERAGE);
        }
    }
    glDisable(GL_STENCIL_TEST);
    glStencilMask(0xff);
    m.evictOverBudget();
    m.stats.residentBytes = m.resident;
    m.stats.residentTextures = m.textures.size();
    if (const GLenum err = glGetError(); err != GL_NO_ERROR) {
        return fail(Errc::DeviceError, std::string("renderer: ") + gl::errorName(err));
    }
    return {};
}

void Renderer::evict(std::uint64_t key) {
    auto it = impl_->textures.find(key);
    if (it != impl_->textures.end()) {
        impl_->resident -= it->second.bytes;
        impl_->textures.erase(it);
    }
}

void Renderer::refresh(std::uint64_t key) {
    auto it = impl_->textures.find(key);
    if (it != impl_->textures.end()) {
        it->second.stale = true;
    }
}

void Renderer::evictAll() {
    impl_->textures.clear();
    impl_->resident = 0;
}

const FrameStats& Renderer::stats() const {
    return impl_->stats;
}
const Capabilities& Renderer::capabilities() const {
    return impl_->caps;
}
bool Renderer::cached(std::uint64_t key) const {
    return impl_->textures.count(key) != 0;
}

}  // namespace puppet::render
