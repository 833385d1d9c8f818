#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <numbers>

#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Understand.hpp>
#include <puppet/base/BinaryIO.hpp>
#include <puppet/base/Log.hpp>
#include <puppet/firmware/Kiosk.hpp>
#include <puppet/image/Page.hpp>
#include <puppet/image/Read.hpp>
#include <puppet/rig/RigFile.hpp>

#include "KioskImpl.hpp"

namespace puppet::firmware {

const char* name(State s) {
    switch (s) {
        case State::Attract:
            return "attract";
        case State::Scan:
            return "scan";
        case State::Capture:
            return "capture";
        case State::Understanding:
            return "understanding";
        case State::Check:
            return "check";
        case State::Show:
            return "show";
        case State::Problem:
            return "problem";
        case State::Staff:
            return "staff";
    }
    return "unknown";
}

MemoryUse memoryUse() {
    MemoryUse m;
    std::ifstream in("/proc/self/status");
    std::string line;
    while (std::getline(in, line)) {
        if (line.rfind("VmRSS:", 0) == 0) {
            m.rssKb = std::atol(line.c_str() + 6);
        } else if (line.rfind("VmHWM:", 0) == 0) {
            m.peakKb = std::atol(line.c_str() + 6);
        }
    }
    return m;
}

void OwnedTexture::bind() {
    if (ref.key == 0) {
        ref.key = scene::newTextureKeys(1);
    }
    ref.pixels = pixels.data;
    ref.width = pixels.cols;
    ref.height = pixels.rows;
    ref.stride = static_cast<int>(pixels.step[0]);
    dirty = true;
}

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kOrbitRate = 2 * kPi / 36.0;  // show camera: one turn in 36 s, rad/s
constexpr double kShowDistance = 2.6;          // m from a 1 m tall character
constexpr auto kStaffHold = std::chrono::seconds(3);
constexpr auto kCaptureTimeout = std::chrono::seconds(8);
constexpr auto kStaffTimeout = std::chrono::minutes(2);

std::string wallClockName() {
    const std::time_t t = std::time(nullptr);
    tm parts{};
    localtime_r(&t, &parts);
    char buf[64];
    std::strftime(buf, sizeof buf, "drawing %Y-%m-%d %H:%M:%S", &parts);
    return buf;
}

std::int64_t unixMs() {
    return std::chrono::duration_cast<std::chrono::milliseconds>(
               std::chrono::system_clock::now().time_since_epoch())
        .count();
}

// A 32 x 24 grey thumbnail, for "is this a different drawing" (reuses `small` and `out`).
void thumb(const cv::Mat& bgr, cv::Mat& small, cv::Mat1b& out) {
    cv::resize(bgr, small, {32, 24}, 0, 0, cv::INTER_AREA);
    cv::cvtColor(small, out, cv::COLOR_BGR2GRAY);
}

// Preview page analysis (on the analyzer thread).
PageView analyse(const cv::Mat3b& frame, std::uint64_t sequence) {
    PageView v;
    v.width = frame.cols;
    v.height = frame.rows;
    v.sequence = sequence;
    cv::Mat1b grey;
    cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
    v.brightness = cv::mean(grey)[0];
    image::PageOptions po;
    po.analysisSide = 320;
    po.useTemplate = false;
    auto page = image::findPage(frame, po);
    if (!page) {
        return v;
    }
    v.page = true;
    v.cutOff = page->cutOff;
    for (int i = 0; i < 4; ++i) {
        v.corners[static_cast<std::size_t>(i)] =
            cv::Point2f(static_cast<float>(page->corners[static_cast<std::size_t>(i)].x),
                        static_cast<float>(page->corners[static_cast<std::size_t>(i)].y));
    }
    // Marks on the page: pixels clearly darker than the paper around them.
    const double side = std::max(page->size.width, page->size.height);
    const double scale = side > 0 ? std::min(1.0, 400.0 / side) : 1.0;
    cv::Mat3b flat = image::rectify(frame, *page, scale);
    if (flat.empty()) {
        return v;
    }
    cv::Mat1b g;
    cv::cvtColor(flat, g, cv::COLOR_BGR2GRAY);
    cv::Mat1b dark;
    cv::adaptiveThreshold(g, dark, 255, cv::ADAPTIVE_THRESH_MEAN_C, cv::THRESH_BINARY_INV, 25, 18);
    // Ignore the border, where the table or the sheet's edge shows.
    const int bx = g.cols / 12, by = g.rows / 12;
    if (g.cols > 2 * bx && g.rows > 2 * by) {
        const cv::Mat1b inner = dark(cv::Rect(bx, by, g.cols - 2 * bx, g.rows - 2 * by));
        const double frac =
            static_cast<double>(cv::countNonZero(inner)) / static_cast<double>(inner.total());
        v.ink = frac > 0.002;
    }
    return v;
}

}  // namespace

// --- construction ------------------------------------------------------------------------------

Kiosk::Impl::Impl(KioskOptions o) : opt(std::move(o)) {
    if (opt.script) {
        opt.simulatedTime = true;
    }
    clock = opt.simulatedTime ? static_cast<const drivers::Clock*>(&simClock)
                              : &drivers::monotonicClock();
    loop = std::make_unique<drivers::EventLoop>(*clock);
    worker = std::make_unique<Worker>("understanding");
    analyzer = std::make_unique<Worker>("preview");
    if (!opt.out.empty()) {
        if (auto st = events.open(opt.out / "events.jsonl"); !st) {
            log::error("kiosk", st.error().message);
        }
    }
    service = std::make_unique<Service>(opt.board.kiosk.watchdogMs);
    pictures = std::make_unique<PictureBook>();
    openDisplayDevice(dev, opt.board);
    if (!opt.out.empty() && opt.every > 0) {
        const std::size_t frameBytes = static_cast<std::size_t>(dev.display->width()) *
                                       static_cast<std::size_t>(dev.display->height()) * 4;
        auto r = Recorder::open(
            opt.out, 36, [this] { return worker->busy(); }, frameBytes);
        if (r) {
            recorder = std::move(*r);
            frameTimes = std::fopen((opt.out / "frames" / "times.txt").c_str(), "w");
        } else {
            log::error("kiosk", r.error().message);
        }
    }
    warmUp();
    // The session's clock starts now: the scripted devices count from here.
    t0 = now();
    openOtherDevices(*loop, dev, opt.board, opt.script ? &*opt.script : nullptr);
    notes.insert(notes.begin(), opt.notes.begin(), opt.notes.end());  // warmUp() may have noted
    for (const auto& p : dev.problems) {
        notes.push_back(p);
    }
    clipSet = opt.board.kiosk.clipSet;
    const double hz = dev.display->refreshHz() > 0 ? dev.display->refreshHz() : 60.0;
    framePeriod = std::chrono::duration_cast<Duration>(std::chrono::duration<double>(1.0 / hz));
    list.commands.reserve(4096);
    list.vertices.reserve(1 << 16);
    list.indices.reserve(1 << 17);
    list.transforms.reserve(64);
    list.textures.reserve(256);
    stageKeys.reserve(8);
}

Kiosk::Impl::~Impl() {
    recorder.reset();  // it asks the worker whether to wait: it goes first
    if (frameTimes != nullptr) {
        std::fclose(frameTimes);
    }
    // Worker jobs post to the loop and read the characters: stop them first.
    worker.reset();
    analyzer.reset();
    actors.clear();
    stage.reset();
    if (renderer && dev.display && !dev.display->beginFrame()) {
        // The context cannot be made current: its objects go with it, without a GL call.
        renderer->abandon();
    }
    renderer.reset();
}

std::int64_t Kiosk::Impl::ms() const {
    return std::chrono::duration_cast<std::chrono::milliseconds>(now() - t0).count();
}

double Kiosk::Impl::seconds() const {
    return std::chrono::duration<double>(now() - t0).count();
}

Button Kiosk::Impl::button(std::string_view n) const {
    if (n == "play") {
        return Button::Play;
    }
    if (n == "next") {
        return Button::Next;
    }
    if (n == "turn") {
        return Button::Turn;
    }
    return Button::Other;
}

// --- start ----------------------------------------------------------------------------------

