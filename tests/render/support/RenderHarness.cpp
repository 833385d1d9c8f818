#include "RenderHarness.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include <glm/gtc/matrix_transform.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/testing/TestData.hpp>

namespace puppet::testing {

Result<std::unique_ptr<Canvas>> Canvas::open(const Options& options) {
    display::HeadlessConfig config;
    config.size = {options.width, options.height};
    config.samples = options.samples;
    config.glesMajor = options.glesMajor;
    config.srgb = options.srgb;
    config.rotation = options.rotation;
    auto d = display::HeadlessDisplay::open(config);
    if (!d) {
        return tl::unexpected(d.error());
    }
    std::unique_ptr<Canvas> c(new Canvas());
    c->display_ = std::move(*d);
    if (auto st = c->display_->makeCurrent(); !st) {
        return tl::unexpected(st.error());
    }
    render::RendererOptions ro;
    ro.emulateGles2 = options.emulateGles2;
    auto r = render::Renderer::create(ro);
    if (!r) {
        return tl::unexpected(r.error());
    }
    c->renderer_ = std::move(*r);
    return c;
}

Canvas::~Canvas() {
    if (display_) {
        (void)display_->makeCurrent();  // the renderer's GL objects go with this context
    }
    renderer_.reset();
}

Status Canvas::draw(const scene::DrawList& list, render::Shading shading) {
    auto frame = display_->beginFrame();
    if (!frame) {
        return tl::unexpected(frame.error());
    }
    render::RenderTarget target;
    target.width = frame->framebufferWidth;
    target.height = frame->framebufferHeight;
    target.clipTransform = frame->clipTransform;
    target.srgb = frame->srgb;
    target.samples = frame->samples;
    target.stencilBits = frame->stencilBits;
    if (auto st = renderer_->draw(list, target, shading); !st) {
        return st;
    }
    if (auto st = display_->present(); !st) {
        return st;
    }
    return display_->read(image_);
}

glm::ivec4 Canvas::at(int x, int y) const {
    const std::uint8_t* p =
        image_.rgba.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(image_.width) +
                              static_cast<std::size_t>(x)) *
                                 4;
    return {p[0], p[1], p[2], p[3]};
}

namespace {

OwnedTexture make(int w, int h) {
    OwnedTexture t;
    t.pixels.assign(static_cast<std::size_t>(w * h * 4), 0);
    t.ref.key = scene::newTextureKeys();
    t.ref.width = w;
    t.ref.height = h;
    t.ref.stride = w * 4;
    return t;
}

void set(OwnedTexture& t, int x, int y, int r, int g, int b, int a) {
    std::uint8_t* p = t.pixels.data() + (y * t.ref.width + x) * 4;
    p[0] = static_cast<std::uint8_t>(b);
    p[1] = static_cast<std::uint8_t>(g);
    p[2] = static_cast<std::uint8_t>(r);
    p[3] = static_cast<std::uint8_t>(a);
}

}  // namespace

OwnedTexture solidTexture(int w, int h, std::uint8_t r, std::uint8_t g, std::uint8_t b,
                          std::uint8_t a) {
    OwnedTexture t = make(w, h);
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            set(t, x, y, r, g, b, a);
        }
    }
    t.ref.pixels = t.pixels.data();
    return t;
}

OwnedTexture discTexture(int size, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
    OwnedTexture t = make(size, size);
    const double c = size / 2.0, radius = size / 2.0 - 1.0;
    for (int y = 0; y < size; ++y) {
        for (int x = 0; x < size; ++x) {
            const double d = std::hypot(x + 0.5 - c, y + 0.5 - c);
            const double a = std::clamp(radius - d + 0.5, 0.0, 1.0);
            set(t, x, y, r, g, b, static_cast<int>(std::lround(a * 255)));
        }
    }
    t.ref.pixels = t.pixels.data();
    return t;
}

OwnedTexture splitTexture(int w, int h, glm::ivec3 left, glm::ivec3 right) {
    OwnedTexture t = make(w, h);
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            const glm::ivec3 c = x < w / 2 ? left : right;
            set(t, x, y, c.r, c.g, c.b, 255);
        }
    }
    t.ref.pixels = t.pixels.data();
    return t;
}

glm::mat4 pixelTransform(int width, int height) {
    return glm::ortho(0.0f, static_cast<float>(width), static_cast<float>(height), 0.0f, -1.0f,
                      1.0f);
}

