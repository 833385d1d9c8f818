// What each state draws. Layout is in logical display px, scaled from the shorter side, so the
// same screens fit the 800x480 panel and a 1920x1080 monitor. Nothing here allocates once the
// draw list has grown to the largest screen.

#include <algorithm>
#include <cmath>
#include <numbers>

#include <puppet/base/Log.hpp>

#include "KioskImpl.hpp"

namespace puppet::firmware {

namespace {

constexpr float kTau = 2.0f * std::numbers::pi_v<float>;

float ease(float t) {
    t = std::clamp(t, 0.0f, 1.0f);
    return t * t * (3 - 2 * t);
}

const glm::vec4 kWhite = tint(255, 255, 255);
const glm::vec4 kInk = tint(43, 45, 66);

}  // namespace

glm::vec4 Kiosk::Impl::buttonTint(Button b, float alpha) const {
    const char* nm = b == Button::Play ? "play" : b == Button::Next ? "next" : "turn";
    std::array<std::uint8_t, 3> rgb = b == Button::Play ? std::array<std::uint8_t, 3>{52, 178, 74}
                                      : b == Button::Next
                                          ? std::array<std::uint8_t, 3>{47, 125, 225}
                                          : std::array<std::uint8_t, 3>{244, 163, 0};
    for (const auto& bs : opt.board.buttons.buttons) {
        if (bs.name == nm) {
            parseColor(bs.color, rgb);
        }
    }
    return tint(rgb[0], rgb[1], rgb[2], alpha);
}

void Kiosk::Impl::drawButtonHint(Button b, glm::vec2 c, float r, double t, bool pulse) {
    const PictureBook& pb = *pictures;
    const float s = pulse ? 1.0f + 0.07f * std::sin(static_cast<float>(t) * kTau * 1.1f) : 1.0f;
    const float rr = r * s;
    painter.quad(pb.icon(Icon::Disc), {c.x - rr * 1.08f, c.y - rr * 1.02f, rr * 2.16f, rr * 2.16f},
                 tint(0, 0, 0, 0.25f));
    painter.quad(pb.icon(Icon::Disc), {c.x - rr, c.y - rr, 2 * rr, 2 * rr}, buttonTint(b));
    painter.quad(pb.icon(Icon::Ring), {c.x - rr, c.y - rr, 2 * rr, 2 * rr},
                 tint(255, 255, 255, 0.5f));
    const Icon icon = b == Button::Play ? Icon::Play : b == Button::Next ? Icon::Next : Icon::Turn;
    painter.quad(pb.icon(icon), {c.x - rr * 0.6f, c.y - rr * 0.6f, rr * 1.2f, rr * 1.2f}, kWhite);
}

void Kiosk::Impl::drawCountdown(glm::vec2 c, float r, double fraction) {
    // Twelve dots around the button; the ones left are the time left.
    const int left = static_cast<int>(std::ceil(std::clamp(fraction, 0.0, 1.0) * 12));
    for (int i = 0; i < 12; ++i) {
        const float a = -kTau / 4 + kTau * static_cast<float>(i) / 12;
        const glm::vec2 p = c + glm::vec2(std::cos(a), std::sin(a)) * r;
        const float d = r * 0.09f;
        painter.quad(pictures->icon(Icon::Disc), {p.x - d, p.y - d, 2 * d, 2 * d},
                     i < left ? kWhite : tint(255, 255, 255, 0.25f));
    }
}

void Kiosk::Impl::drawPreview(const Rect& area, bool outline) {
    if (!havePreview || preview.pixels.empty()) {
        return;
    }
    const Rect r = painter.fit(preview.ref, area, kWhite);
    if (!outline || !page.page || page.width <= 0) {
        return;
    }
    const float sx = r.w / static_cast<float>(page.width),
                sy = r.h / static_cast<float>(page.height);
    glm::vec2 c[4];
    for (std::size_t i = 0; i < 4; ++i) {
        c[i] = {r.x + page.corners[i].x * sx, r.y + page.corners[i].y * sy};
    }
    const glm::vec4 col =
        page.ink && !page.cutOff ? buttonTint(Button::Play) : tint(255, 255, 255, 0.9f);
    painter.outline(pictures->icon(Icon::White), c, std::max(3.0f, r.h * 0.012f), col);
}

void Kiosk::Impl::drawAttract(float w, float h) {
    const double t = seconds();
    const float u = std::min(w, h) / 480.0f;
    const PictureBook& pb = *pictures;
    // The hint, in the bottom-right corner (the characters dance in the middle), one loop every
    // 5 s: a sheet slides under the camera, a hand presses the big green button, stars fly and
    // the little figure on the sheet jumps for joy.
    const float phase = static_cast<float>(std::fmod(t, 5.0));
    const glm::vec2 bc{w - 84 * u, h - 84 * u};
    const glm::vec2 cam{w - 250 * u, h - 170 * u};
    const glm::vec4 shadow = tint(0, 0, 0, 0.25f);
    // The camera, looking down, and its field of view on the table.
    painter.quad(pb.icon(Icon::Camera),
                 {cam.x - 32 * u + 2 * u, cam.y - 28 * u + 3 * u, 64 * u, 56 * u}, shadow);
    painter.quad(pb.icon(Icon::Camera), {cam.x - 32 * u, cam.y - 28 * u, 64 * u, 56 * u}, kInk);
    painter.quad(pb.icon(Icon::White), {cam.x - 44 * u, cam.y + 96 * u, 88 * u, 4 * u},
                 tint(43, 45, 66, 0.35f));
    // The sheet slides in from the left.
    const float slide = ease(phase / 1.5f);
    const glm::vec2 sheet{cam.x - 150 * u + slide * 150 * u, cam.y + 62 * u};
    const float jump = phase > 3.0f ? std::abs(std::sin((phase - 3.0f) * 6.0f)) * 10 * u : 0.0f;
    painter.quad(pb.icon(Icon::Sheet),
                 {sheet.x - 30 * u + 3 * u, sheet.y - 36 * u + 3 * u, 60 * u, 70 * u}, shadow);
    painter.quad(pb.icon(Icon::Sheet), {sheet.x - 30 * u, sheet.y - 36 * u - jump, 60 * u, 70 * u},
                 kWhite);
    // The hand comes to the button and presses it.
    const bool pressed = phase > 2.5f && phase < 3.0f;
    drawButtonHint(Button::Play, bc, (pressed ? 40.0f : 46.0f) * u, t, !pressed);
    if (phase > 1.5f && phase < 3.3f) {
        const float k = ease((phase - 1.5f) / 1.0f);
        const glm::vec2 hand = bc + glm::vec2(-130 * u + k * 70 * u, 0);
        // Mirrored: the finger points right, at the button.
        painter.quad(pb.icon(Icon::Hand),
                     {hand.x - 30 * u + 2 * u, hand.y - 30 * u + 3 * u, 60 * u, 60 * u}, shadow,
                     {1, 0, 0, 1});
        painter.quad(pb.icon(Icon::Hand), {hand.x - 30 * u, hand.y - 30 * u, 60 * u, 60 * u},
                     kWhite, {1, 0, 0, 1});
    }
    if (phase > 2.5f) {
        const float k = std::min(1.0f, (phase - 2.5f) / 0.5f);
        painter.quad(
            pb.icon(Icon::Ring),
            {bc.x - 46 * u * (1 + k), bc.y - 46 * u * (1 + k), 92 * u * (1 + k), 92 * u * (1 + k)},
            tint(255, 255, 255, 0.6f * (1 - k)));
    }
    if (phase > 3.0f) {
        for (int i = 0; i < 5; ++i) {
            const float a = kTau * (0.55f + 0.09f * static_cast<float>(i));
            const float r = (50 + 60 * ease((phase - 3.0f) / 1.2f)) * u;
            const glm::vec2 p = bc + glm::vec2(std::cos(a), std::sin(a)) * r;
            const float st = 18 * u;
            painter.quad(pb.icon(Icon::Star), {p.x - st / 2, p.y - st / 2, st, st},
                         i % 2 ? buttonTint(Button::Turn) : buttonTint(Button::Next));
        }
    }
    if (!cameraConnected) {
        painter.quad(pb.icon(Icon::Camera), {w - 70 * u, 14 * u, 52 * u, 48 * u},
                     tint(200, 60, 50, 0.9f));
        painter.quad(pb.icon(Icon::Cross), {w - 64 * u, 16 * u, 40 * u, 40 * u}, kWhite);
    }
}

void Kiosk::Impl::drawScan(float w, float h) {
    const double t = seconds();
    const float u = static_cast<float>(std::min(w, h)) / 480.0f;
    const PictureBook& pb = *pictures;
    drawPreview({0, 0, static_cast<float>(w), static_cast<float>(h)}, true);
    if (!page.page) {
        // No sheet yet: one slides in under the camera, again and again.
        const float k = ease(static_cast<float>(std::fmod(t, 2.4)) / 1.6f);
        painter.quad(pb.icon(Icon::Sheet),
                     {w * 0.5f - 60 * u + (1 - k) * -w * 0.3f, h * 0.5f - 70 * u, 120 * u, 140 * u},
                     tint(255, 255, 255, 0.85f * k));
    }
    const glm::vec2 bc{w - 70 * u, h - 70 * u};
    drawButtonHint(Button::Play, bc, 46 * u, t, true);
    // The ring runs down only where the photo will be taken by itself (never for a page
    // running out of the frame: it ran out, and then nothing happened).
    if (page.page && page.ink && !page.cutOff && opt.board.kiosk.autoCapture) {
        const double held =
            std::chrono::duration<double, std::milli>(now() - std::max(steadySince, stateSince))
                .count();
        drawCountdown(bc, 60 * u, 1.0 - std::clamp(held / opt.board.kiosk.steadyMs, 0.0, 1.0));
    }
}

void Kiosk::Impl::drawUnderstanding(float w, float h) {
    const double t = seconds();
    const float u = static_cast<float>(std::min(w, h)) / 480.0f;
    const PictureBook& pb = *pictures;
    const Rect area{w * 0.18f, h * 0.08f, w * 0.64f, h * 0.72f};
    Rect photo = area;
    if (!frozen.pixels.empty()) {
        photo = painter.fit(frozen.ref, area, tint(255, 255, 255, 0.9f));
        // A band of light sweeps across the drawing: it is being looked at.
        const float k = static_cast<float>(std::fmod(t * 0.8, 1.0));
        const float bx = photo.x + photo.w * k;
        painter.quad(pb.icon(Icon::White), {bx - 10 * u, photo.y, 20 * u, photo.h},
                     tint(255, 255, 255, 0.55f));
        painter.quad(pb.icon(Icon::White), {bx - 26 * u, photo.y, 52 * u, photo.h},
                     tint(255, 255, 255, 0.18f));
    }
    // Dots chasing round, and stars for each stage done.
    const glm::vec2 c{w * 0.5f, h * 0.88f};
    for (int i = 0; i < 8; ++i) {
        const float a = kTau * static_cast<float>(i) / 8 + static_cast<float>(t) * 3.0f;
        const float d = (4 + 3 * static_cast<float>(i) / 8) * u;
        const glm::vec2 p = c + glm::vec2(std::cos(a), std::sin(a)) * 22.0f * u;
        painter.quad(pb.icon(Icon::Disc), {p.x - d, p.y - d, 2 * d, 2 * d},
                     buttonTint(i % 3 == 0   ? Button::Play
                                : i % 3 == 1 ? Button::Next
                                             : Button::Turn));
    }
    const int done = progress->load();
    for (int i = 0; i < 2; ++i) {
        const float x = c.x + (i == 0 ? -70.0f : 70.0f) * u;
        painter.quad(pb.icon(Icon::Star), {x - 14 * u, c.y - 14 * u, 28 * u, 28 * u},
                     i < done ? buttonTint(Button::Turn) : tint(255, 255, 255, 0.3f));
    }
}

void Kiosk::Impl::drawShow(float w, float h) {
    const double t = seconds();
    const float u = static_cast<float>(std::min(w, h)) / 480.0f;
    const float r = static_cast<float>(h) * 0.11f;
    // The two small buttons, in the colours of the real ones: turn on the left, next on the right.
    drawButtonHint(Button::Turn, {r * 1.3f, h - r * 1.3f}, r * 0.7f, t, false);
    drawButtonHint(Button::Next, {w - r * 1.3f, h - r * 1.3f}, r * 0.7f, t, false);
    if (!saveError.empty()) {
        painter.quad(pictures->icon(Icon::Trash), {w - 50 * u, 12 * u, 36 * u, 36 * u},
                     tint(200, 60, 50, 0.8f));
    }
}

void Kiosk::Impl::drawProblem(float w, float h) {
    const double t = seconds();
    const float u = static_cast<float>(std::min(w, h)) / 480.0f;
    const Rect area{w * 0.1f, h * 0.04f, w * 0.8f, h * 0.7f};
    painter.fit(pictures->problem(problem), area, kWhite);
    const glm::vec2 bc{w * 0.5f, h * 0.86f};
    const bool waitCamera = problem == ProblemKind::CameraGone && !cameraConnected;
    if (!waitCamera) {
        drawButtonHint(Button::Play, bc, 40 * u, t, true);
    } else {
        // Waiting for the camera: a gentle spinner instead of a button that would do nothing.
        for (int i = 0; i < 8; ++i) {
            const float a = kTau * static_cast<float>(i) / 8 + static_cast<float>(t) * 2.0f;
            const glm::vec2 p = bc + glm::vec2(std::cos(a), std::sin(a)) * 24.0f * u;
            painter.quad(pictures->icon(Icon::Disc), {p.x - 5 * u, p.y - 5 * u, 10 * u, 10 * u},
                         tint(255, 255, 255, 0.3f + 0.7f * static_cast<float>(i) / 8));
        }
    }
    const double shown =
        std::chrono::duration<double, std::milli>(now() - std::max(lastInput, stateSince)).count();
    drawCountdown(bc, 54 * u, 1.0 - shown / opt.board.kiosk.problemTimeoutMs);
}

Status Kiosk::Impl::draw(const display::Frame& f) {
    fellBack = false;
    const int w = f.width, h = f.height;
    const double st = seconds() - stageTime0;
    const bool stageState = state == State::Attract || state == State::Show;
    if (stageState && stage) {
        if (auto s = stage->frame(st, w, h, list); !s) {
            if (stageStreak.failed(now())) {
                log::error("stage", s.error().message + " (" + stageStreak.tally(now()) + ")");
            }
            list.clear();
        } else if (const std::uint64_t n = stageStreak.ended(); n > 0) {
            log::info("stage", "the stage is drawn again after " + std::to_string(n) +
                                   " frames that failed");
        }
        if (stageKeys.empty() && !stageStreak.failing()) {
            // The stage's own textures (backdrop, floor, shadow) come first in its list.
            const std::size_t n =
                std::min<std::size_t>(list.textures.size(), actors.empty() ? 2 : 3);
            for (std::size_t i = 0; i < n; ++i) {
                stageKeys.push_back(list.textures[i].key);
            }
        }
    } else {
        list.clear();
        list.clearColor = state == State::Problem || state == State::Understanding
                              ? tint(74, 92, 140)
                          : state == State::Staff ? tint(40, 44, 52)
                                                  : tint(30, 32, 38);
    }
    painter.begin(list, w, h);
    const float fw = static_cast<float>(w), fh = static_cast<float>(h);
    switch (state) {
        case State::Attract:
            drawAttract(fw, fh);
            break;
        case State::Scan:
        case State::Capture:
            drawScan(fw, fh);
            break;
        case State::Understanding:
            drawUnderstanding(fw, fh);
            break;
        case State::Check:
            drawCheck(fw, fh);
            break;
        case State::Show:
            drawShow(fw, fh);
            break;
        case State::Problem:
            drawProblem(fw, fh);
            break;
        case State::Staff:
            drawStaff(fw, fh);
            break;
    }
    if (state == State::Capture) {
        // The camera's flash.
        const float k =
            static_cast<float>(std::chrono::duration<double>(now() - stateSince).count());
        painter.quad(pictures->icon(Icon::White), {0, 0, fw, fh},
                     tint(255, 255, 255, std::max(0.0f, 0.8f - 3.0f * k)));
    }
    if (!f.drawable) {
        return {};
    }
    if (!renderer) {
        // Nothing reaches the screen: a failure, not a frame shown (the watchdog must see it).
        return fail(Errc::DeviceError, "no renderer: " + rendererError);
    }
    for (OwnedTexture* o : {&preview, &frozen, &check.drawing, &staff.text}) {
        if (o->dirty) {
            renderer->refresh(o->ref.key);  // in place: a camera preview allocates nothing
            o->dirty = false;
        }
    }
    render::RenderTarget target;
    target.width = f.framebufferWidth;
    target.height = f.framebufferHeight;
    target.clipTransform = f.clipTransform;
    target.srgb = f.srgb;
    target.samples = f.samples;
    target.stencilBits = f.stencilBits;
    auto drawn = renderer->draw(list, target);
    if (drawn) {
        if (const std::uint64_t n = drawStreak.ended(); n > 0) {
            log::info("render", "frames are drawn again after " + std::to_string(n) +
                                    " that the renderer refused");
        }
        return drawn;
    }
    drawError = drawn.error().message;
    if (drawStreak.failed(now())) {
        log::error("render", "the frame could not be drawn: " + drawError + " (" +
                                 drawStreak.tally(now()) + "); the problem picture instead");
    }
    fellBack = true;
    return drawFallback(f, target);
}

Status Kiosk::Impl::drawFallback(const display::Frame& f, const render::RenderTarget& target) {
    // What the framebuffer holds after a refused draw is undefined: the child sees the
    // friendly "something went wrong" picture on the problem screen's blue instead.
    const float w = static_cast<float>(f.width), h = static_cast<float>(f.height);
    list.clear();
    list.clearColor = tint(74, 92, 140);
    painter.begin(list, f.width, f.height);
    painter.fit(pictures->problem(ProblemKind::Internal), {w * 0.1f, h * 0.04f, w * 0.8f, h * 0.7f},
                kWhite);
    return renderer->draw(list, target);
}

}  // namespace puppet::firmware