void Kiosk::Impl::loadAssets() {
    const std::filesystem::path assets = opt.board.assets;
    auto lib = ClipLibrary::load(assets / "clips");
    if (lib) {
        clips = std::move(*lib);
        for (const auto& n : clips->notes()) {
            notes.push_back("clip " + n);
        }
        showClips = clips->set(clipSet);
        attractClips = clips->attract();
    } else {
        notes.push_back(lib.error().message);
        log::error("kiosk", "no motion clips: " + lib.error().message);
    }
    // The demo drawing dances in attract while the gallery is empty: rigged at build time
    // (assets/demo.rig), or understood and rigged here when only its page is installed.
    const std::filesystem::path demoRig = assets / "demo.rig";
    const std::filesystem::path demoPage = assets / "demo-page.png";
    const int drawingPx = opt.board.kiosk.drawingPx;
    worker->submit([this, demoRig, demoPage, drawingPx, l = loop.get()] {
        Result<std::unique_ptr<CharacterAsset>> c = fail(Errc::NotFound, "no demo drawing");
        if (auto bytes = bin::readFile(demoRig, rig::kMaxRigFileBytes); bytes) {
            drivers::GalleryEntry e;
            e.name = "demo";
            e.rig = std::move(*bytes);
            c = loadCharacter(e, 0);
        }
        if (!c) {
            auto img = image::readImage(demoPage);
            if (!img) {
                c = fail(img.error().code, img.error().message);
            } else if (auto u = annotation::understand(*img, understandOptions(drawingPx)); !u) {
                c = fail(u.error().code, "not understood: " + u.error().message);
            } else {
                c = buildCharacter(std::move(u->annotation), "demo", u->confidence);
            }
        }
        l->post([this, c = std::shared_ptr<CharacterAsset>(c ? std::move(*c) : nullptr),
                 why = c ? std::string() : c.error().message]() mutable {
            if (!c) {
                notes.push_back("demo drawing: " + why);
                log::warning("kiosk", "no demo character: " + why);
                return;
            }
            demo = std::move(c);
            log::info("kiosk", "demo character ready");
            if (state == State::Attract && galleryChars.empty()) {
                setAttractStage();
            }
        });
    });
}

void Kiosk::Impl::warmUnderstanding() {
    // One small understanding and rig build at start-up (the demo photo at a third of its
    // size): the first child's photo then does not pay for first-time set-up (OpenCV's and the
    // mesher's caches, page faults of the big buffers), a few hundred ms here.
    const std::filesystem::path photo =
        std::filesystem::path(opt.board.assets) / "demo-drawing.png";
    const int drawingPx = opt.board.kiosk.drawingPx;
    worker->submit([photo, drawingPx] {
        auto img = image::readImage(photo);
        if (!img) {
            return;
        }
        cv::Mat3b small;
        const double s = 700.0 / std::max(img->cols, img->rows);
        cv::resize(*img, small, {}, s, s, cv::INTER_AREA);
        const auto t0w = std::chrono::steady_clock::now();
        if (auto u = annotation::understand(small, understandOptions(drawingPx)); u) {
            (void)buildCharacter(std::move(u->annotation), "warm-up", u->confidence);
        }
        log::info("kiosk",
                  "understanding warmed up in " +
                      std::to_string(std::lround(std::chrono::duration<double, std::milli>(
                                                     std::chrono::steady_clock::now() - t0w)
                                                     .count())) +
                      " ms");
    });
}

void Kiosk::Impl::loadGallery() {
    if (!dev.gallery) {
        galleryLoaded = true;
        return;
    }
    drivers::Gallery* g = dev.gallery.get();
    const std::size_t want = opt.board.kiosk.attractCharacters;
    worker->submit([this, g, want, l = loop.get()] {
        std::vector<std::shared_ptr<CharacterAsset>> loaded;
        std::vector<std::string> problems;
        for (const auto& item : g->items()) {
            if (loaded.size() >= want) {
                break;
            }
            auto entry = g->load(item.id);
            if (!entry) {
                problems.push_back("gallery entry " + std::to_string(item.id) + ": " +
                                   entry.error().message);
                continue;
            }
            auto c = loadCharacter(*entry, item.id);
            if (!c) {
                problems.push_back(c.error().message);
                continue;
            }
            loaded.push_back(std::move(*c));
        }
        for (const auto& p : g->problems()) {
            problems.push_back("gallery " + p.file + ": " + p.reason +
                               (p.quarantined ? " (quarantined)" : ""));
        }
        const std::size_t total = g->size();
        l->post(
            [this, loaded = std::move(loaded), problems = std::move(problems), total]() mutable {
                for (auto& c : loaded) {
                    galleryChars.push_back(std::move(c));
                }
                galleryLoaded = true;
                for (const auto& p : problems) {
                    notes.push_back(p);
                    log::warning("gallery", p);
                }
                note("gallery loaded " + std::to_string(galleryChars.size()) + " of " +
                     std::to_string(total) + " entries" +
                     (problems.empty() ? std::string() : "; problems: " + problems.front()));
                if (state == State::Attract) {
                    setAttractStage();
                }
            });
    });
}

bool Kiosk::Impl::makeRenderer() {
    render::RendererOptions ro;
    ro.textureBudgetBytes = std::size_t{192} << 20;
    ro.maxAnisotropy = std::max(1.0f, opt.board.display.anisotropy);
    auto r = render::Renderer::create(ro);
    if (!r) {
        // Logged the first time; the retries fail the frames, whose streak is logged.
        if (rendererError != r.error().message) {
            notes.push_back("renderer: " + r.error().message);
            log::error("render", r.error().message);
        }
        rendererError = r.error().message;
        rendererRetryAt = now() + kRendererRetry;
        return false;
    }
    if (!rendererError.empty()) {
        log::info("render", "the renderer works again");
        rendererError.clear();
    }
    renderer = std::move(*r);
    return true;
}

void Kiosk::Impl::warmUp() {
    // Compiles the renderer's shaders and uploads the interface's pictures before the session
    // starts, so the first frames of a session are not seconds late.
    auto f = dev.display->beginFrame();
    if (!f || !f->drawable) {
        return;
    }
    if (!makeRenderer()) {
        (void)dev.display->present();
        return;
    }
    scene::Stage s{scene::StageOptions{}};
    (void)s.frame(0, f->width, f->height, list);
    painter.begin(list, f->width, f->height);
    for (int i = 0; i < static_cast<int>(Icon::Count); ++i) {
        painter.quad(pictures->icon(static_cast<Icon>(i)), {0, 0, 8, 8}, tint(255, 255, 255));
    }
    render::RenderTarget target;
    target.width = f->framebufferWidth;
    target.height = f->framebufferHeight;
    target.clipTransform = f->clipTransform;
    target.srgb = f->srgb;
    target.samples = f->samples;
    target.stencilBits = f->stencilBits;
    (void)renderer->draw(list, target);
    (void)dev.display->present();
    list.clear();
}

