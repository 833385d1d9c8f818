// The renderer's behaviour on hand-built draw lists, on Mesa's software renderer (headless).

#include <cmath>

#include <GLES3/gl3.h>
#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <puppet/render/Color.hpp>
#include <puppet/render/Renderer.hpp>
#include <puppet/testing/Allocations.hpp>

#include "RenderHarness.hpp"

namespace puppet::testing {
namespace {

using scene::DrawList;

constexpr int W = 128, H = 96;

Canvas::Options opts(int samples = 4) {
    Canvas::Options o;
    o.width = W;
    o.height = H;
    o.samples = samples;
    return o;
}

// A list on a white page with pixel coordinates as model space.
DrawList pageList() {
    DrawList list;
    list.clearColor = {1, 1, 1, 1};
    list.addTransform(pixelTransform(W, H));
    return list;
}

bool near(const glm::ivec4& a, const glm::ivec4& b, int tol) {
    for (int c = 0; c < 4; ++c) {
        if (std::abs(a[c] - b[c]) > tol) {
            return false;
        }
    }
    return true;
}

std::string str(const glm::ivec4& v) {
    std::string s;
    s += '(';
    for (int c = 0; c < 4; ++c) {
        s += std::to_string(v[c]);
        s += c < 3 ? ", " : ")";
    }
    return s;
}

#define EXPECT_PIXEL(canvas, x, y, expected, tol)          \
    EXPECT_PRED3(near, (canvas).at(x, y), (expected), tol) \
        << "pixel (" << (x) << ", " << (y) << ") is " << str((canvas).at(x, y))

TEST(Renderer, ClearsToTheListColourInLinearLight) {
    PUPPET_REQUIRE_CANVAS(canvas, opts());
    DrawList list = pageList();
    list.clearColor = {0.2f, 0.4f, 0.6f, 1.0f};
    ASSERT_TRUE(canvas.draw(list));
    const glm::ivec4 expected(render::linearToSrgb8(0.2f), render::linearToSrgb8(0.4f),
                              render::linearToSrgb8(0.6f), 255);
    EXPECT_PIXEL(canvas, 5, 5, expected, 1);
    EXPECT_PIXEL(canvas, W - 1, H - 1, expected, 1);
}

TEST(Renderer, OpaqueTextureKeepsItsSrgbColourAndPlacement) {
    PUPPET_REQUIRE_CANVAS(canvas, opts());
    auto tex = solidTexture(8, 8, 200, 100, 50);
    DrawList list = pageList();
    const auto t = list.addTexture(tex.ref);
    addQuad(list, t, 0, 16, 8, 48, 40);
    ASSERT_TRUE(canvas.draw(list));
    EXPECT_PIXEL(canvas, 30, 20, glm::ivec4(200, 100, 50, 255), 1);
    EXPECT_PIXEL(canvas, 17, 9, glm::ivec4(200, 100, 50, 255), 1);    // just inside
    EXPECT_PIXEL(canvas, 14, 20, glm::ivec4(255, 255, 255, 255), 0);  // left of it, y down:
    EXPECT_PIXEL(canvas, 30, 42, glm::ivec4(255, 255, 255, 255), 0);  // rows are top-down
}

TEST(Renderer, BlendsPremultipliedAlphaInLinearLight) {
    PUPPET_REQUIRE_CANVAS(canvas, opts());
    auto tex = solidTexture(4, 4, 255, 0, 0, 128);  // half-transparent red over white
    DrawList list = pageList();
    addQuad(list, list.addTexture(tex.ref), 0, 0, 0, W, H);
    ASSERT_TRUE(canvas.draw(list));
    const float a = 128.0f / 255.0f;
    const int gb = render::linearToSrgb8(1.0f - a);  // ~188; blending sRGB values gives ~127
    EXPECT_PIXEL(canvas, 64, 48, glm::ivec4(255, gb, gb, 255), 2);
    EXPECT_GT(canvas.at(64, 48).g, 170) << "blending happened on encoded values";
}

TEST(Renderer, TintAndOpacityMultiplyThePremultipliedTexel) {
    PUPPET_REQUIRE_CANVAS(canvas, opts());
    auto tex = solidTexture(4, 4, 255, 255, 255);
    DrawList list = pageList();
    list.clearColor = {0, 0, 0, 1};
    const auto c = addQuad(list, list.addTexture(tex.ref), 0, 0, 0, W, H);
    list.commands[c].tint = {0.5f, 0.25f, 1.0f, 1.0f};
    list.commands[c].opacity = 0.5f;
    ASSERT_TRUE(canvas.draw(list));
    // Over black: colour = tint * opacity (linear).
    EXPECT_PIXEL(canvas, 10, 10,
                 glm::ivec4(render::linearToSrgb8(0.25f), render::linearToSrgb8(0.125f),
                            render::linearToSrgb8(0.5f), 255),
                 2);
}

TEST(Renderer, DrawsCommandsInListOrder) {
    PUPPET_REQUIRE_CANVAS(canvas, opts());
    auto red = solidTexture(4, 4, 255, 0, 0);
    auto blue = solidTexture(4, 4, 0, 0, 255);
    for (bool redFirst : {true, false}) {
        DrawList list = pageList();
        const auto r = list.addTexture(red.ref), b = list.addTexture(blue.ref);
        addQuad(list, redFirst ? r : b, 0, 10, 10, 70, 70);
        addQuad(list, redFirst ? b : r, 0, 40, 20, 100, 80);
        ASSERT_TRUE(canvas.draw(list));
        const glm::ivec4 top = redFirst ? glm::ivec4(0, 0, 255, 255) : glm::ivec4(255, 0, 0, 255);
        EXPECT_PIXEL(canvas, 55, 45, top, 1) << (redFirst ? "red first" : "blue first");
    }
}

TEST(Renderer, StencilClipsAnEnclosedPartToItsParent) {
    PUPPET_REQUIRE_CANVAS(canvas, opts());
    auto parent = discTexture(64, 40, 160, 40);   // a green disc
    auto part = solidTexture(4, 4, 220, 30, 30);  // a red square half outside it
    DrawList list = pageList();
    const auto p = list.addTexture(parent.ref), q = list.addTexture(part.ref);
    addQuad(list, p, 0, 16, 16, 80, 80);  // disc centre (48, 48), radius 31
    const auto mask = addQuad(list, p, 0, 16, 16, 80, 80);
    list.commands[mask].stencilWrite = 1;
    const auto clipped = addQuad(list, q, 0, 56, 30, 110, 66);
    list.commands[clipped].stencilTest = 1;
    ASSERT_TRUE(canvas.draw(list));
    EXPECT_PIXEL(canvas, 62, 48, glm::ivec4(220, 30, 30, 255), 1);     // inside both
    EXPECT_PIXEL(canvas, 100, 48, glm::ivec4(255, 255, 255, 255), 0);  // part outside parent
    EXPECT_PIXEL(canvas, 30, 48, glm::ivec4(40, 160, 40, 255), 1);     // parent, no part
    // Verifier: no red pixel anywhere outside the disc.
    for (int y = 0; y < H; ++y) {
        for (int x = 0; x < W; ++x) {
            const double d = std::hypot(x + 0.5 - 48, y + 0.5 - 48);
            if (d > 32.5) {
                const glm::ivec4 px = canvas.at(x, y);
                EXPECT_FALSE(px.r > px.g + 40)
                    << "part pixel outside its parent at " << x << "," << y;
            }
        }
    }
}

TEST(Renderer, StencilWritesDrawNoColour) {
    PUPPET_REQUIRE_CANVAS(canvas, opts());
    auto disc = discTexture(32, 0, 0, 0);
    DrawList list = pageList();
    const auto c = addQuad(list, list.addTexture(disc.ref), 0, 0, 0, W, H);
    list.commands[c].stencilWrite = 3;
    ASSERT_TRUE(canvas.draw(list));
    EXPECT_PIXEL(canvas, 64, 48, glm::ivec4(255, 255, 255, 255), 0);
}

TEST(Renderer, NestedEnclosuresIntersectAndClearStencilResets) {
    PUPPET_REQUIRE_CANVAS(canvas, opts(0));
    auto solid = solidTexture(4, 4, 0, 0, 0);
    auto blue = solidTexture(4, 4, 0, 0, 255);
    DrawList list = pageList();
    const auto s = list.addTexture(solid.ref), b = list.addTexture(blue.ref);
    const auto a = addQuad(list, s, 0, 0, 0, 64, 96);  // region 1: left half
    list.commands[a].stencilWrite = 1;
    const auto n = addQuad(list, s, 0, 32, 0, 128, 48);  // region 2: top right, inside 1 only
    list.commands[n].stencilWrite = 2;
    list.commands[n].stencilTest = 1;
    const auto part = addQuad(list, b, 0, 0, 0, W, H);
    list.commands[part].stencilTest = 2;
    ASSERT_TRUE(canvas.draw(list));
    EXPECT_PIXEL(canvas, 48, 24, glm::ivec4(0, 0, 255, 255), 0);      // in 1 and 2
    EXPECT_PIXEL(canvas, 16, 24, glm::ivec4(255, 255, 255, 255), 0);  // 1 only
    EXPECT_PIXEL(canvas, 96, 24, glm::ivec4(255, 255, 255, 255), 0);  // 2's quad outside 1
    EXPECT_PIXEL(canvas, 48, 72, glm::ivec4(255, 255, 255, 255), 0);

    const auto again = addQuad(list, b, 0, 0, 0, W, H);  // after a stencil clear: nothing passes
    list.commands[again].stencilTest = 2;
    list.commands[again].clearStencil = true;
    list.commands[again].tint = {1, 0, 0, 1};
    ASSERT_TRUE(canvas.draw(list));
    EXPECT_PIXEL(canvas, 48, 24, glm::ivec4(0, 0, 255, 255), 0);
    EXPECT_EQ(canvas.renderer().stats().stencilClears, 1u);
}

TEST(Renderer, AHiddenPartsReferenceCostsNoStencilClear) {
    // A back view hides the enclosed parts: their references clear nothing, and the clear a
    // hidden reference asked for still happens before the next stencil user that is drawn.
    PUPPET_REQUIRE_CANVAS(canvas, opts(0));
    auto solid = solidTexture(4, 4, 0, 0, 0);
    auto blue = solidTexture(4, 4, 0, 0, 255);
    DrawList list = pageList();
    const auto s = list.addTexture(solid.ref), b = list.addTexture(blue.ref);
    const auto left = addQuad(list, s, 0, 0, 0, 64, 96);  // a drawn reference: the left half
    list.commands[left].stencilWrite = 1;
    list.commands[left].clearStencil = true;
    for (int k = 0; k < 3; ++k) {  // three hidden parts and their references
        const auto ref = addQuad(list, s, 0, 64, 0, 128, 96);
        list.commands[ref].stencilWrite = 1;
        list.commands[ref].clearStencil = true;
        list.commands[ref].visible = false;
        const auto part = addQuad(list, b, 0, 0, 0, W, H);
        list.commands[part].stencilTest = 1;
        list.commands[part].visible = false;
    }
    const auto top = addQuad(list, s, 0, 0, 0, W, 48);  // the next drawn reference: the top
    list.commands[top].stencilWrite = 1;
    const auto part = addQuad(list, b, 0, 0, 0, W, H);
    list.commands[part].stencilTest = 1;
    ASSERT_TRUE(canvas.draw(list));
    EXPECT_EQ(canvas.renderer().stats().stencilClears, 2u) << "the drawn reference's, and one "
                                                              "for the hidden ones before 'top'";
    EXPECT_PIXEL(canvas, 96, 24, glm::ivec4(0, 0, 255, 255), 0);      // in 'top'
    EXPECT_PIXEL(canvas, 16, 72, glm::ivec4(255, 255, 255, 255), 0);  // 'left' was cleared
}

TEST(Renderer, SkipsHiddenCommands) {
    PUPPET_REQUIRE_CANVAS(canvas, opts());
    auto red = solidTexture(4, 4, 255, 0, 0);
    DrawList list = pageList();
    const auto c = addQuad(list, list.addTexture(red.ref), 0, 0, 0, W, H);
    list.commands[c].visible = false;
    ASSERT_TRUE(canvas.draw(list));
    EXPECT_PIXEL(canvas, 64, 48, glm::ivec4(255, 255, 255, 255), 0);
    EXPECT_EQ(canvas.renderer().stats().skipped, 1u);
    EXPECT_EQ(canvas.renderer().stats().drawCalls, 0u);
}

TEST(Renderer, UploadsEachTextureOnceAndEvictsLeastRecentlyUsed) {
    display::HeadlessConfig unused;
    (void)unused;
    PUPPET_REQUIRE_CANVAS(canvas, opts());
    auto a = solidTexture(64, 64, 255, 0, 0);
    auto b = solidTexture(64, 64, 0, 255, 0);
    DrawList list = pageList();
    addQuad(list, list.addTexture(a.ref), 0, 0, 0, 64, 96);
    addQuad(list, list.addTexture(b.ref), 0, 64, 0, 128, 96);
    ASSERT_TRUE(canvas.draw(list));
    EXPECT_EQ(canvas.renderer().stats().uploads, 2u);
    ASSERT_TRUE(canvas.draw(list));
    EXPECT_EQ(canvas.renderer().stats().uploads, 0u) << "cached by key";
    // The cache reads pixels only at upload: changing them without a new key changes nothing.
    std::fill(a.pixels.begin(), a.pixels.end(), std::uint8_t{0});
    ASSERT_TRUE(canvas.draw(list));
    EXPECT_PIXEL(canvas, 32, 48, glm::ivec4(255, 0, 0, 255), 1);
    canvas.renderer().evict(a.ref.key);
    EXPECT_FALSE(canvas.renderer().cached(a.ref.key));
    ASSERT_TRUE(canvas.draw(list));
    EXPECT_EQ(canvas.renderer().stats().uploads, 1u);
    EXPECT_PIXEL(canvas, 32, 48, glm::ivec4(255, 255, 255, 255), 0)
        << "re-uploaded after eviction: now transparent";
}

TEST(Renderer, RefreshUploadsChangedPixelsIntoTheSameTexture) {
    // A camera preview: same key, same size, new pixels every frame.
    PUPPET_REQUIRE_CANVAS(canvas, opts());
    auto a = solidTexture(64, 64, 255, 0, 0);
    DrawList list = pageList();
    addQuad(list, list.addTexture(a.ref), 0, 0, 0, 64, 96);
    ASSERT_TRUE(canvas.draw(list));
    EXPECT_PIXEL(canvas, 32, 48, glm::ivec4(255, 0, 0, 255), 1);
    for (std::size_t i = 0; i < a.pixels.size(); i += 4) {  // BGRA: now blue
        a.pixels[i] = 255;
        a.pixels[i + 2] = 0;
    }
    canvas.renderer().refresh(a.ref.key);
    ASSERT_TRUE(canvas.draw(list));
    EXPECT_EQ(canvas.renderer().stats().uploads, 1u);
    EXPECT_PIXEL(canvas, 32, 48, glm::ivec4(0, 0, 255, 255), 1) << "the new pixels are shown";
    ASSERT_TRUE(canvas.draw(list));
    EXPECT_EQ(canvas.renderer().stats().uploads, 0u) << "refreshed once, then cached again";
    canvas.renderer().refresh(0xdeadbeefULL);  // not cached: nothing happens
    ASSERT_TRUE(canvas.draw(list));
    EXPECT_EQ(canvas.renderer().stats().uploads, 0u);
}

TEST(Renderer, KeepsResidentTexturesWithinTheBudget) {
    PUPPET_REQUIRE_CANVAS(canvas, opts());
    ASSERT_TRUE(canvas.display().makeCurrent());
    render::RendererOptions small;
    small.textureBudgetBytes = 64 * 64 * 4 * 2;  // two 64x64 textures without mipmaps
    small.mipmaps = false;
    auto r = render::Renderer::create(small);
    ASSERT_TRUE(r) << r.error().message;
    std::vector<OwnedTexture> textures;
    for (int i = 0; i < 4; ++i) {
        textures.push_back(solidTexture(64, 64, static_cast<std::uint8_t>(60 * i), 0, 0));
    }
    render::RenderTarget target;
    target.width = W;
    target.height = H;
    for (int i = 0; i < 4; ++i) {
        ASSERT_TRUE(canvas.display().beginFrame());
        DrawList list = pageList();
        addQuad(list, list.addTexture(textures[static_cast<std::size_t>(i)].ref), 0, 0, 0, W, H);
        ASSERT_TRUE((*r)->draw(list, target));
        EXPECT_LE((*r)->stats().residentBytes, small.textureBudgetBytes);
    }
    EXPECT_FALSE((*r)->cached(textures[0].ref.key)) << "oldest evicted";
    EXPECT_FALSE((*r)->cached(textures[1].ref.key));
    EXPECT_TRUE((*r)->cached(textures[2].ref.key));
    EXPECT_TRUE((*r)->cached(textures[3].ref.key));
    r->reset();
}

TEST(Renderer, MergesCompatibleCommandsIntoOneDrawCall) {
    PUPPET_REQUIRE_CANVAS(canvas, opts());
    auto red = solidTexture(4, 4, 255, 0, 0);
    auto blue = solidTexture(4, 4, 0, 0, 255);
    DrawList list = pageList();
    const auto r = list.addTexture(red.ref), b = list.addTexture(blue.ref);
    for (int i = 0; i < 10; ++i) {
        addQuad(list, r, 0, static_cast<float>(i * 12), 0, static_cast<float>(i * 12 + 10), 10);
    }
    ASSERT_TRUE(canvas.draw(list));
    EXPECT_EQ(canvas.renderer().stats().drawCalls, 1u);
    EXPECT_EQ(canvas.renderer().stats().triangles, 20u);
    for (std::size_t i = 0; i < list.commands.size(); i += 2) {
        list.commands[i].texture = b;
    }
    ASSERT_TRUE(canvas.draw(list));
    EXPECT_EQ(canvas.renderer().stats().drawCalls, 10u);
    EXPECT_PIXEL(canvas, 5, 5, glm::ivec4(0, 0, 255, 255), 1);
    EXPECT_PIXEL(canvas, 17, 5, glm::ivec4(255, 0, 0, 255), 1);
}

TEST(Renderer, RefusesInvalidListsWithAMessage) {
    PUPPET_REQUIRE_CANVAS(canvas, opts());
    auto red = solidTexture(4, 4, 255, 0, 0);
    DrawList list = pageList();
    addQuad(list, list.addTexture(red.ref), 0, 0, 0, 10, 10);
    list.indices[2] = 99;
    auto st = canvas.draw(list);
    ASSERT_FALSE(st);
    EXPECT_NE(st.error().message.find("vertex 99"), std::string::npos) << st.error().message;
    list.indices[2] = 2;
    list.commands[0].texture = 7;
    EXPECT_FALSE(canvas.draw(list));
}

// Fraction of pixels on the edge of a rotated square that are neither page nor square.
double edgeBlend(Canvas& canvas) {
    auto black = solidTexture(4, 4, 0, 0, 0);
    DrawList list = pageList();
    const glm::mat4 rot = pixelTransform(W, H) * glm::translate(glm::mat4(1), {64, 48, 0}) *
                          glm::rotate(glm::mat4(1), 0.5f, {0, 0, 1});
    list.transforms[0] = rot;
    addQuad(list, list.addTexture(black.ref), 0, -30, -30, 30, 30);
    EXPECT_TRUE(canvas.draw(list));
    int mixed = 0, total = 0;
    for (int y = 0; y < H; ++y) {
        for (int x = 0; x < W; ++x) {
            const int v = canvas.at(x, y).r;
            total += v < 255 ? 1 : 0;
            mixed += v > 8 && v < 247 ? 1 : 0;
        }
    }
    return static_cast<double>(mixed) / total;
}

TEST(Renderer, AntiAliasesGeometricEdgesWithMultisampling) {
    PUPPET_REQUIRE_CANVAS(smooth, opts(4));
    ASSERT_GT(smooth.display().samples(), 1) << "llvmpipe offers 4x MSAA";
    const double soft = edgeBlend(smooth);
    PUPPET_REQUIRE_CANVAS(hard, opts(0));
    const double aliased = edgeBlend(hard);
    EXPECT_GT(soft, 0.03) << "edge pixels should be partly covered";
    EXPECT_LT(aliased, soft / 10);
}

TEST(Renderer, StencilClipEdgesAreSmoothWithMultisampling) {
    PUPPET_REQUIRE_CANVAS(canvas, opts(4));
    auto disc = discTexture(128, 0, 0, 0);
    auto black = solidTexture(4, 4, 0, 0, 0);
    DrawList list = pageList();
    const auto mask = addQuad(list, list.addTexture(disc.ref), 0, 8, 0, 104, 96);
    list.commands[mask].stencilWrite = 1;
    const auto part = addQuad(list, list.addTexture(black.ref), 0, 0, 0, W, H);
    list.commands[part].stencilTest = 1;
    ASSERT_TRUE(canvas.draw(list));
    int mixed = 0;
    for (int x = 0; x < W; ++x) {
        for (int y = 0; y < H; ++y) {
            const int v = canvas.at(x, y).r;
            mixed += v > 20 && v < 235 ? 1 : 0;
        }
    }
    EXPECT_GT(mixed, 60) << "the clip edge should have partly covered pixels (alpha to coverage)";
}

TEST(Renderer, IdRenderWritesEachCommandsId) {
    PUPPET_REQUIRE_CANVAS(canvas, opts(0));
    auto disc = discTexture(32, 1, 2, 3);
    DrawList list = pageList();
    const auto t = list.addTexture(disc.ref);
    list.commands.reserve(2);
    const auto a = addQuad(list, t, 0, 0, 0, 64, 64);
    const auto b = addQuad(list, t, 0, 32, 32, 96, 96);
    list.commands[a].id = 0x030201;
    list.commands[b].id = 0x00ab07;
    list.commands[b].opacity = 0.1f;  // ids ignore opacity
    ASSERT_TRUE(canvas.draw(list, render::Shading::Ids));
    EXPECT_PIXEL(canvas, 20, 32, glm::ivec4(1, 2, 3, 255), 0);
    EXPECT_PIXEL(canvas, 70, 64, glm::ivec4(7, 0xab, 0, 255), 0);
    EXPECT_PIXEL(canvas, 2, 2, glm::ivec4(0, 0, 0, 0), 0) << "outside the disc: no id";
}

TEST(Renderer, RotatedDisplayShowsThePictureTurnedClockwise) {
    auto red = solidTexture(4, 4, 255, 0, 0);
    auto blue = solidTexture(4, 4, 0, 0, 255);
    auto scene = [&](int w, int h) {
        DrawList list;
        list.addTransform(pixelTransform(w, h));
        addQuad(list, list.addTexture(red.ref), 0, 0, 0, 40, 20);
        addQuad(list, list.addTexture(blue.ref), 0, 100, 70, 128, 96);
        return list;
    };
    Canvas::Options o = opts(0);
    PUPPET_REQUIRE_CANVAS(upright, o);
    ASSERT_TRUE(upright.draw(scene(W, H)));
    o.width = H;  // physical panel 96 x 128, logical 128 x 96
    o.height = W;
    o.rotation = display::Rotation::R90;
    PUPPET_REQUIRE_CANVAS(turned, o);
    ASSERT_EQ(turned.width(), W);
    ASSERT_EQ(turned.height(), H);
    ASSERT_TRUE(turned.draw(scene(W, H)));
    cv::Mat a(H, W, CV_8UC4, const_cast<std::uint8_t*>(upright.image().rgba.data()));
    cv::Mat b(W, H, CV_8UC4, const_cast<std::uint8_t*>(turned.image().rgba.data()));
    cv::Mat expected;
    cv::rotate(a, expected, cv::ROTATE_90_CLOCKWISE);
    EXPECT_EQ(cv::norm(expected, b, cv::NORM_INF), 0.0);
}

TEST(Renderer, Es2PathDrawsTheSameScene) {
    // Mesa answers an ES 2.0 request with a 3.2 context: the display and the renderer are told
    // to keep to ES 2.0 (formats, uploads, no sRGB textures, gamma-space blending).
    Canvas::Options o = opts(0);
    o.glesMajor = 2;
    o.emulateGles2 = true;
    PUPPET_REQUIRE_CANVAS(canvas, o);
    EXPECT_EQ(canvas.renderer().capabilities().glesMajor, 2);
    EXPECT_FALSE(canvas.renderer().capabilities().srgbTextures);
    auto red = solidTexture(4, 4, 255, 0, 0);
    auto disc = discTexture(64, 40, 160, 40);
    DrawList list = pageList();
    const auto d = list.addTexture(disc.ref);
    addQuad(list, d, 0, 16, 16, 80, 80);
    const auto m = addQuad(list, d, 0, 16, 16, 80, 80);
    list.commands[m].stencilWrite = 1;
    const auto p = addQuad(list, list.addTexture(red.ref), 0, 56, 30, 110, 66);
    list.commands[p].stencilTest = 1;
    ASSERT_TRUE(canvas.draw(list));
    EXPECT_PIXEL(canvas, 62, 48, glm::ivec4(255, 0, 0, 255), 1);
    EXPECT_PIXEL(canvas, 100, 48, glm::ivec4(255, 255, 255, 255), 0);
    EXPECT_PIXEL(canvas, 30, 48, glm::ivec4(40, 160, 40, 255), 2);
    // A tint (linear) on a white texel: mid grey in linear light is 188 encoded, as on ES 3;
    // multiplied into the encoded texel unencoded it came out 128 (the UI's colours far too dark).
    auto white = solidTexture(4, 4, 255, 255, 255);
    DrawList tinted = pageList();
    const auto t = addQuad(tinted, tinted.addTexture(white.ref), 0, 0, 0, 40, 40);
    tinted.commands[t].tint = {0.5f, 0.5f, 0.5f, 1.0f};
    ASSERT_TRUE(canvas.draw(tinted));
    EXPECT_PIXEL(canvas, 20, 20,
                 glm::ivec4(render::linearToSrgb8(0.5f), render::linearToSrgb8(0.5f),
                            render::linearToSrgb8(0.5f), 255),
                 2);
}

TEST(Renderer, NoSrgbTexturesIntoAnSrgbFramebufferAreDecodedOnce) {
    // An ES 2.0 renderer (encoded texels) drawing into a framebuffer that encodes on write, as a
    // KMS surface with EGL_KHR_gl_colorspace on an ES 2.0 context: the texel was encoded twice,
    // (200, 100, 50) came out (229, 168, 122).
    Canvas::Options o = opts(0);
    o.emulateGles2 = true;
    o.srgb = true;
    PUPPET_REQUIRE_CANVAS(canvas, o);
    ASSERT_FALSE(canvas.renderer().capabilities().srgbTextures);
    auto tex = solidTexture(4, 4, 200, 100, 50);
    auto white = solidTexture(4, 4, 255, 255, 255);
    DrawList list = pageList();
    addQuad(list, list.addTexture(tex.ref), 0, 0, 0, 64, 96);
    const auto t = addQuad(list, list.addTexture(white.ref), 0, 64, 0, 128, 96);
    list.commands[t].tint = {0.5f, 0.5f, 0.5f, 1.0f};
    ASSERT_TRUE(canvas.draw(list));
    EXPECT_PIXEL(canvas, 20, 20, glm::ivec4(200, 100, 50, 255), 2);
    EXPECT_PIXEL(canvas, 90, 20,
                 glm::ivec4(render::linearToSrgb8(0.5f), render::linearToSrgb8(0.5f),
                            render::linearToSrgb8(0.5f), 255),
                 2);
}

TEST(Renderer, AnErrorLeftByOtherCodeIsNotTheRenderers) {
    // GL keeps an error flag until it is read: one left by other code made the renderer's
    // setup fail, and the next frame drop a texture it had just uploaded.
    PUPPET_REQUIRE_CANVAS(canvas, opts(0));
    glEnable(0x1234);  // GL_INVALID_ENUM, set and left
    auto tex = solidTexture(4, 4, 200, 100, 50);
    DrawList list = pageList();
    addQuad(list, list.addTexture(tex.ref), 0, 0, 0, 64, 96);
    const auto st = canvas.draw(list);
    ASSERT_TRUE(st) << st.error().message;
    EXPECT_PIXEL(canvas, 20, 20, glm::ivec4(200, 100, 50, 255), 1);
    glEnable(0x1234);
    auto r = render::Renderer::create();
    EXPECT_TRUE(r) << r.error().message;
}

TEST(Renderer, NonSrgbTargetEncodesInTheShader) {
    Canvas::Options o = opts(0);
    o.srgb = false;
    PUPPET_REQUIRE_CANVAS(canvas, o);
    auto tex = solidTexture(4, 4, 200, 100, 50);
    DrawList list = pageList();
    list.clearColor = {0.2f, 0.4f, 0.6f, 1.0f};
    addQuad(list, list.addTexture(tex.ref), 0, 0, 0, 64, 96);
    ASSERT_TRUE(canvas.draw(list));
    EXPECT_PIXEL(canvas, 20, 20, glm::ivec4(200, 100, 50, 255), 1);
    EXPECT_PIXEL(canvas, 100, 20,
                 glm::ivec4(render::linearToSrgb8(0.2f), render::linearToSrgb8(0.4f),
                            render::linearToSrgb8(0.6f), 255),
                 1);
}

// GL texture names alive in the current context (the first 256).
std::size_t liveTextures() {
    std::size_t n = 0;
    for (GLuint name = 1; name < 256; ++name) {
        n += glIsTexture(name) == GL_TRUE ? 1u : 0u;
    }
    return n;
}

TEST(Renderer, AnAbandonedRendererLetsGoOfItsObjectsWithoutAGlCall) {
    // The kiosk abandons its renderer when the display can no longer make its context current:
    // glDelete* then would go to no context (or another one).
    PUPPET_REQUIRE_CANVAS(canvas, opts());
    auto a = solidTexture(8, 8, 200, 100, 50);
    auto b = solidTexture(8, 8, 50, 100, 200);
    DrawList list = pageList();
    addQuad(list, list.addTexture(a.ref), 0, 16, 8, 48, 40);
    addQuad(list, list.addTexture(b.ref), 0, 60, 8, 90, 40);
    ASSERT_TRUE(canvas.draw(list));
    const std::size_t drawn = liveTextures();
    canvas.renderer().evict(a.ref.key);
    ASSERT_EQ(liveTextures(), drawn - 1) << "evict deletes the GPU texture (the count sees it)";
    canvas.renderer().abandon();
    EXPECT_FALSE(canvas.renderer().cached(b.ref.key));
    EXPECT_EQ(liveTextures(), drawn - 1) << "b's texture was let go of, not deleted";
    const auto refused = canvas.draw(list);
    ASSERT_FALSE(refused);
    EXPECT_NE(refused.error().message.find("abandoned"), std::string::npos);
}

TEST(Renderer, DrawAllocatesNothingOnceWarm) {
    PUPPET_REQUIRE_CANVAS(canvas, opts());
    auto a = solidTexture(16, 16, 255, 0, 0);
    auto b = discTexture(16, 0, 0, 255);
    DrawList list = pageList();
    const auto ta = list.addTexture(a.ref), tb = list.addTexture(b.ref);
    for (int i = 0; i < 20; ++i) {
        const auto c = addQuad(list, i % 2 ? ta : tb, 0, static_cast<float>(i * 5), 0,
                               static_cast<float>(i * 5 + 20), 50);
        list.commands[c].stencilWrite = i % 5 == 0 ? 1 : 0;
        list.commands[c].stencilTest = i % 5 == 1 ? 1 : 0;
    }
    ASSERT_TRUE(canvas.draw(list));
    ASSERT_TRUE(canvas.draw(list));
    auto frame = canvas.display().beginFrame();
    ASSERT_TRUE(frame);
    render::RenderTarget target;
    target.width = W;
    target.height = H;
    target.samples = frame->samples;
    std::size_t allocations = 0;
    {
        CountAllocations count;
        for (int i = 0; i < 5; ++i) {
            ASSERT_TRUE(canvas.renderer().draw(list, target));
        }
        allocations = count.count();
    }
    EXPECT_EQ(allocations, 0u);
}

}  // namespace
}  // namespace puppet::testing
