#include <algorithm>
#include <cmath>
#include <string>

#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>

#include <puppet/scene/Stage.hpp>

namespace puppet::scene {

namespace {

constexpr double kFloorExtent = 25.0;  // m, half side of the floor quad
constexpr double kFloorTile = 2.0;     // m per repeat of the floor texture
constexpr int kFloorSize = 256;        // px, power of two (tiles on OpenGL ES 2.0 too)
constexpr int kShadowSize = 64;

// Deterministic hash noise in [0, 1) (no <random>: identical on every platform).
float hash2(std::uint32_t x, std::uint32_t y, std::uint32_t seed) {
    std::uint32_t h = x * 0x8da6b343u ^ y * 0xd8163841u ^ seed * 0xcb1ab31fu;
    h ^= h >> 13;
    h *= 0x5bd1e995u;
    h ^= h >> 15;
    return static_cast<float>(h & 0xffffffu) / 16777216.0f;
}

// Smooth value noise with period `period` cells (tiles seamlessly).
float valueNoise(float x, float y, int period, std::uint32_t seed) {
    const float fx = std::floor(x), fy = std::floor(y);
    const float tx = x - fx, ty = y - fy;
    const float sx = tx * tx * (3 - 2 * tx), sy = ty * ty * (3 - 2 * ty);
    auto cell = [&](float cx, float cy) {
        const int ix = ((static_cast<int>(cx) % period) + period) % period;
        const int iy = ((static_cast<int>(cy) % period) + period) % period;
        return hash2(static_cast<std::uint32_t>(ix), static_cast<std::uint32_t>(iy), seed);
    };
    const float a = cell(fx, fy), b = cell(fx + 1, fy), c = cell(fx, fy + 1),
                d = cell(fx + 1, fy + 1);
    return (a + (b - a) * sx) * (1 - sy) + (c + (d - c) * sx) * sy;
}

std::uint8_t byte(float v) {
    return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
}

void put(std::vector<std::uint8_t>& px, int stride, int x, int y, float r, float g, float b,
         float a) {
    std::uint8_t* p = px.data() + static_cast<std::ptrdiff_t>(y) * stride + x * 4;
    p[0] = byte(b);
    p[1] = byte(g);
    p[2] = byte(r);
    p[3] = byte(a);
}

// A warm sky-to-haze gradient (sRGB), one column repeated: row 0 is the top of the screen.
void makeBackdrop(std::vector<std::uint8_t>& px, TextureRef& ref) {
    constexpr int w = 4, h = 256;
    px.assign(static_cast<std::size_t>(w * h * 4), 0);
    for (int y = 0; y < h; ++y) {
        const float t = static_cast<float>(y) / (h - 1);
        const float s = t * t * (3 - 2 * t);
        for (int x = 0; x < w; ++x) {
            put(px, w * 4, x, y, 158 + (244 - 158) * s, 196 + (232 - 196) * s,
                226 + (212 - 226) * s, 255);
        }
    }
    ref.width = w;
    ref.height = h;
    ref.stride = w * 4;
}

// Stage boards: a warm paper-wood tile with four planks, grain and soft seams (sRGB).
void makeFloor(std::vector<std::uint8_t>& px, TextureRef& ref) {
    constexpr int n = kFloorSize;
    px.assign(static_cast<std::size_t>(n * n * 4), 0);
    for (int y = 0; y < n; ++y) {
        for (int x = 0; x < n; ++x) {
            const int plank = y / (n / 4);
            const float grain = valueNoise(
                static_cast<float>(x) / 32.0f,
                static_cast<float>(y) / 2.5f + static_cast<float>(plank) * 7.0f, n / 32, 11u);
            const float fibre =
                hash2(static_cast<std::uint32_t>(x), static_cast<std::uint32_t>(y), 5u);
            const float tone = 0.9f + 0.1f * hash2(static_cast<std::uint32_t>(plank), 0u, 3u);
            const int inPlank = y % (n / 4);
            const float seam = (inPlank < 2) ? 0.72f : (inPlank < 4 ? 0.9f : 1.0f);
            const float k = tone * seam * (0.93f + 0.07f * grain) * (0.985f + 0.03f * fibre);
            put(px, n * 4, x, y, 226 * k, 196 * k, 152 * k, 255);
        }
    }
    ref.width = n;
    ref.height = n;
    ref.stride = n * 4;
    ref.repeat = true;
}

// A soft round blob: white, alpha falling smoothly to 0 at the rim (tinted black when drawn).
void makeShadow(std::vector<std::uint8_t>& px, TextureRef& ref) {
    constexpr int n = kShadowSize;
    px.assign(static_cast<std::size_t>(n * n * 4), 0);
    for (int y = 0; y < n; ++y) {
        for (int x = 0; x < n; ++x) {
            const float dx = (static_cast<float>(x) + 0.5f) / n * 2 - 1;
            const float dy = (static_cast<float>(y) + 0.5f) / n * 2 - 1;
            const float r2 = std::min(1.0f, dx * dx + dy * dy);
            const float a = std::pow(1.0f - r2, 2.2f);
            put(px, n * 4, x, y, 255, 255, 255, 255 * a);
        }
    }
    ref.width = n;
    ref.height = n;
    ref.stride = n * 4;
}

// Appends a quad (two triangles) and one command drawing it.
void appendQuad(DrawList& out, std::uint32_t texture, std::uint32_t transform, const Vertex (&v)[4],
                float opacity, const glm::vec4& tint) {
    const auto base = static_cast<std::uint32_t>(out.vertices.size());
    out.vertices.insert(out.vertices.end(), std::begin(v), std::end(v));
    const auto first = static_cast<std::uint32_t>(out.indices.size());
    for (std::uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) {
        out.indices.push_back(base + i);
    }
    DrawCmd cmd;
    cmd.texture = texture;
    cmd.transform = transform;
    cmd.firstIndex = first;
    cmd.indexCount = 6;
    cmd.opacity = opacity;
    cmd.tint = tint;
    out.commands.push_back(cmd);
}

glm::dvec3 groundUnit(const glm::dvec3& v, const glm::dvec3& fallback) {
    const glm::dvec3 g(v.x, 0.0, v.z);
    const double len = glm::length(g);
    return len > 1e-9 ? g / len : fallback;
}

}  // namespace

Stage::Stage(StageOptions options) : options_(std::move(options)) {
    const std::uint64_t key = newTextureKeys(3);
    backdrop_.ref.key = key;
    floor_.ref.key = key + 1;
    shadow_.ref.key = key + 2;
    makeBackdrop(backdrop_.pixels, backdrop_.ref);
    makeFloor(floor_.pixels, floor_.ref);
    makeShadow(shadow_.pixels, shadow_.ref);
    backdrop_.ref.pixels = backdrop_.pixels.data();
    floor_.ref.pixels = floor_.pixels.data();
    shadow_.ref.pixels = shadow_.pixels.data();
}

namespace {

// The stage's own quads: backdrop, floor, a page, a shadow per actor.
DrawSize stageSize(std::size_t actors) {
    DrawSize d;
    d.textures = 4 + actors;
    d.vertices = 4 * (3 + actors);
    d.indices = 6 * (3 + actors);
    d.transforms = 3 + actors;
    d.commands = 3 + actors;
    return d;
}

}  // namespace

void Stage::add(Actor& actor) {
    actors_.push_back(Slot{&actor, {}, 0, false, -1});
    order_.reserve(actors_.size());
    reserve_ = stageSize(actors_.size());
    for (const Slot& s : actors_) {
        reserve_ += s.actor->drawSize();
    }
}

void Stage::setCamera(CameraRig camera) {
    options_.camera = std::move(camera);
}

void Stage::remove(const Actor& actor) {
    std::erase_if(actors_, [&](const Slot& s) { return s.actor == &actor; });
}

glm::dvec3 Stage::spot(std::size_t i, std::size_t n) {
    const double x = (static_cast<double>(i) - (static_cast<double>(n) - 1.0) / 2.0) * 1.1;
    return {x, 0.0, -0.12 * x * x};
}

Status Stage::storyCamera(int width, int height) {
    // The page drawn (the first of an actor that has not failed) is the page framed; with
    // every actor failing, the first page keeps the camera where it was.
    const StoryPage* page = nullptr;
    for (int pass = 0; pass < 2 && page == nullptr; ++pass) {
        for (const Slot& s : actors_) {
            if ((pass == 1 || !s.failed) && (page = s.actor->storyPage()) != nullptr) {
                break;
            }
        }
    }
    if (page == nullptr) {
        return fail(Errc::InvalidArgument,
                    "story mode needs a character with a page (its rig has no background)");
    }
    const glm::dvec2 size = page->worldMax - page->worldMin;
    if (!(size.x > 0 && size.y > 0)) {
        return fail(Errc::InvalidArgument, "story page has an empty rectangle");
    }
    const double aspect = static_cast<double>(width) / height;
    const glm::dvec2 c = (page->worldMin + page->worldMax) * 0.5;
    camera_ = Camera{};
    camera_.target = {c.x, c.y, 0.0};
    camera_.position = {c.x, c.y, 50.0};
    camera_.orthoHeight = std::max(size.y, size.x / aspect);
    camera_.nearPlane = 1.0;
    camera_.farPlane = 200.0;
    return {};
}

Status Stage::frame(double seconds, int width, int height, DrawList& out) {
    out.clear();
    out.reserve(reserve_);  // allocates only while the list is smaller than the worst frame
    if (width <= 0 || height <= 0) {
        return fail(Errc::InvalidArgument, "stage: viewport " + std::to_string(width) + "x" +
                                               std::to_string(height) + " is empty");
    }
    if (!std::isfinite(seconds)) {
        return fail(Errc::InvalidArgument, "stage: time is not finite");
    }
    failures_.clear();
    glm::dvec3 mean(0.0);
    std::size_t placed = 0;
    for (Slot& s : actors_) {
        auto pose = s.actor->advance(seconds);
        s.failed = !pose;
        if (!pose) {
            if (!options_.skipFailingActors) {
                return tl::unexpected(pose.error());
            }
            failures_.push_back({s.actor, pose.error()});
            continue;
        }
        s.pose = *pose;
        mean += glm::dvec3(pose->root.x, 0.0, pose->root.z);
        ++placed;
    }
    if (placed > 0) {
        mean /= static_cast<double>(placed);
    }
    const double dt = seconds - lastSeconds_;
    if (!started_ || dt < 0 || dt > 1.0 || options_.followSeconds <= 0) {
        followed_ = mean;
    } else {
        followed_ += (mean - followed_) * (1.0 - std::exp(-dt / options_.followSeconds));
    }
    started_ = true;
    lastSeconds_ = seconds;

    const bool story = options_.mode == StageMode::Story;
    if (story) {
        if (auto st = storyCamera(width, height); !st) {
            return st;
        }
    } else {
        camera_ = options_.camera.at(seconds, followed_);
    }
    const double aspect = static_cast<double>(width) / height;
    context_.seconds = seconds;
    context_.mode = options_.mode;
    context_.camera = camera_;
    context_.viewProjection = glm::mat4(camera_.viewProjection(aspect));
    context_.width = width;
    context_.height = height;

    if (options_.transparent) {
        out.clearColor = glm::vec4(0.0f);
    } else if (story) {
        out.clearColor = options_.storySurround;
    } else {
        out.clearColor = glm::vec4(0.58f, 0.72f, 0.83f, 1.0f);
        appendBackdrop(out);
        if (options_.floor) {
            appendFloor(out);
        }
    }

    // Far to near along the camera's forward (insertion sort: few actors, no allocation).
    const glm::dvec3 fwd = camera_.forward();
    order_.clear();
    for (std::uint32_t i = 0; i < actors_.size(); ++i) {
        if (!actors_[i].failed) {
            actors_[i].depth = glm::dot(actors_[i].pose.root - camera_.position, fwd);
            order_.push_back(i);
        }
    }
    for (std::size_t i = 1; i < order_.size(); ++i) {
        const std::uint32_t v = order_[i];
        std::size_t j = i;
        while (j > 0 && actors_[order_[j - 1]].depth < actors_[v].depth) {
            order_[j] = order_[j - 1];
            --j;
        }
        order_[j] = v;
    }

    if (story) {
        for (const Slot& s : actors_) {
            if (const StoryPage* page = s.actor->storyPage(); page != nullptr && !s.failed) {
                if (!options_.transparent) {
                    appendPage(*page, out);
                }
                break;
            }
        }
    } else if (options_.shadows && !options_.transparent) {
        for (std::uint32_t i : order_) {
            const std::size_t before = out.commands.size();
            appendShadow(actors_[i], out);
            actors_[i].shadowCmd =
                out.commands.size() > before ? static_cast<std::int64_t>(before) : -1;
        }
    }
    for (std::uint32_t i : order_) {
        const std::size_t textures = out.textures.size(), vertices = out.vertices.size(),
                          indices = out.indices.size(), transforms = out.transforms.size(),
                          commands = out.commands.size();
        if (auto st = actors_[i].actor->append(context_, out); !st) {
            if (!options_.skipFailingActors) {
                return st;
            }
            // Shrinking never allocates: the actor's partial commands are gone.
            out.textures.resize(textures);
            out.vertices.resize(vertices);
            out.indices.resize(indices);
            out.transforms.resize(transforms);
            out.commands.resize(commands);
            if (actors_[i].shadowCmd >= 0) {  // no shadow without its character
                out.commands[static_cast<std::size_t>(actors_[i].shadowCmd)].visible = false;
            }
            actors_[i].failed = true;
            failures_.push_back({actors_[i].actor, st.error()});
        }
    }
    return {};
}

void Stage::appendBackdrop(DrawList& out) const {
    const std::uint32_t tex = out.addTexture(backdrop_.ref);
    const std::uint32_t xf = out.addTransform(glm::mat4(1.0f));  // model = clip space
    const Vertex v[4] = {{-1, 1, 0.5f, 0}, {1, 1, 0.5f, 0}, {1, -1, 0.5f, 1}, {-1, -1, 0.5f, 1}};
    appendQuad(out, tex, xf, v, 1.0f, glm::vec4(1.0f));
}

void Stage::appendFloor(DrawList& out) const {
    const std::uint32_t tex = out.addTexture(floor_.ref);
    // Model (x, y) is the floor point (x, 0, y) in the world.
    glm::mat4 model(0.0f);
    model[0] = glm::vec4(1, 0, 0, 0);
    model[1] = glm::vec4(0, 0, 1, 0);
    model[3] = glm::vec4(0, 0, 0, 1);
    const std::uint32_t xf = out.addTransform(context_.viewProjection * model);
    const auto e = static_cast<float>(kFloorExtent);
    const auto r = static_cast<float>(kFloorExtent / kFloorTile);
    const Vertex v[4] = {{-e, -e, -r, -r}, {e, -e, r, -r}, {e, e, r, r}, {-e, e, -r, r}};
    appendQuad(out, tex, xf, v, 1.0f, glm::vec4(1.0f));
}

void Stage::appendShadow(const Slot& slot, DrawList& out) const {
    const double h = slot.pose.height > 0 ? slot.pose.height : 1.0;
    const double fade = std::clamp(1.0 - slot.pose.lift / (0.6 * h), 0.0, 1.0);
    if (fade <= 0.0) {
        return;
    }
    const glm::dvec3 right = groundUnit(camera_.right(), {1, 0, 0});
    const glm::dvec3 fwd = groundUnit(camera_.forward(), {0, 0, -1});
    const double grow = 1.0 + 0.3 * (1.0 - fade);
    const glm::dvec3 a = right * (0.3 * h * grow);
    const glm::dvec3 b = fwd * (0.12 * h * grow);
    const glm::dvec3 c(slot.pose.root.x, 0.0, slot.pose.root.z);
    // Model (x, y) in [-1, 1]^2 is the point c + x a + y b on the floor.
    glm::mat4 model(0.0f);
    model[0] = glm::vec4(glm::vec3(a), 0);
    model[1] = glm::vec4(glm::vec3(b), 0);
    model[3] = glm::vec4(glm::vec3(c), 1);
    const std::uint32_t tex = out.addTexture(shadow_.ref);
    const std::uint32_t xf = out.addTransform(context_.viewProjection * model);
    const Vertex v[4] = {{-1, -1, 0, 1}, {1, -1, 1, 1}, {1, 1, 1, 0}, {-1, 1, 0, 0}};
    appendQuad(out, tex, xf, v, static_cast<float>(0.45 * fade), glm::vec4(0, 0, 0, 1));
}

void Stage::appendPage(const StoryPage& page, DrawList& out) const {
    const std::uint32_t tex = out.addTexture(page.texture);
    const std::uint32_t xf = out.addTransform(context_.viewProjection);
    const auto x0 = static_cast<float>(page.worldMin.x), x1 = static_cast<float>(page.worldMax.x);
    const auto y0 = static_cast<float>(page.worldMin.y), y1 = static_cast<float>(page.worldMax.y);
    const Vertex v[4] = {{x0, y1, 0, 0}, {x1, y1, 1, 0}, {x1, y0, 1, 1}, {x0, y0, 0, 1}};
    appendQuad(out, tex, xf, v, 1.0f, glm::vec4(1.0f));
}

}  // namespace puppet::scene