void Kiosk::Impl::start() {
    stateSince = lastInput = t0;
    running = true;
    try {
        signals = std::make_unique<SignalWatch>(*loop, [this](int sig) {
            stop(kExitClean, std::string("signal ") + (sig == SIGTERM  ? "SIGTERM"
                                                       : sig == SIGINT ? "SIGINT"
                                                                       : "SIGHUP"));
        });
    } catch (const std::exception& e) {
        notes.push_back(e.what());
    }
    dev.buttons->setHandler([this](const drivers::ButtonEvent& e) { onButton(e); });
    // The drivers log their own status. Buttons that went away send no release: whatever they
    // held is let go (else a held "next" would keep "turn" from acting until pressed again).
    dev.buttons->setStatusHandler([this](const drivers::DeviceEvent& e) {
        if (e.kind == drivers::DeviceEventKind::Disconnected) {
            nextHeld = turnHeld = playHeld = false;
            nextInCombo = turnInCombo = comboArmed = false;
        }
    });
    dev.touch->setGestureHandler([this](const drivers::Gesture& g) { onGesture(g); });
    dev.touch->setContactHandler(
        [this](std::span<const drivers::TouchContact> c) { onContacts(c); });
    dev.touch->setStatusHandler([](const drivers::DeviceEvent&) {});
    dev.camera->setFrameHandler([this](const drivers::Frame& f) { onPreview(f); });
    dev.camera->setStatusHandler([this](const drivers::DeviceEvent& e) { onCameraStatus(e); });
    cameraConnected = dev.camera->connected();
    (void)dev.camera->startPreview();

    loadAssets();
    loadTouchCorrection();
    loadGallery();
    warmUnderstanding();

    frameTimer = std::make_unique<drivers::Timer>(*loop, [this] { frame(); });
    cornerTimer = std::make_unique<drivers::Timer>(*loop, [this] {
        if (cornerDown && state != State::Staff) {
            enterStaff("long press in the corner");
        }
    });
    scheduleScript();

    std::string detail =
        "board " + opt.board.name + "; display " + std::string(dev.display->name()) + " " +
        std::to_string(dev.display->width()) + "x" + std::to_string(dev.display->height()) +
        "; camera " + dev.cameraBackend + "; buttons " + dev.buttonsBackend + "; touch " +
        dev.touchBackend + "; gallery " + dev.galleryBackend + " " +
        std::to_string(dev.gallery ? dev.gallery->size() : 0) + " entries";
    if (!cameraConnected) {
        detail += "; camera not connected";
    }
    enter(State::Attract, detail);
    setAttractStage();
    nextFrameAt = now();
    frameTimer->startAt(nextFrameAt);
    service->ready("attract");
}

void Kiosk::Impl::stop(int code, const std::string& why) {
    if (!running) {
        return;
    }
    running = false;
    exitCode = code;
    log::info("kiosk", "stopping: " + why);
    service->stopping();
    loop->stop();
    stopReason = why;
}

// --- the simulated session ------------------------------------------------------------------

void Kiosk::Impl::scheduleScript() {
    if (!opt.script) {
        return;
    }
    scriptTimer = std::make_unique<drivers::Timer>(*loop, [this] {
        const auto& ev = opt.script->events;
        while (nextScript < ev.size() && t0 + milliseconds(ev[nextScript].atMs) <= now()) {
            runScriptEvent(ev[nextScript++]);
        }
        while (nextScript < ev.size() && ev[nextScript].device == ScriptDevice::Button) {
            ++nextScript;  // the scripted buttons replay those themselves
        }
        if (nextScript < ev.size()) {
            scriptTimer->startAt(t0 + milliseconds(ev[nextScript].atMs));
        }
    });
    scriptTimer->startAt(t0);
}

void Kiosk::Impl::runScriptEvent(const ScriptEvent& e) {
    const std::string where = "script line " + std::to_string(e.line);
    switch (e.device) {
        case ScriptDevice::Camera:
            if (dev.scriptCamera == nullptr) {
                log::warning("script", where + ": the camera is not the simulated one");
                return;
            }
            if (e.action == "show") {
                // Laying a photo under the camera is the world's doing, not the kiosk's: the
                // time to read it is not the kiosk's time.
                const SimPause pause(simClock, !worker->busy());
                if (auto st = dev.scriptCamera->show(e.name); !st) {
                    note("script: camera show failed: " + st.error().message);
                }
            } else if (e.action == "blank") {
                const SimPause pause(simClock, !worker->busy());
                dev.scriptCamera->blank();
            } else if (e.action == "unplug") {
                dev.scriptCamera->unplug();
            } else if (e.action == "plug") {
                dev.scriptCamera->plug();
            }
            return;
        case ScriptDevice::Button:
            return;  // replayed by the scripted buttons
        case ScriptDevice::Display:
            if (dev.scriptDisplay != nullptr) {
                dev.scriptDisplay->setFailing(e.action == "fail");
            }
            return;
        case ScriptDevice::Touch: {
            if (!dev.fakeTouch) {
                log::warning("script", where + ": the touchscreen is not the simulated one");
                return;
            }
            drivers::FakeTouchDevice* t = dev.fakeTouch.get();
            const auto& caps = t->caps();
            const double w = dev.display->width(), h = dev.display->height();
            // Display px -> device units (the simulated panel is calibrated 1:1, rotation 0).
            auto ux = [&](double x) {
                return static_cast<int>(
                    std::lround(caps.x.minimum + x / w * (caps.x.maximum - caps.x.minimum)));
            };
            auto uy = [&](double y) {
                return static_cast<int>(
                    std::lround(caps.y.minimum + y / h * (caps.y.maximum - caps.y.minimum)));
            };
            const auto& n = e.numbers;
            const Instant at = now();
            if (e.action == "tap" || e.action == "hold") {
                const int x = ux(n[0]), y = uy(n[1]);
                const auto held = e.action == "tap" ? milliseconds(70)
                                                    : milliseconds(static_cast<std::int64_t>(n[2]));
                t->down(0, x, y);
                t->frame();
                later(at + held, [t] {
                    t->up(0);
                    t->frame();
                });
            } else if (e.action == "drag") {
                constexpr int kSteps = 10;
                t->down(0, ux(n[0]), uy(n[1]));
                t->frame();
                for (int i = 1; i <= kSteps; ++i) {
                    const double f = static_cast<double>(i) / kSteps;
                    const int x = ux(n[0] + (n[2] - n[0]) * f), y = uy(n[1] + (n[3] - n[1]) * f);
                    later(at + milliseconds(30 * i), [t, x, y] {
                        t->move(0, x, y);
                        t->frame();
                    });
                }
                const auto hold = milliseconds(n.size() > 4 ? static_cast<std::int64_t>(n[4]) : 0);
                later(at + milliseconds(30 * kSteps + 30) + hold, [t] {
                    t->up(0);
                    t->frame();
                });
            }
            return;
        }
        case ScriptDevice::Power:
            if (e.numbers.empty()) {
                log::warning("kiosk", "power cut");
                std::_Exit(PowerSwitchFileSystem::kExitCode);
            }
            if (dev.powerSwitch != nullptr) {
                dev.powerSwitch->cutAfter(static_cast<std::uint64_t>(e.numbers[0]));
                log::warning("kiosk", "power will cut after " +
                                          std::to_string(static_cast<long>(e.numbers[0])) +
                                          " more gallery file-system calls");
            }
            return;
        case ScriptDevice::Quit:
            stop(kExitClean, "quit (" + where + ")");
            return;
    }
}