std::size_t addQuad(scene::DrawList& list, std::uint32_t texture, std::uint32_t transform, float x0,
                    float y0, float x1, float y1) {
    const auto base = static_cast<std::uint32_t>(list.vertices.size());
    list.vertices.push_back({x0, y0, 0, 0});
    list.vertices.push_back({x1, y0, 1, 0});
    list.vertices.push_back({x1, y1, 1, 1});
    list.vertices.push_back({x0, y1, 0, 1});
    scene::DrawCmd cmd;
    cmd.texture = texture;
    cmd.transform = transform;
    cmd.firstIndex = static_cast<std::uint32_t>(list.indices.size());
    cmd.indexCount = 6;
    for (std::uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) {
        list.indices.push_back(base + i);
    }
    list.commands.push_back(cmd);
    return list.commands.size() - 1;
}

Status writePng(const std::filesystem::path& file, const display::Image& image) {
    cv::Mat rgba(image.height, image.width, CV_8UC4, const_cast<std::uint8_t*>(image.rgba.data()));
    cv::Mat bgra;
    cv::cvtColor(rgba, bgra, cv::COLOR_RGBA2BGRA);
    if (!cv::imwrite(file.string(), bgra)) {
        return fail(Errc::IoError, "cannot write " + file.string());
    }
    return {};
}

Result<display::Image> readPng(const std::filesystem::path& file) {
    cv::Mat bgra = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
    if (bgra.empty()) {
        return fail(Errc::NotFound, "cannot read " + file.string());
    }
    if (bgra.channels() == 3) {
        cv::cvtColor(bgra, bgra, cv::COLOR_BGR2BGRA);
    }
    cv::Mat rgba;
    cv::cvtColor(bgra, rgba, cv::COLOR_BGRA2RGBA);
    display::Image out;
    out.width = rgba.cols;
    out.height = rgba.rows;
    out.rgba.assign(rgba.data, rgba.data + rgba.total() * 4);
    return out;
}

::testing::AssertionResult matchesGolden(const std::string& name, const display::Image& image,
                                         Tolerance tol) {
    const auto golden = sourceDir() / "tests" / "render" / "golden" / (name + ".png");
    const char* update = std::getenv("PUPPET_UPDATE_GOLDEN");
    if (update != nullptr && std::string(update) == "1") {
        if (auto st = writePng(golden, image); !st) {
            return ::testing::AssertionFailure() << st.error().message;
        }
        return ::testing::AssertionSuccess() << "golden rewritten: " << golden;
    }
    auto expected = readPng(golden);
    if (!expected) {
        (void)writePng(name + ".actual.png", image);
        return ::testing::AssertionFailure()
               << "no golden " << golden << " (wrote " << name
               << ".actual.png; look at it, then run with PUPPET_UPDATE_GOLDEN=1)";
    }
    if (expected->width != image.width || expected->height != image.height) {
        return ::testing::AssertionFailure()
               << name << ": size " << image.width << "x" << image.height << " vs golden "
               << expected->width << "x" << expected->height;
    }
    display::Image diff = image;
    std::size_t bad = 0;
    int worst = 0;
    const std::size_t n =
        static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height);
    for (std::size_t i = 0; i < n; ++i) {
        int d = 0;
        for (int c = 0; c < 4; ++c) {
            d = std::max(d, std::abs(int{image.rgba[i * 4 + static_cast<std::size_t>(c)]} -
                                     int{expected->rgba[i * 4 + static_cast<std::size_t>(c)]}));
        }
        worst = std::max(worst, d);
        bad += d > tol.channel ? 1u : 0u;
        const auto v = static_cast<std::uint8_t>(std::min(255, d * 4));
        diff.rgba[i * 4 + 0] = v;
        diff.rgba[i * 4 + 1] = d > tol.channel ? 0 : v;
        diff.rgba[i * 4 + 2] = d > tol.channel ? 0 : v;
        diff.rgba[i * 4 + 3] = 255;
    }
    const double fraction = static_cast<double>(bad) / static_cast<double>(n);
    if (fraction > tol.badFraction || worst > tol.hardLimit) {
        (void)writePng(name + ".actual.png", image);
        (void)writePng(name + ".diff.png", diff);
        return ::testing::AssertionFailure()
               << name << ": " << bad << " pixels (" << fraction * 100 << "%) differ by more than "
               << tol.channel << ", worst " << worst << "; see " << name << ".actual.png and "
               << name << ".diff.png in " << std::filesystem::current_path().string();
    }
    return ::testing::AssertionSuccess();
}

}  // namespace puppet::testing
