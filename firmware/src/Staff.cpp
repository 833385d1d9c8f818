// The hidden staff screen (next + turn held 3 s, or a 3 s press in the top-left corner): choose
// the clip set, clear the gallery (tap twice), calibrate the touchscreen (four targets), frame
// the camera (the live picture with the page outline), read the log and the versions. Words are
// fine here: it is for adults. Any tap on a sub-view returns to the tiles; it leaves by itself
// after two minutes.

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include <puppet/base/Log.hpp>
#include <puppet/drivers/FileSystem.hpp>

#include "KioskImpl.hpp"

namespace puppet::firmware {

namespace {

const glm::vec4 kWhite = tint(255, 255, 255);

constexpr std::array<std::array<double, 2>, 4> kTargets{
    {{0.1, 0.12}, {0.9, 0.12}, {0.9, 0.88}, {0.1, 0.88}}};

std::filesystem::path correctionFile(const BoardConfig& b) {
    const std::filesystem::path g(b.storage.gallery);
    return (g.has_parent_path() ? g.parent_path() : g) / "touch-correction.txt";
}

// A staff correction of the touchscreen: screen px to screen px, x' = m0 x + m1 y + m2,
// y' = m3 x + m4 y + m5. Plausible: finite, neither folding nor squashing the screen (its area
// scale within 1/4..4) and shifting it by less than the screen's size.
bool plausibleCorrection(const std::array<double, 6>& m, double w, double h) {
    for (double v : m) {
        if (!std::isfinite(v)) {
            return false;
        }
    }
    const double det = m[0] * m[4] - m[1] * m[3];
    return det > 0.25 && det < 4.0 && std::abs(m[2]) < std::max(w, h) &&
           std::abs(m[5]) < std::max(w, h);
}

}  // namespace

std::array<Rect, 6> Kiosk::Impl::staffTiles() const {
    const float w = static_cast<float>(dev.display->width());
    const float h = static_cast<float>(dev.display->height());
    const float s = std::min(w / 4.2f, h / 3.4f);
    const float gx = (w - 3 * s) / 4, top = h * 0.06f;
    std::array<Rect, 6> r{};
    for (std::size_t i = 0; i < r.size(); ++i) {
        const std::size_t col = i % 3, row = i / 3;
        r[i] = {gx + static_cast<float>(col) * (s + gx),
                top + static_cast<float>(row) * (s * 1.08f), s, s};
    }
    return r;
}

void Kiosk::Impl::loadTouchCorrection() {
    const std::filesystem::path file = correctionFile(opt.board);
    std::ifstream in(file);
    if (!in) {
        return;  // never calibrated
    }
    std::array<double, 6> m{};
    for (double& v : m) {
        if (!(in >> v)) {
            log::warning("touch", file.string() + ": not six numbers; the calibration is ignored");
            return;
        }
    }
    if (!plausibleCorrection(m, dev.display->width(), dev.display->height())) {
        log::warning("touch", file.string() + ": an implausible calibration is ignored");
        return;
    }
    touchCorrection = m;
    log::info("touch", "staff calibration loaded from " + file.string());
}

void Kiosk::Impl::saveTouchCorrection() {
    const std::filesystem::path file = correctionFile(opt.board);
    std::ostringstream text;
    text.precision(17);
    for (double v : touchCorrection) {
        text << v << "\n";
    }
    // Written by the worker, like every gallery write: the file system object is not shared
    // between threads, and the frame loop does not wait for two fsyncs. A clean stop drains it.
    worker->submit(
        [this, file, t = text.str(), l = loop.get()] {
            std::unique_ptr<drivers::FileSystem> posix;
            drivers::FileSystem* fs = dev.galleryFs.get();
            if (fs == nullptr) {
                posix = drivers::makePosixFileSystem();
                fs = posix.get();
            }
            const auto r = drivers::writeFileAtomically(
                *fs, file.parent_path().string(), file.filename().string(), ".tmp-touch-correction",
                std::span(reinterpret_cast<const std::uint8_t*>(t.data()), t.size()));
            if (!r) {
                const std::string why = std::strerror(r.error());
                l->post([this, file, why] {
                    log::error("touch",
                               "cannot save the calibration to " + file.string() + ": " + why);
                    note("the touch calibration is used until a restart; it could not be saved");
                });
            }
        },
        [file](const std::string& what) {
            log::error("touch", "saving the calibration to " + file.string() + " threw: " + what);
        });
}

void Kiosk::Impl::renderStaffText() {
    const int w = dev.display->width(), h = dev.display->height();
    cv::Mat3b canvas(h, w, cv::Vec3b(52, 44, 40));
    std::vector<std::string> lines;
    lines.push_back("Paper Puppet " + std::string(PUPPET_FIRMWARE_VERSION) + "  board " +
                    opt.board.name);
    lines.push_back("display " + std::string(dev.display->name()) + " " + std::to_string(w) + "x" +
                    std::to_string(h) + "  camera " + std::string(dev.camera->backendName()) +
                    " (" + (cameraConnected ? "connected" : "NOT CONNECTED") + ")");
    // The camera and touchscreen as they are now: one found after the start names itself.
    lines.push_back("buttons " + std::string(dev.buttons->backendName()) + "  touch " +
                    std::string(dev.touch->backendName()) + "  gallery " + dev.galleryBackend +
                    " " + std::to_string(dev.gallery ? dev.gallery->size() : 0) + " entries at " +
                    opt.board.storage.gallery);
    lines.push_back("clip set " + clipSet + " (" + std::to_string(showClips.size()) +
                    " clips)  frames " + std::to_string(frameNo) + "  rss " +
                    std::to_string(memoryUse().rssKb / 1024) + " MB");
    if (staff.logs) {
        for (const auto& n : notes) {
            lines.push_back("! " + n);
        }
        lines.push_back("--- log ---");
        const std::size_t room =
            static_cast<std::size_t>(std::max(4, h / 18 - static_cast<int>(lines.size()) - 1));
        for (auto& l : recentLogLines(room)) {
            lines.push_back(l);
        }
    }
    const double scale = std::max(0.35, h / 1100.0);
    int y = 22;
    for (const auto& l : lines) {
        cv::putText(canvas, l.substr(0, 140), {10, y}, cv::FONT_HERSHEY_SIMPLEX, scale,
                    cv::Scalar(235, 235, 235), 1, cv::LINE_AA);
        y += static_cast<int>(36 * scale) + 4;
        if (y > h - 4) {
            break;
        }
    }
    cv::cvtColor(canvas, staff.text.pixels, cv::COLOR_BGR2BGRA);
    staff.text.bind();
}

void Kiosk::Impl::enterStaff(const std::string& how) {
    // Left from a show or the check screen, the child's character (and a helper's corrections)
    // is saved now: the staff screen goes back to the attract loop, never to that show.
    keepCurrent();
    OwnedTexture keep = std::move(staff.text);
    staff = StaffState{};
    staff.text = std::move(keep);
    clearStage();
    enter(State::Staff, how);
    renderStaffText();
}

void Kiosk::Impl::clearGallery() {
    if (!dev.gallery) {
        return;
    }
    drivers::Gallery* g = dev.gallery.get();
    for (auto& c : galleryChars) {
        retire(c);
    }
    galleryChars.clear();
    worker->submit([this, g, l = loop.get()] {
        std::size_t removed = 0;
        std::string why;
        std::vector<drivers::EntryId> ids;
        for (const auto& item : g->items()) {
            ids.push_back(item.id);
        }
        for (auto id : ids) {
            if (auto st = g->remove(id); st) {
                ++removed;
            } else if (why.empty()) {
                why = st.error().message;
            }
        }
        removed += g->removeUnread();  // a newer firmware's entries are children's drawings too
        l->post([this, removed, why] {
            note("staff cleared the gallery: " + std::to_string(removed) + " entries removed" +
                 (why.empty() ? "" : "; " + why));
            renderStaffText();
        });
    });
}

void Kiosk::Impl::staffActivate(int tile) {
    switch (tile) {
        case 0: {  // clip set
            const auto& names = clipSetNames();
            auto it = std::find(names.begin(), names.end(), clipSet);
            clipSet = it == names.end() || it + 1 == names.end() ? names.front() : *(it + 1);
            if (clips) {
                showClips = clips->set(clipSet);
            }
            note("staff chose the clip set " + clipSet + " (" + std::to_string(showClips.size()) +
                 " clips)");
            break;
        }
        case 1:  // clear the gallery: a tap arms it (the tile turns red), a hold clears
            if (!staff.confirmClear || now() - staff.clearArmedAt > kClearArm) {
                staff.confirmClear = true;  // a press while armed keeps the first arm's time
                staff.clearArmedAt = now();
            }
            return;
        case 2:
            staff.calibrating = true;
            staff.calibrationStep = 0;
            staff.calibrationPoints.clear();
            break;
        case 3:
            staff.framing = true;
            break;
        case 4:
            staff.logs = true;
            break;
        default:
            enter(State::Attract, "staff left");
            setAttractStage();
            return;
    }
    staff.confirmClear = false;
    renderStaffText();
}

bool Kiosk::Impl::staffClearHeld(Instant pressedAt) {
    // The children's characters go for good: a second tap (a child playing with the screen) is
    // not enough, the armed tile must be held, within kClearArm of the tap that armed it, by a
    // press that began after it (the hold that armed it does not count twice).
    if (!staff.confirmClear || pressedAt <= staff.clearArmedAt ||
        now() - staff.clearArmedAt > kClearArm) {
        staff.confirmClear = false;
        return false;
    }
    staff.confirmClear = false;
    clearGallery();
    return true;
}

void Kiosk::Impl::staffButton(Button b) {
    if (staff.framing || staff.logs || staff.calibrating) {
        staff.framing = staff.logs = staff.calibrating = false;
        renderStaffText();
        return;
    }
    if (b == Button::Next) {
        staff.focus = (staff.focus + 1) % 6;
    } else if (b == Button::Play) {
        staffActivate(staff.focus);
    } else if (b == Button::Turn) {
        staffActivate(5);
    }
}

void Kiosk::Impl::staffGesture(const drivers::Gesture& g) {
    if (g.kind == drivers::GestureKind::LongPress && !staff.framing && !staff.logs &&
        !staff.calibrating && staffTiles()[1].contains(g.x, g.y)) {
        (void)staffClearHeld(g.time - g.duration);
        renderStaffText();
        return;
    }
    if (g.kind != drivers::GestureKind::Tap) {
        return;
    }
    if (staff.calibrating) {
        // The raw touch (before the current correction) against the target.
        const auto& m = touchCorrection;
        const double det = m[0] * m[4] - m[1] * m[3];
        double rx = g.x, ry = g.y;
        if (std::abs(det) > 1e-9) {
            const double x = g.x - m[2], y = g.y - m[5];
            rx = (m[4] * x - m[1] * y) / det;
            ry = (-m[3] * x + m[0] * y) / det;
        }
        const double w = dev.display->width(), h = dev.display->height();
        const auto& tg = kTargets[static_cast<std::size_t>(staff.calibrationStep)];
        staff.calibrationPoints.push_back({rx, ry, tg[0] * w, tg[1] * h});
        if (++staff.calibrationStep == 4) {
            // Least squares: target = A raw + b.
            cv::Mat1d A(8, 6, 0.0), B(8, 1, 0.0);
            for (int i = 0; i < 4; ++i) {
                const auto& p = staff.calibrationPoints[static_cast<std::size_t>(i)];
                A(2 * i, 0) = p[0];
                A(2 * i, 1) = p[1];
                A(2 * i, 2) = 1;
                A(2 * i + 1, 3) = p[0];
                A(2 * i + 1, 4) = p[1];
                A(2 * i + 1, 5) = 1;
                B(2 * i) = p[2];
                B(2 * i + 1) = p[3];
            }
            cv::Mat1d x;
            std::array<double, 6> solution{};
            const bool solved = cv::solve(A, B, x, cv::DECOMP_SVD);
            for (int i = 0; solved && i < 6; ++i) {
                solution[static_cast<std::size_t>(i)] = x(i);
            }
            if (solved && plausibleCorrection(solution, w, h)) {
                touchCorrection = solution;
                saveTouchCorrection();
                note("staff calibrated the touchscreen");
            } else {
                // Four taps in one place (or a panel that is not answering) would send every
                // touch to one point, and no later calibration could be tapped.
                note("touch calibration refused: the four taps do not fit the targets");
            }
            staff.calibrating = false;
            renderStaffText();
        }
        return;
    }
    if (staff.framing || staff.logs) {
        staff.framing = staff.logs = false;
        renderStaffText();
        return;
    }
    const auto tiles = staffTiles();
    for (std::size_t i = 0; i < tiles.size(); ++i) {
        if (tiles[i].contains(g.x, g.y)) {
            staff.focus = static_cast<int>(i);
            staffActivate(static_cast<int>(i));
            return;
        }
    }
}

void Kiosk::Impl::drawStaff(float w, float h) {
    const PictureBook& pb = *pictures;
    const float u = static_cast<float>(std::min(w, h)) / 480.0f;
    if (staff.framing) {
        drawPreview({0, 0, static_cast<float>(w), static_cast<float>(h)}, true);
        const scene::TextureRef& white = pb.icon(Icon::White);
        for (float k : {1.0f / 3, 2.0f / 3}) {
            painter.line(white, {w * k, 0}, {w * k, h}, 1.5f * u, tint(255, 255, 255, 0.5f));
            painter.line(white, {0, h * k}, {w, h * k}, 1.5f * u, tint(255, 255, 255, 0.5f));
        }
        return;
    }
    if (staff.logs) {
        painter.quad(staff.text.ref, {0, 0, static_cast<float>(w), static_cast<float>(h)}, kWhite);
        return;
    }
    if (staff.calibrating) {
        const auto& tg = kTargets[static_cast<std::size_t>(staff.calibrationStep)];
        const float s = 48 * u;
        painter.quad(
            pb.icon(Icon::Crosshair),
            {static_cast<float>(tg[0] * w) - s / 2, static_cast<float>(tg[1] * h) - s / 2, s, s},
            tint(244, 163, 0));
        return;
    }
    const auto tiles = staffTiles();
    const Icon icons[6] = {Icon::Film,  Icon::Trash, Icon::Crosshair,
                           Icon::Frame, Icon::Lines, Icon::Back};
    for (std::size_t i = 0; i < 6; ++i) {
        const Rect& r = tiles[i];
        const bool focus = static_cast<int>(i) == staff.focus;
        painter.quad(pb.icon(Icon::White), r,
                     i == 1 && staff.confirmClear && now() - staff.clearArmedAt <= kClearArm
                         ? tint(200, 60, 50)
                     : focus ? tint(90, 100, 120)
                             : tint(64, 70, 84));
        painter.quad(pb.icon(icons[i]),
                     {r.x + r.w * 0.22f, r.y + r.h * 0.18f, r.w * 0.56f, r.h * 0.56f}, kWhite);
        if (i == 0) {
            // Which clip set: one dot per set, the chosen one lit.
            const auto& names = clipSetNames();
            for (std::size_t k = 0; k < names.size(); ++k) {
                const float d = r.w * 0.05f;
                const float x =
                    r.x + r.w * 0.5f +
                    (static_cast<float>(k) - static_cast<float>(names.size() - 1) / 2.0f) * d * 3;
                painter.quad(pb.icon(Icon::Disc), {x - d, r.y + r.h * 0.82f - d, 2 * d, 2 * d},
                             names[k] == clipSet ? tint(244, 163, 0) : tint(255, 255, 255, 0.3f));
            }
        }
    }
    // The version line under the tiles.
    const float th = h * 0.22f;
    painter.quad(staff.text.ref, {0, h - th, static_cast<float>(w), th}, kWhite,
                 {0, 0, 1, th / static_cast<float>(h)});
}

}  // namespace puppet::firmware