void Kiosk::Impl::later(Instant at, std::function<void()> action) {
    scheduled.emplace_back(at, std::move(action));
    std::stable_sort(scheduled.begin(), scheduled.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    if (!laterTimer) {
        laterTimer = std::make_unique<drivers::Timer>(*loop, [this] {
            while (!scheduled.empty() && scheduled.front().first <= now()) {
                auto act = std::move(scheduled.front().second);
                scheduled.erase(scheduled.begin());
                act();
            }
            if (!scheduled.empty()) {
                laterTimer->startAt(scheduled.front().first);
            }
        });
    }
    laterTimer->startAt(scheduled.front().first);
}

void Kiosk::Impl::runSimulated() {
    while (running && !loop->stopRequested()) {
        const bool busy = worker->busy() || analyzing.load() ||
                          (dev.scriptCamera != nullptr && dev.scriptCamera->busy());
        const auto next = loop->nextDeadline();
        Status st;
        if (busy) {
            // Real work is in flight: time passes as it really does.
            const Duration wait =
                next ? std::max(Duration::zero(), *next - now()) : Duration(milliseconds(20));
            auto r = loop->runOnce(std::min(wait, Duration(milliseconds(20))));
            if (!r) {
                st = tl::unexpected(r.error());
            }
        } else {
            if (next && *next > now()) {
                simClock.skip(*next - now());
            }
            auto r = loop->runOnce(Duration::zero());
            if (!r) {
                st = tl::unexpected(r.error());
            }
        }
        if (!st) {
            log::error("kiosk", "event loop: " + st.error().message);
            stop(kExitStartFailed, "event loop failed");
        }
    }
}

int Kiosk::Impl::run() {
    start();
    // Nothing in the loop throws by design; should a bug throw, the gallery write in progress
    // still finishes below, the log says what it was, and systemd restarts the kiosk.
    try {
        if (opt.simulatedTime) {
            runSimulated();
        } else {
            while (running && !loop->stopRequested()) {
                auto r = loop->runOnce(milliseconds(500));
                if (!r) {
                    log::error("kiosk", "event loop: " + r.error().message);
                    exitCode = kExitStartFailed;
                    break;
                }
            }
        }
    } catch (const std::exception& e) {
        log::error("kiosk", std::string("stopped by an unexpected error: ") + e.what());
        exitCode = kExitInternal;
    }
    // A clean stop: the gallery write in progress finishes, so nothing is half-saved.
    worker->drain();
    analyzer->drain();
    loop->runOnce(Duration::zero());  // their last results
    if (recorder) {
        recorder->flush();
    }
    const MemoryUse m = memoryUse();
    const auto& ls = loop->stats();
    log::info(
        "kiosk",
        "loop: " + std::to_string(ls.rounds) + " rounds, " + std::to_string(ls.timerCallbacks) +
            " timers, " + std::to_string(ls.fdCallbacks) + " fd callbacks, " +
            std::to_string(ls.postedTasks) + " posted; skipped " +
            std::to_string(std::chrono::duration_cast<milliseconds>(simClock.skipped()).count()) +
            " ms");
    events.add(ms(), "stopped",
               stopReason + "; frames " + std::to_string(frameNo) + "; rss_kb " +
                   std::to_string(m.rssKb) + "; peak_rss_kb " + std::to_string(m.peakKb));
    return exitCode;
}

// --- states -------------------------------------------------------------------------------------

void Kiosk::Impl::note(const std::string& detail) {
    events.add(ms(), name(state), detail);
    log::info("kiosk", std::string(name(state)) + ": " + detail);
}

void Kiosk::Impl::enter(State s, const std::string& detail) {
    const State was = state;
    state = s;
    stateSince = now();
    if (s == State::Show) {
        // Logged when its first animated frame is on the screen (frame()).
        pendingShowEvent = true;
        pendingShowDetail = detail;
    } else {
        events.add(ms(), name(s), detail);
    }
    log::info("kiosk",
              std::string(name(was)) + " -> " + name(s) + (detail.empty() ? "" : ": " + detail));
    service->status(name(s));
    // The camera streams while someone may be putting a drawing under it.
    const bool wantPreview = s == State::Attract || s == State::Scan || s == State::Show ||
                             s == State::Problem || s == State::Staff || s == State::Check;
    if (wantPreview && !dev.camera->previewWanted()) {
        (void)dev.camera->startPreview();
    } else if (!wantPreview && s != State::Capture && dev.camera->previewWanted()) {
        dev.camera->stopPreview();
    }
    if (s == State::Scan) {
        steadySince = now();
    }
}

void Kiosk::Impl::showProblem(ProblemKind kind, const std::string& why, State back) {
    problem = kind;
    problemBack = back;
    problemWhy = why;
    log::warning("kiosk", std::string(name(kind)) + ": " + why);
    enter(State::Problem, std::string(name(kind)) + ": " + why);
}

void Kiosk::Impl::tick() {
    const Instant t = now();
    const auto since = [&](Instant a) {
        return t - a;
    };
    const BehaviourSettings& k = opt.board.kiosk;
    if (nextHeld && turnHeld && since(comboSince) >= kStaffHold && state != State::Staff &&
        since(stateSince) > milliseconds(50)) {
        enterStaff("next and turn held");
        return;
    }
    switch (state) {
        case State::Attract:
            if (attractRetryAt != Instant{} && t >= attractRetryAt) {
                attractRetryAt = Instant{};
                setAttractStage();  // its characters again, after a stage that was given up
            }
            break;
        case State::Scan:
            if (since(std::max(lastInput, stateSince)) >= milliseconds(k.scanTimeoutMs)) {
                enter(State::Attract, "scan timed out");
                setAttractStage();
            }
            break;
        case State::Capture:
            if (since(stateSince) >= kCaptureTimeout) {
                showProblem(ProblemKind::CameraGone, "the still did not arrive", State::Scan);
            }
            break;
        case State::Understanding:
            // The worker always answers, but a drawing that takes this long (a page of fine
            // hatching meshed very finely) must not hold the child: the late answer is dropped.
            if (since(stateSince) >= milliseconds(k.understandTimeoutMs)) {
                showProblem(ProblemKind::Internal,
                            "understanding took longer than " +
                                std::to_string(k.understandTimeoutMs) + " ms",
                            State::Scan);
            }
            break;
        case State::Check:
            // A rebuild that never answers must not hold the check screen: it is dropped (the
            // rig before that correction stays) after the understanding's own limit.
            if (check.rebuilding &&
                since(check.rebuildSince) >= milliseconds(k.understandTimeoutMs)) {
                dropRebuild("the corrected rig took longer than " +
                            std::to_string(k.understandTimeoutMs) + " ms");
            }
            // Every touch and press counts as input (a drag's moves too). A drag under way
            // waits for its finger, then its correction is built before the show.
            if (!check.rebuilding) {
                const Duration still = since(std::max(lastInput, stateSince));
                if (check.dragging) {
                    if (still >= kHeldDragLimit) {
                        letGoOfHeldDrag(still);
                    }
                } else if (still >= milliseconds(k.checkTimeoutMs)) {
                    startShow();
                }
            }
            break;
        case State::Show: {
            const double st = seconds() - stageTime0;
            if (!showClips.empty() && actors.size() == 1) {
                const ClipEntry* c = showClips[clipIndex % showClips.size()];
                const double len = std::max(
                    6.0, c->clip.duration() * std::ceil(6.0 / std::max(0.5, c->clip.duration())));
                if (st - clipStartedAt >= std::min(len, 14.0)) {
                    nextClip();
                }
            }
            if (since(std::max(lastInput, stateSince)) >= milliseconds(k.idleTimeoutMs) &&
                since(stateSince) >= milliseconds(k.showMinMs)) {
                endShow();
            }
            break;
        }
        case State::Problem:
            if (since(std::max(lastInput, stateSince)) >= milliseconds(k.problemTimeoutMs)) {
                enter(State::Attract, "problem picture timed out");
                setAttractStage();
            }
            break;
        case State::Staff:
            if (since(std::max(lastInput, stateSince)) >= kStaffTimeout) {
                enter(State::Attract, "staff screen timed out");
                setAttractStage();
            }
            break;
    }
}

void Kiosk::Impl::capture(const std::string& why) {
    if (!cameraConnected) {
        showProblem(ProblemKind::CameraGone, "the camera is not connected", State::Scan);
        return;
    }
    ++captureSerial;
    captureAt = now();
    firstShowOfCapture = true;
    ++check.rebuildSerial;  // a rebuild still in flight must not land on the next child
    check.rebuilding = false;
    enter(State::Capture, why + "; session " + std::to_string(captureSerial) + "; rss_kb " +
                              std::to_string(memoryUse().rssKb));
    if (havePreview) {
        preview.pixels.copyTo(frozen.pixels);
        frozen.bind();
    } else {
        // No preview since the camera came back: the frozen picture is made from the still,
        // never left from the previous child's photo.
        frozen.pixels.release();
        frozen.bind();  // no pointer into the released pixels stays behind
    }
    sameSheetFromHere();
    const std::uint64_t serial = captureSerial;
    auto st = dev.camera->captureStill(
        [this, serial](Result<drivers::Frame> f) { onStill(serial, std::move(f)); });
    if (!st) {
        showProblem(cameraConnected ? ProblemKind::Internal : ProblemKind::CameraGone,
                    "no still: " + st.error().message, State::Scan);
    }
}

void Kiosk::Impl::sameSheetFromHere() {
    // "The same sheet" is what the preview shows after this, the photo (the latest frame may be
    // older than the sheet: a child pressing as it lands). Not from when the still arrives: a
    // slow still may come after the next child's sheet is down.
    changedSinceCapture = false;
    capturedThumb.release();
    captureSequence = previewSequence;
    pageAfterCapture.reset();
}

void Kiosk::Impl::onStill(std::uint64_t serial, Result<drivers::Frame> still) {
    if (serial != captureSerial || state != State::Capture) {
        return;
    }
    if (!still) {
        showProblem(cameraConnected ? ProblemKind::Internal : ProblemKind::CameraGone,
                    "no still: " + still.error().message, State::Scan);
        return;
    }
    cv::Mat3b photo = still->bgr;
    std::string size = std::to_string(photo.cols) + "x" + std::to_string(photo.rows);
    if (dev.scriptCamera != nullptr && dev.scriptCamera->sceneSize() != photo.size()) {
        const cv::Size s = dev.scriptCamera->sceneSize();
        size =
            std::to_string(s.width) + "x" + std::to_string(s.height) + " (decoded at " + size + ")";
    }
    if (frozen.pixels.empty()) {
        cv::Mat small;
        const double s = 640.0 / std::max(photo.cols, photo.rows);
        cv::resize(photo, small, {}, s, s, cv::INTER_AREA);
        cv::cvtColor(small, frozen.pixels, cv::COLOR_BGR2BGRA);
        frozen.bind();
    }
    enter(State::Understanding, "photo " + size);
    progress->store(0);
    const std::string nm = wallClockName();
    const int drawingPx = opt.board.kiosk.drawingPx;
    worker->submitUrgent(
        [this, serial, photo, nm, drawingPx, l = loop.get(), prog = progress] {
            const auto t0w = std::chrono::steady_clock::now();
            auto u = annotation::understand(photo, understandOptions(drawingPx));
            const double uMs =
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0w)
                    .count();
            prog->store(1);
            if (!u) {
                l->post([this, serial, e = u.error(), uMs] {
                    onUnderstood(serial, tl::unexpected(e),
                                 "annotate " + std::to_string(std::lround(uMs)) + " ms");
                });
                return;
            }
            std::string warn;
            for (const auto& w : u->warnings) {
                warn += "; warning: " + w;
            }
            const double confidence = u->confidence;
            const bool doubtful = u->doubtful;
            auto c = buildCharacter(std::move(u->annotation), nm, confidence);
            prog->store(2);
            const double total =
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0w)
                    .count();
            std::string detail = "annotate " + std::to_string(std::lround(uMs)) + " ms, rig " +
                                 std::to_string(std::lround(total - uMs)) + " ms, confidence " +
                                 std::to_string(confidence).substr(0, 4) + warn;
            Result<std::shared_ptr<CharacterAsset>> r =
                c ? Result<std::shared_ptr<CharacterAsset>>(
                        std::shared_ptr<CharacterAsset>(std::move(*c)))
                  : Result<std::shared_ptr<CharacterAsset>>(tl::unexpected(c.error()));
            l->post([this, serial, r = std::move(r), detail, doubtful]() mutable {
                onUnderstood(serial, std::move(r), detail, doubtful);
            });
        },
        [this, serial, l = loop.get()](const std::string& what) {
            // Whatever threw (OpenCV, memory), the child gets the friendly refusal, not a wait.
            l->post([this, serial, what] {
                onUnderstood(serial,
                             tl::unexpected(Error{Errc::Internal, "understanding failed: " + what}),
                             "the worker's job threw");
            });
        });
}

void Kiosk::Impl::onUnderstood(std::uint64_t serial, Result<std::shared_ptr<CharacterAsset>> r,
                               std::string detail, bool doubtful) {
    if (serial != captureSerial || state != State::Understanding) {
        if (r) {
            retire(std::move(*r));
        }
        return;
    }
    if (!r) {
        showProblem(problemFor(r.error()), r.error().message + " (" + detail + ")", State::Scan);
        return;
    }
    // The previous child's character (a new sheet came during its show) joins the attract
    // loop, as it does when a show ends.
    keepForAttract(std::move(current));
    current = std::move(*r);
    const std::string& mode = opt.board.kiosk.checkScreen;
    // A figure running off the page: a person should look.
    const bool sure = current->confidence >= opt.board.kiosk.confidence && !doubtful;
    showDetail = detail;
    if (mode == "always" || (mode == "auto" && !sure)) {
        enterCheck(sure       ? "the board asks for a check; " + detail
                   : doubtful ? "a warning to look at; " + detail
                              : "not sure of the figure; " + detail);
    } else {
        startShow();
    }
}

void Kiosk::Impl::clearStage() {
    actors.clear();
    actorCast.clear();
    stage.reset();
    if (renderer) {
        for (std::uint64_t k : stageKeys) {
            renderer->evict(k);
        }
    }
    stageKeys.clear();
}

void Kiosk::Impl::retire(std::shared_ptr<CharacterAsset> c) {
    if (!c) {
        return;
    }
    if (renderer && c->model) {
        for (std::size_t i = 0; i < c->rig.textures.size(); ++i) {
            renderer->evict(c->model->texture(static_cast<int>(i)).key);
        }
    }
    // A worker job may still hold it (a gallery save): it goes when that ends.
}

void Kiosk::Impl::buildStage(std::vector<CharacterAsset*> cast, bool show) {
    clearStage();
    scene::StageOptions so;
    so.mode = scene::StageMode::Stage;
    const std::size_t n = cast.size();
    if (show) {
        so.camera.kind = scene::CameraRig::Kind::Path;
        so.camera.follow = true;
        so.camera.path.clear();
        // A slow orbit from the current yaw, so the child sees the character from every side.
        for (int i = 0; i <= 600; ++i) {
            scene::CameraKey k;
            k.seconds = i * 2.0;
            k.yaw = yaw + kOrbitRate * k.seconds;
            k.pitch = 0.12;
            k.distance = kShowDistance;
            k.focus = {0.0, 0.5, 0.0};
            so.camera.path.push_back(k);
        }
    } else {
        so.camera.kind = scene::CameraRig::Kind::Orbit;
        so.camera.orbitSeconds = 60;
        so.camera.base.yaw = -0.4;
        so.camera.base.pitch = 0.16;
        so.camera.base.distance = 3.4 + 0.75 * static_cast<double>(n > 0 ? n - 1 : 0);
        so.camera.base.focus = {0.0, 0.55, -0.1 * static_cast<double>(n > 1 ? 1 : 0)};
    }
    so.skipFailingActors = true;  // one character that cannot be drawn must not stop the others
    stage = std::make_unique<scene::Stage>(so);
    (void)stageStreak.ended();  // a new stage gets its own second before it is given up
    stageForShow = show;
    stageTime0 = seconds();
    for (std::size_t i = 0; i < n; ++i) {
        CharacterAsset* c = cast[i];
        if (c == nullptr || !c->model) {
            continue;
        }
        scene::CharacterOptions co;
        co.start = show ? glm::dvec3(0.0) : scene::Stage::spot(i, n);
        co.clipOffset = 0.37 * static_cast<double>(i);
        auto actor = std::make_unique<scene::Character>(*c->model, co);
        const std::vector<const ClipEntry*>& pool = show ? showClips : attractClips;
        if (!pool.empty()) {
            const ClipEntry* clip = pool[show ? clipIndex % pool.size() : i % pool.size()];
            actor->play(clip->clip, clip->binding, 0.0);
            stage->add(*actor);
            actors.push_back(std::move(actor));
            actorCast.push_back(c);
        }
    }
}

void Kiosk::Impl::setAttractStage() {
    attractRetryAt = Instant{};
    std::vector<CharacterAsset*> cast;
    for (const auto& c : galleryChars) {
        if (cast.size() < opt.board.kiosk.attractCharacters) {
            cast.push_back(c.get());
        }
    }
    if (cast.empty() && demo) {
        cast.push_back(demo.get());
    }
    std::string names;
    for (const CharacterAsset* c : cast) {
        names += (names.empty() ? "" : ", ") + c->name;
    }
    log::info("kiosk",
              "attract stage: " + std::to_string(cast.size()) + " characters (" + names + ")");
    buildStage(cast, false);
}

void Kiosk::Impl::startShow() {
    if (!current || !current->model) {
        enter(State::Attract, "nothing to show");
        setAttractStage();
        return;
    }
    if (showClips.empty()) {
        showProblem(ProblemKind::Internal, "no motion clips are installed", State::Attract);
        return;
    }
    clipIndex = 0;
    clipStartedAt = 0;
    showSaved = current->galleryId != 0 && !current->corrected;
    buildStage({current.get()}, true);
    showStartedAt = seconds();
    enter(State::Show, "clip " + showClips[0]->name + "; " + showDetail);
    lastInput = now();
}

void Kiosk::Impl::nextClip() {
    if (actors.empty() || showClips.empty()) {
        return;
    }
    clipIndex = (clipIndex + 1) % showClips.size();
    const ClipEntry* c = showClips[clipIndex];
    const double st = seconds() - stageTime0;
    actors[0]->play(c->clip, c->binding, st);
    clipStartedAt = st;
    note("clip " + c->name);
}

void Kiosk::Impl::turnView() {
    if (!stage || actors.empty()) {
        return;
    }
    // The camera swings a quarter turn around the character: a new stage camera from the yaw it
    // has now, the same actors, the same stage time.
    const double st = seconds() - stageTime0;
    scene::StageOptions so = stage->options();
    // Where the camera is now: on the orbit, or still part way through the last swing (a turn
    // pressed again before it ended must start from there, not from where that swing goes).
    const double yawTrack = yaw + kOrbitRate * st;
    const scene::Camera was = so.camera.at(st, glm::dvec3(0.0));
    const glm::dvec3 off = was.position - was.target;
    const double yawNow = yawTrack + std::remainder(std::atan2(off.x, off.z) - yawTrack, 2.0 * kPi);
    so.camera.path.clear();
    scene::CameraKey k;
    k.pitch = 0.12;
    k.distance = kShowDistance;
    k.focus = {0.0, 0.5, 0.0};
    k.seconds = st;
    k.yaw = yawNow;
    so.camera.path.push_back(k);
    const double swing = 0.9;
    const double yawAfter = yawNow + kPi / 2 + kOrbitRate * swing;
    for (int i = 0; i <= 600; ++i) {
        k.seconds = st + swing + i * 2.0;
        k.yaw = yawAfter + kOrbitRate * i * 2.0;
        so.camera.path.push_back(k);
    }
    // yaw(t) = yaw + rate * t must hold after the swing.
    yaw = yawAfter - kOrbitRate * (st + swing);
    stage->setCamera(std::move(so.camera));  // the same floor and backdrop: nothing to rebuild
    const auto degrees = [](double a) {
        return std::to_string(std::lround(std::remainder(a, 2.0 * kPi) * 180.0 / kPi));
    };
    note("turn: a quarter turn from " + degrees(yawNow) + " degrees");
}

void Kiosk::Impl::saveCurrent() {
    // A new character is saved once; one a helper corrected after it was saved replaces its
    // entry, so the gallery and the attract loop keep the corrected figure.
    if (!current || !dev.gallery || showSaved || (current->galleryId != 0 && !current->corrected)) {
        return;
    }
    showSaved = true;
    std::shared_ptr<CharacterAsset> c = current;
    const drivers::EntryId existing = c->galleryId;
    drivers::Gallery* g = dev.gallery.get();
    // On the loop's thread: the outcome, for the log and the friendly icon.
    c->saving = true;
    auto report = [this, c, existing](const Result<drivers::EntryId>& id, std::size_t total) {
        c->saving = false;
        if (id) {
            c->galleryId = *id;
            c->corrected = false;
            // The last save worked: an earlier failure (a disk since freed) is no longer shown.
            saveError.clear();
            saveFailedFull = false;
            note(std::string(existing ? "correction saved to the gallery entry "
                                      : "saved to the gallery as entry ") +
                 std::to_string(*id) + " (" + std::to_string(total) + " entries)");
            return;
        }
        saveError = id.error().message;
        const bool full = saveError.find("space") != std::string::npos ||
                          saveError.find("ENOSPC") != std::string::npos ||
                          saveError.find("full") != std::string::npos;
        saveFailedFull = full;
        log::error("gallery", "save failed: " + saveError);
        note(std::string("error shown: ") + (full ? "disk_full" : "internal") +
             ": the gallery could not save: " + saveError);
    };
    worker->submit(
        [c, existing, g, report, l = loop.get()] {
            auto entry = encodeCharacter(*c, unixMs());
            Result<drivers::EntryId> id = tl::unexpected(Error{Errc::Internal, "not saved"});
            if (!entry) {
                id = tl::unexpected(entry.error());
            } else if (existing != 0) {
                const Status st = g->replace(existing, *entry);
                id = st ? Result<drivers::EntryId>(existing)
                        : Result<drivers::EntryId>(tl::unexpected(st.error()));
            } else {
                id = g->save(*entry);
            }
            const std::size_t total = g->size();
            l->post([report, id, total] { report(id, total); });
        },
        [report, l = loop.get()](const std::string& what) {
            l->post([report, what] {
                report(tl::unexpected(Error{Errc::Internal, "saving threw: " + what}), 0);
            });
        });
}

void Kiosk::Impl::keepCurrent() {
    if (!current) {
        return;
    }
    dropRebuild("the check screen was left while a correction was being built");
    // Unless its save is on the worker already (a second one would make a second entry).
    if (!current->saving && (current->galleryId == 0 || current->corrected)) {
        showSaved = false;  // this character's own save, not the last show's
        saveCurrent();
    }
    keepForAttract(std::move(current));
    current.reset();
}

void Kiosk::Impl::keepForAttract(std::shared_ptr<CharacterAsset> c) {
    if (!c || !c->model) {
        return;
    }
    // Newest first.
    galleryChars.push_back(std::move(c));
    std::rotate(galleryChars.rbegin(), galleryChars.rbegin() + 1, galleryChars.rend());
    while (galleryChars.size() > opt.board.kiosk.attractCharacters) {
        retire(galleryChars.back());
        galleryChars.pop_back();
    }
}

void Kiosk::Impl::endShow() {
    keepForAttract(std::move(current));
    current.reset();
    if (saveFailedFull) {
        saveFailedFull = false;
        clearStage();
        showProblem(ProblemKind::DiskFull, "the gallery is full: " + saveError, State::Attract);
        return;
    }
    enter(State::Attract, "show ended; gallery " +
                              std::to_string(dev.gallery ? dev.gallery->size() : 0) +
                              " entries; rss_kb " + std::to_string(memoryUse().rssKb));
    setAttractStage();
}

// --- input -----------------------------------------------------------------------------------

bool Kiosk::Impl::newPageUnderCamera() const {
    // Something else was under the camera since the last photo, and now a sheet is (a blank
    // one too: the child then sees the "no figure" picture, not the same dance again).
    return changedSinceCapture && page.page;
}

void Kiosk::Impl::onButton(const drivers::ButtonEvent& e) {
    const Button b = button(e.name);
    touched();
    // A release or long press belongs to the state its press began in: a child holding the
    // big button through the capture had its long press open the helper's check screen in
    // the show that followed.
    const bool pressedHere = e.time - e.held >= stateSince;
    if (e.action == drivers::ButtonAction::Release) {
        bool inCombo = false;
        if (b == Button::Next) {
            nextHeld = false;
            inCombo = nextInCombo;
        } else if (b == Button::Turn) {
            turnHeld = false;
            inCombo = turnInCombo;
        } else if (b == Button::Play) {
            playHeld = false;
        }
        if (comboArmed && !nextHeld && !turnHeld) {
            comboArmed = false;
            if (state == State::Show && comboSince >= stateSince) {
                enterCheck("helper: turn and next together");
            }
            return;
        }
        // The show's buttons act when they are let go: a long press (the check screen) or the
        // combo is then not also a clip or a quarter turn.
        if (state == State::Show && pressedHere && !e.wasLongPress && !inCombo) {
            if (b == Button::Play || b == Button::Next) {
                nextClip();
            } else if (b == Button::Turn) {
                turnView();
            }
        }
        return;
    }
    if (e.action == drivers::ButtonAction::LongPress) {
        if (!pressedHere) {
            return;
        }
        if (b == Button::Play && state == State::Show) {
            enterCheck("helper: long press on play");
        } else if (b == Button::Play && state == State::Staff && staff.focus == 1) {
            (void)staffClearHeld(e.time - e.held);  // play held on the armed clear tile
            renderStaffText();
        }
        return;
    }
    // Press.
    if (b == Button::Next) {
        nextHeld = true;
        nextInCombo = false;
    } else if (b == Button::Turn) {
        turnHeld = true;
        turnInCombo = false;
    } else if (b == Button::Play) {
        playHeld = true;
    }
    if (nextHeld && turnHeld) {
        comboSince = e.time;  // the later of the two presses (edge time, not delivery)
        comboArmed = true;
        nextInCombo = turnInCombo = true;
        return;
    }
    switch (state) {
        case State::Attract:
            if (b == Button::Play) {
                // The child pressed the button: the photo is taken at once, whatever the preview
                // analysis has seen so far (no page: the picture that shows how, then Scan).
                if (!cameraConnected) {
                    showProblem(ProblemKind::CameraGone, "the camera is not connected",
                                State::Attract);
                } else {
                    capture(page.page ? "play pressed with a page under the camera"
                                      : "play pressed");
                }
            } else if (b == Button::Next || b == Button::Turn) {
                enter(State::Scan, std::string(e.name) + " pressed");
            }
            break;
        case State::Scan:
            if (b == Button::Play) {
                capture("play pressed");
            }
            break;
        case State::Capture:
        case State::Understanding:
            break;
        case State::Check:
            checkButton(b);
            break;
        case State::Show:
            // A new drawing is photographed at once; the rest acts on release (above).
            if (b == Button::Play && newPageUnderCamera()) {
                capture("play pressed with a new page under the camera");
            }
            break;
        case State::Problem:
            if (b == Button::Play) {
                const State back = problemBack;
                if (problem == ProblemKind::CameraGone && !cameraConnected) {
                    break;  // the picture stays until the camera is back (or it times out)
                }
                enter(back, "way back from " + std::string(name(problem)));
                if (back == State::Attract) {
                    setAttractStage();
                }
            }
            break;
        case State::Staff:
            staffButton(b);
            break;
    }
}

void Kiosk::Impl::onContacts(std::span<const drivers::TouchContact> contacts) {
    for (const auto& c : contacts) {
        if (c.phase == drivers::ContactPhase::Down && c.x < 64 && c.y < 64) {
            cornerDown = true;
            cornerDownAt = c.time;
            cornerTimer->startAt(c.time + kStaffHold);
        } else if (c.phase == drivers::ContactPhase::Up ||
                   c.phase == drivers::ContactPhase::Cancel ||
                   (c.phase == drivers::ContactPhase::Move && (c.x >= 96 || c.y >= 96))) {
            cornerDown = false;
            cornerTimer->stop();
        }
    }
}

void Kiosk::Impl::onGesture(const drivers::Gesture& raw) {
    touched();
    drivers::Gesture g = raw;
    const auto& m = touchCorrection;
    auto fix = [&](float& x, float& y) {
        const double nx = m[0] * x + m[1] * y + m[2];
        const double ny = m[3] * x + m[4] * y + m[5];
        x = static_cast<float>(nx);
        y = static_cast<float>(ny);
    };
    fix(g.x, g.y);
    fix(g.startX, g.startY);
    const float w = static_cast<float>(dev.display->width());
    const float h = static_cast<float>(dev.display->height());
    using K = drivers::GestureKind;
    // Where a touch is the big button (attract, scan, problem), a slow press or a small slide
    // counts as a tap: young children press slowly, and those did nothing at all. Not in the
    // staff corner, whose 3 s hold would otherwise start a capture first.
    const bool inCorner = raw.startX < 96 && raw.startY < 96;
    const bool press =
        g.kind == K::Tap || (!inCorner && (g.kind == K::LongPress || g.kind == K::DragEnd));
    const bool touchedHere = g.time - g.duration >= stateSince;
    switch (state) {
        case State::Attract:
            if (press) {
                drivers::ButtonEvent e;
                e.name = "play";
                e.action = drivers::ButtonAction::Press;
                onButton(e);
                playHeld = false;
            }
            break;
        case State::Scan:
            if (press) {
                capture("tap");
            }
            break;
        case State::Capture:
        case State::Understanding:
            break;
        case State::Check:
            checkGesture(g);
            break;
        case State::Show:
            if (g.kind == drivers::GestureKind::Tap) {
                const float r = h * 0.11f;
                if (std::hypot(g.x - r * 1.3f, g.y - (h - r * 1.3f)) < r * 1.2f) {
                    turnView();
                } else if (std::hypot(g.x - (w - r * 1.3f), g.y - (h - r * 1.3f)) < r * 1.2f) {
                    nextClip();
                }
            } else if (g.kind == drivers::GestureKind::LongPress && touchedHere &&
                       g.x > w * 0.25f && g.x < w * 0.75f) {
                enterCheck("helper: long press on the character");
            }
            break;
        case State::Problem:
            if (press && touchedHere) {
                drivers::ButtonEvent e;
                e.name = "play";
                e.action = drivers::ButtonAction::Press;
                onButton(e);
                playHeld = false;
            }
            break;
        case State::Staff:
            staffGesture(g);
            break;
    }
}

void Kiosk::Impl::onCameraStatus(const drivers::DeviceEvent& e) {
    using K = drivers::DeviceEventKind;
    if (e.kind == K::Disconnected) {
        cameraConnected = false;
        havePreview = false;
        page = PageView{};  // the driver has logged it
        if (state == State::Scan || state == State::Capture) {
            showProblem(ProblemKind::CameraGone, e.message, State::Scan);
        } else {
            note("camera gone: " + e.message);
        }
    } else if (e.kind == K::Reconnected || e.kind == K::Connected) {
        cameraConnected = true;
        if (state == State::Problem && problem == ProblemKind::CameraGone) {
            enter(problemBack, "camera back: " + e.message);
            if (problemBack == State::Attract) {
                setAttractStage();
            }
        } else {
            note("camera back: " + e.message);
        }
    }
    // Dropped frames and timeouts: the driver logs them (a run of damaged frames sparingly).
}

void Kiosk::Impl::onPreview(const drivers::Frame& f) {
    if (f.bgr.empty() || f.bgr.type() != CV_8UC3) {
        return;
    }
    cv::cvtColor(f.bgr, preview.pixels, cv::COLOR_BGR2BGRA);
    // Every frame: a new size may come back at the same address, and the renderer must not read
    // the old height and stride over the new buffer.
    preview.bind();
    havePreview = true;
    ++previewSequence;  // ours: a camera's own sequence starts again when it is reopened
    thumb(f.bgr, thumbScratch, currentThumb);
    if (capturedThumb.empty() && captureSerial > 0 && previewSequence > captureSequence) {
        currentThumb.copyTo(capturedThumb);
    }
    if (!changedSinceCapture && !capturedThumb.empty() &&
        capturedThumb.size() == currentThumb.size()) {
        cv::absdiff(capturedThumb, currentThumb, thumbDiff);
        // Grey levels, mean over 32 x 24: a hand or another sheet moves it by tens, sensor noise
        // by about one.
        changedSinceCapture = cv::mean(thumbDiff)[0] > 6.0;
    }
    const bool wanted = state == State::Attract || state == State::Scan || state == State::Show ||
                        state == State::Staff || state == State::Problem;
    if (!wanted || analyzing.load() || now() - lastAnalysis < milliseconds(150)) {
        return;
    }
    lastAnalysis = now();
    f.bgr.copyTo(analysisInput);
    analyzing = true;
    const std::uint64_t seq = previewSequence;
    analyzer->submit(
        [this, seq, l = loop.get()] {
            PageView v = analyse(analysisInput, seq);
            l->post([this, v] {
                analyzing = false;
                onPageView(v);
            });
        },
        [this, l = loop.get()](const std::string&) {
            l->post([this] { analyzing = false; });  // the next preview frame tries again
        });
}

void Kiosk::Impl::onPageView(const PageView& v) {
    const bool had = page.page;
    page = v;
    const float diag = std::hypot(static_cast<float>(v.width), static_cast<float>(v.height));
    float moved = 0;
    for (std::size_t i = 0; i < 4; ++i) {
        moved = std::max(moved, static_cast<float>(cv::norm(v.corners[i] - steadyCorners[i])));
    }
    if (!v.page || !had || moved > 0.02f * diag) {
        steadySince = now();
        steadyCorners = v.corners;
    }
    // The sheet went, came or moved since the photo: someone is at the table. Compared with the
    // first view of a frame taken after the photo, not with the view before it (a photo taken
    // before the analysis had seen the sheet would make the same sheet look new).
    if (v.sequence > captureSequence) {
        if (!pageAfterCapture) {
            pageAfterCapture = v;
        } else {
            float since = 0;
            for (std::size_t i = 0; i < 4; ++i) {
                since = std::max(since, static_cast<float>(
                                            cv::norm(v.corners[i] - pageAfterCapture->corners[i])));
            }
            if (v.page != pageAfterCapture->page || (v.page && since > 0.1f * diag)) {
                changedSinceCapture = true;
            }
        }
    }
    if (state == State::Scan && opt.board.kiosk.autoCapture && v.page && v.ink && !v.cutOff &&
        now() - steadySince >= milliseconds(opt.board.kiosk.steadyMs) &&
        now() - stateSince >= milliseconds(opt.board.kiosk.steadyMs)) {
        capture("the page held still");
    }
}

// --- frames ------------------------------------------------------------------------------------

void Kiosk::Impl::frame() {
    if (opt.frameProbe) {
        opt.frameProbe(true, frameNo + 1, state);
    }
    struct ProbeEnd {
        Kiosk::Impl* k;
        ~ProbeEnd() {
            if (k->opt.frameProbe) {
                k->opt.frameProbe(false, k->frameNo, k->state);
            }
        }
    } probeEnd{this};
    tick();
    if (!running) {
        return;
    }
    auto f = dev.display->beginFrame();
    bool shown = false;
    if (!f) {
        displayFailed("frame: " + f.error().message);
    } else {
        if (f->drawable && !renderer && now() >= rendererRetryAt) {
            (void)makeRenderer();
        }
        if (auto st = draw(*f); !st) {
            // Not even the problem picture: the screen keeps the last frame it showed. A GPU
            // that cannot draw for kDisplayGiveUp has the kiosk restarted (the watchdog).
            displayFailed("draw: " + st.error().message);
        } else if (auto pt = dev.display->present(); !pt) {
            displayFailed("present: " + pt.error().message);
        } else {
            shown = true;
        }
        dropFailedActors();
        const bool stageState = state == State::Attract || state == State::Show;
        if (stageState && (drawStreak.lasted(now()) >= kStageGiveUp ||
                           stageStreak.lasted(now()) >= kStageGiveUp)) {
            giveUpStage(drawStreak.failing() ? drawError : "the stage fails every frame");
        }
    }
    if (shown) {
        displayWorked();
    }
    ++frameNo;
    if (pendingShowEvent && state == State::Show && shown && !fellBack) {
        pendingShowEvent = false;
        // The first animated frame is on the screen now.
        // From the capture only for its own first show: a show after the check screen would
        // count the helper's corrections as latency.
        const double sinceCapture =
            std::chrono::duration<double, std::milli>(now() - captureAt).count();
        events.add(ms(), name(State::Show),
                   pendingShowDetail +
                       (firstShowOfCapture ? "; capture to first frame " +
                                                 std::to_string(std::lround(sinceCapture)) + " ms"
                                           : std::string("; first frame after the check")) +
                       "; frame " + std::to_string(frameNo));
        firstShowOfCapture = false;
        saveCurrent();  // after the first frame: the child sees the character first
    }
    if (recorder && opt.every > 0 && frameNo % static_cast<std::uint64_t>(opt.every) == 0 &&
        dev.display->canRead()) {
        const SimPause pause(simClock, opt.simulatedTime && !worker->busy());
        display::Image& img = recorder->acquire();
        const bool ok = static_cast<bool>(dev.display->read(img));
        recorder->submit(ok ? frameNo : 0);
        if (ok && frameTimes != nullptr) {
            // When each frame was on the screen, for an animation at the right speed.
            std::fprintf(frameTimes, "%llu %lld\n", static_cast<unsigned long long>(frameNo),
                         static_cast<long long>(ms()));
        }
    }
    if (displayStreak.lasted(now()) < kDisplayGiveUp) {
        service->feed(now());
    }
    if (opt.maxFrames > 0 && frameNo >= opt.maxFrames) {
        stop(kExitClean, "frame limit " + std::to_string(opt.maxFrames));
        return;
    }
    // Pace to the display's refresh rate; a late frame is not made up for.
    nextFrameAt += framePeriod;
    if (nextFrameAt < now()) {
        nextFrameAt = now() + framePeriod / 4;
    }
    frameTimer->startAt(nextFrameAt);
}

void Kiosk::Impl::displayFailed(const std::string& what) {
    const Instant t = now();
    const bool first = !displayStreak.failing();
    if (!displayStreak.failed(t)) {
        return;
    }
    if (first) {
        log::error("display", what);
        return;
    }
    log::error("display", what + " (" + displayStreak.tally(t) +
                              (displayStreak.lasted(t) >= kDisplayGiveUp
                                   ? "; the watchdog is no longer fed: systemd restarts"
                                   : "") +
                              ")");
}

void Kiosk::Impl::displayWorked() {
    if (const std::uint64_t n = displayStreak.ended(); n > 0) {
        log::info("display", "frames are shown again after " + std::to_string(n) + " that failed");
    }
}

void Kiosk::Impl::dropFailedActors() {
    if (!stage || stage->failures().empty()) {
        return;
    }
    bool dropCurrent = false, rebuildAttract = false;
    std::string why;
    for (const scene::ActorFailure& failure : stage->failures()) {
        CharacterAsset* asset = nullptr;
        for (std::size_t i = 0; i < actors.size() && i < actorCast.size(); ++i) {
            if (actors[i].get() == failure.actor) {
                asset = actorCast[i];
            }
        }
        if (asset == nullptr) {
            continue;
        }
        why = failure.error.message;
        log::error("stage", asset->name + " cannot be drawn and is left out: " + why);
        if (current && asset == current.get()) {
            dropCurrent = true;
            continue;
        }
        rebuildAttract = true;
        // Only this run's attract loop loses it: the gallery on disk keeps the entry.
        for (auto it = galleryChars.begin(); it != galleryChars.end(); ++it) {
            if (it->get() == asset) {
                retire(*it);
                galleryChars.erase(it);
                break;
            }
        }
        if (demo && asset == demo.get()) {
            retire(demo);
            demo.reset();
        }
    }
    if (dropCurrent) {
        abandonShow("the character cannot be drawn: " + why);
    } else if (rebuildAttract && state == State::Attract) {
        setAttractStage();
    }
}

void Kiosk::Impl::abandonShow(const std::string& why) {
    // The child's character is not kept for the attract loop: it would fail there too.
    clearStage();
    retire(current);
    current.reset();
    showProblem(ProblemKind::Internal, why, State::Attract);
}

void Kiosk::Impl::giveUpStage(const std::string& why) {
    if (actors.empty()) {
        return;
    }
    if (state == State::Show && current) {
        abandonShow("the show cannot be drawn: " + why);
        return;
    }
    // The attract loop goes on without characters for a while, then tries them again: the
    // trouble may have been the GPU's for a moment, and the gallery stays whole.
    log::error("stage",
               "the attract loop cannot be drawn (" + why + "): without its " +
                   std::to_string(actors.size()) + " characters for " +
                   std::to_string(
                       std::chrono::duration_cast<std::chrono::seconds>(kAttractRetry).count()) +
                   " s");
    note("attract stage given up for a while: " + why);
    buildStage({}, false);
    attractRetryAt = now() + kAttractRetry;
}

// --- the public face -------------------------------------------------------------------------

Kiosk::Kiosk(KioskOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
Kiosk::~Kiosk() = default;
int Kiosk::run() {
    return impl_->run();
}
State Kiosk::state() const {
    return impl_->state;
}
const EventLog& Kiosk::events() const {
    return impl_->events;
}
std::uint64_t Kiosk::frames() const {
    return impl_->frameNo;
}

}  // namespace puppet::firmware
