#pragma once

// The kiosk's state, shared by its translation units (Kiosk.cpp: loop, states, input;
// Screens.cpp: what each state draws; Check.cpp: the helper's corrections; Staff.cpp: the
// maintenance screen). Everything here lives on the loop's thread, except what a worker job
// captures by value.

#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include <puppet/annotation/Annotation.hpp>
#include <puppet/drivers/Buttons.hpp>
#include <puppet/drivers/EventLoop.hpp>
#include <puppet/drivers/Gestures.hpp>
#include <puppet/firmware/Characters.hpp>
#include <puppet/firmware/Devices.hpp>
#include <puppet/firmware/EventLog.hpp>
#include <puppet/firmware/FailureStreak.hpp>
#include <puppet/firmware/Kiosk.hpp>
#include <puppet/firmware/Painter.hpp>
#include <puppet/firmware/Pictures.hpp>
#include <puppet/firmware/Recorder.hpp>
#include <puppet/firmware/Service.hpp>
#include <puppet/firmware/SimClock.hpp>
#include <puppet/firmware/Worker.hpp>
#include <puppet/render/Renderer.hpp>
#include <puppet/scene/Character.hpp>
#include <puppet/scene/DrawList.hpp>
#include <puppet/scene/Stage.hpp>

namespace puppet::firmware {

using drivers::Duration;
using drivers::Instant;
using std::chrono::milliseconds;

enum class Button : std::uint8_t { Play, Next, Turn, Other };

// What the preview analysis found in one preview frame (preview px).
struct PageView {
    bool page = false;  // a sheet of paper is in view
    bool ink = false;   // with marks on it
    bool cutOff = false;
    std::array<cv::Point2f, 4> corners{};
    int width = 0, height = 0;
    double brightness = 0;       // mean luma of the frame, 0..255
    std::uint64_t sequence = 0;  // the kiosk's number of the preview frame analysed
};

// A texture the kiosk owns (BGRA pixels + the reference the renderer caches by key).
struct OwnedTexture {
    cv::Mat4b pixels;
    scene::TextureRef ref;
    bool dirty = false;  // pixels changed: the renderer refreshes its copy at the next draw
    void bind();         // (re)points ref at pixels, keeping the key (a new key if none)
};

// Check screen tools.
enum class Tool : std::uint8_t { Joints, Feet, Segments, Parts };

struct CheckState {
    Tool tool = Tool::Joints;
    int dragJoint = -1;                       // joint being dragged
    glm::dvec2 dragTo{0.0};                   // where it is now, drawing px
    bool dragging = false;                    // a drag (any tool) has started and not ended
    int selectedPart = -1;                    // index into annotation.parts
    std::deque<annotation::Annotation> undo;  // older versions, newest last
    std::uint64_t edits = 0;                  // corrections made
    std::uint64_t rebuildSerial = 0;          // the latest rebuild asked for
    bool rebuilding = false;
    // A rebuild that takes longer than the understanding's limit is dropped.
    Instant rebuildSince{};
    std::optional<annotation::Annotation> rigAnnotation;  // what the character's rig was built from
    Instant flashUntil{};                                 // a refused correction flashes a cross
    bool showWhenRebuilt = false;        // play was pressed while a correction was being built
    std::vector<cv::Rect> partBoxes;     // per annotation part, drawing px (empty mask: empty)
    std::vector<cv::Rect> segmentBoxes;  // per annotation segment
    OwnedTexture drawing;                // the annotation's drawing
    Rect drawRect;                       // where it is on screen
    double scale = 1;                    // screen px per drawing px
};

struct StaffState {
    int focus = 0;
    bool confirmClear = false;  // the clear tile was tapped: a hold on it within kClearArm clears
    Instant clearArmedAt{};
    bool framing = false;  // camera framing view
    bool logs = false;     // log and version view
    bool calibrating = false;
    int calibrationStep = 0;
    std::vector<std::array<double, 4>> calibrationPoints;  // touched u, v; target u, v
    OwnedTexture text;                                     // rendered text for the log view
};

struct Kiosk::Impl {
    explicit Impl(KioskOptions o);
    ~Impl();

    // --- lifecycle (Kiosk.cpp)
    int run();
    void start();
    void warmUp();
    void stop(int code, const std::string& why);
    void loadAssets();
    void loadGallery();
    void warmUnderstanding();
    void scheduleScript();
    void runScriptEvent(const ScriptEvent& e);
    void runSimulated();
    void later(Instant at, std::function<void()> action);  // a scripted step of the fakes

    // --- time
    std::int64_t ms() const;
    double seconds() const;
    Instant now() const { return loop->now(); }

    // --- states (Kiosk.cpp)
    void enter(State s, const std::string& detail = {});
    void note(const std::string& detail);  // an event without a state change
    void showProblem(ProblemKind kind, const std::string& why, State back);
    void tick();  // timeouts, once per frame
    void capture(const std::string& why);
    void onStill(std::uint64_t serial, Result<drivers::Frame> still);
    void onUnderstood(std::uint64_t serial, Result<std::shared_ptr<CharacterAsset>> result,
                      std::string detail, bool doubtful = false);
    void startShow();
    void nextClip();
    void turnView();
    void saveCurrent();
    void keepForAttract(std::shared_ptr<CharacterAsset> c);  // newest first, bounded
    void sameSheetFromHere();  // the next preview frames are "the sheet just photographed"
    void endShow();
    void setAttractStage();
    void buildStage(std::vector<CharacterAsset*> cast, bool show);
    void retire(std::shared_ptr<CharacterAsset> c);
    // The child's character is left without a show (for the staff screen): saved if it is new
    // or corrected, then kept for the attract loop.
    void keepCurrent();
    void clearStage();

    // --- input (Kiosk.cpp)
    void onButton(const drivers::ButtonEvent& e);
    void onGesture(const drivers::Gesture& g);
    void onContacts(std::span<const drivers::TouchContact> contacts);
    void onCameraStatus(const drivers::DeviceEvent& e);
    void onPreview(const drivers::Frame& f);
    void onPageView(const PageView& v);
    void touched() { lastInput = now(); }
    bool newPageUnderCamera() const;

    // --- frames (Kiosk.cpp / Screens.cpp)
    void frame();
    Status draw(const display::Frame& f);
    void drawAttract(float w, float h);
    void drawScan(float w, float h);
    void drawUnderstanding(float w, float h);
    void drawCheck(float w, float h);
    void drawShow(float w, float h);
    void drawProblem(float w, float h);
    void drawStaff(float w, float h);
    void drawButtonHint(Button b, glm::vec2 c, float r, double t, bool pulse);
    void drawCountdown(glm::vec2 c, float r, double fraction);
    void drawPreview(const Rect& area, bool outline);
    glm::vec4 buttonTint(Button b, float alpha = 1.0f) const;

    // --- check (Check.cpp)
    void enterCheck(const std::string& why);
    void checkGesture(const drivers::Gesture& g);
    void checkButton(Button b);
    bool applyEdit(annotation::Annotation edited, const std::string& what);
    // The dragged joint goes where the finger is (check.dragTo); `how` ends the log line.
    void commitJointDrag(const std::string& how);
    // A drag held still for kHeldDragLimit: its joint is kept where it is, the screen goes on.
    void letGoOfHeldDrag(Duration held);
    void rebuild();
    // A rebuild in flight will not be waited for: the character's annotation goes back to the
    // one its rig was built from (a correction not in the rig would be saved without it).
    void dropRebuild(const std::string& why);
    void refreshCheckCache();
    void layoutCheck();
    Rect checkDrawingArea() const;
    void onRebuilt(std::uint64_t serial, Result<std::shared_ptr<CharacterAsset>> r);
    glm::vec2 toScreen(glm::dvec2 drawingPx) const;
    glm::dvec2 toDrawing(glm::vec2 screen) const;
    std::array<Rect, 5> checkToolRects() const;  // no allocation: drawn every frame
    std::array<Rect, 5> partAttributeRects() const;

    // --- staff (Staff.cpp)
    void enterStaff(const std::string& how);
    void staffGesture(const drivers::Gesture& g);
    void staffButton(Button b);
    void staffActivate(int tile);
    // The armed clear tile held (or play held on it) by a press that began at `pressedAt`.
    bool staffClearHeld(Instant pressedAt);
    static constexpr Duration kClearArm = std::chrono::seconds(5);
    // A finger on the check screen holds it open (nothing is taken from under it), up to this
    // long without moving: a contact that stays (a drop of water, a faulty panel) or a child
    // who wandered off mid-drag does not hold the kiosk.
    static constexpr Duration kHeldDragLimit = std::chrono::seconds(30);
    std::array<Rect, 6> staffTiles() const;
    void renderStaffText();
    void clearGallery();
    void loadTouchCorrection();
    void saveTouchCorrection();

    Button button(std::string_view name) const;

    KioskOptions opt;
    SimClock simClock;
    const drivers::Clock* clock = nullptr;
    std::unique_ptr<drivers::EventLoop> loop;
    Devices dev;
    std::unique_ptr<render::Renderer> renderer;
    // A renderer that could not be made is tried again from this time (kRendererRetry after the
    // failure); until then a drawable frame fails (the display's give-up restarts the kiosk).
    Instant rendererRetryAt{};
    std::string rendererError;
    static constexpr Duration kRendererRetry = std::chrono::seconds(2);
    bool makeRenderer();  // false: rendererError says why
    std::unique_ptr<PictureBook> pictures;
    std::unique_ptr<Worker> worker;    // understanding, rig builds, gallery I/O
    std::unique_ptr<Worker> analyzer;  // preview page analysis
    EventLog events;
    std::unique_ptr<Recorder> recorder;
    std::FILE* frameTimes = nullptr;  // DIR/frames/times.txt: "<frame> <t_ms>" per frame written
    std::unique_ptr<Service> service;
    std::unique_ptr<SignalWatch> signals;
    std::optional<ClipLibrary> clips;
    std::string clipSet;
    std::vector<const ClipEntry*> showClips, attractClips;
    std::vector<std::string> notes;  // start-up problems for the staff screen

    Instant t0{};
    State state = State::Attract;
    Instant stateSince{};
    Instant lastInput{};
    bool running = false;
    int exitCode = kExitClean;
    std::uint64_t frameNo = 0;
    bool pendingShowEvent = false;
    std::string showDetail;         // how the drawing was understood, for every show of it
    std::string pendingShowDetail;  // the show's event, written with its first frame
    bool firstShowOfCapture = false;
    MemoryUse lastMemory;

    // Camera and preview.
    bool cameraConnected = true;
    OwnedTexture preview;  // latest preview frame, BGRA
    bool havePreview = false;
    cv::Mat3b analysisInput;  // the frame the analyzer works on (owned by it while busy)
    std::atomic<bool> analyzing{false};
    Instant lastAnalysis{};
    PageView page;
    Instant steadySince{};
    std::array<cv::Point2f, 4> steadyCorners{};
    cv::Mat1b capturedThumb;  // 32x24 luma of the page at the last capture
    cv::Mat1b currentThumb;   // the same of the latest preview
    cv::Mat thumbScratch, thumbDiff;
    bool changedSinceCapture = true;           // the camera saw something else since then
    std::uint64_t previewSequence = 0;         // of the latest preview frame
    std::uint64_t captureSequence = 0;         // the latest preview frame when the photo was taken
    std::optional<PageView> pageAfterCapture;  // the first view of a frame after the photo
    OwnedTexture frozen;                       // the frame shown while understanding
    std::uint64_t captureSerial = 0;
    Instant captureAt{};
    std::shared_ptr<std::atomic<int>> progress = std::make_shared<std::atomic<int>>(0);

    // Characters.
    // Shared with worker jobs that read them (a gallery save outlives a retired character).
    std::shared_ptr<CharacterAsset> current;                    // the child's character
    std::vector<std::shared_ptr<CharacterAsset>> galleryChars;  // newest first
    std::shared_ptr<CharacterAsset> demo;
    bool galleryLoaded = false;
    bool saveFailedFull = false;
    std::string saveError;

    // Stage.
    std::unique_ptr<scene::Stage> stage;
    std::vector<std::uint64_t> stageKeys;  // the stage's own textures, evicted with it
    std::vector<std::unique_ptr<scene::Character>> actors;
    double stageTime0 = 0;
    bool stageForShow = false;

    // Show.
    std::size_t clipIndex = 0;
    double clipStartedAt = 0;
    double showStartedAt = 0;
    double yaw = 0;  // camera yaw of the show, rad
    bool showSaved = false;

    // Problem.
    ProblemKind problem = ProblemKind::Internal;
    State problemBack = State::Attract;
    std::string problemWhy;

    CheckState check;
    StaffState staff;
    bool nextHeld = false, turnHeld = false, playHeld = false;
    // Next and turn pressed together (the helper's combo): their releases do nothing else.
    bool nextInCombo = false, turnInCombo = false;
    Instant cornerDownAt{};
    bool cornerDown = false;
    std::array<double, 6> touchCorrection{1, 0, 0, 0, 1, 0};  // staff calibration, screen px

    // Drawing.
    scene::DrawList list;
    Painter painter;
    std::unique_ptr<drivers::Timer> frameTimer;
    std::unique_ptr<drivers::Timer> scriptTimer;
    std::unique_ptr<drivers::Timer> cornerTimer;
    std::unique_ptr<drivers::Timer> laterTimer;
    std::vector<std::pair<Instant, std::function<void()>>> scheduled;
    std::size_t nextScript = 0;
    std::string stopReason = "end";
    Instant comboSince{};
    bool comboArmed = false;
    Duration framePeriod{};
    Instant nextFrameAt{};
    // A display that fails every frame (DRM master lost, flips timing out): logged when it
    // starts, every 10 s while it lasts and when it ends; after kDisplayGiveUp the watchdog is
    // no longer fed, so systemd restarts the kiosk and it opens the display afresh.
    static constexpr Duration kDisplayGiveUp = std::chrono::seconds(10);
    void displayFailed(const std::string& what);
    void displayWorked();
    FailureStreak displayStreak;
    // A frame the renderer refuses shows the problem picture instead (drawFallback). A stage
    // that cannot be drawn for kStageGiveUp is given up (giveUpStage): the show ends with the
    // problem picture, the attract loop goes on without its characters for kAttractRetry. An
    // actor that fails on its own is left out of the stage at once (dropFailedActors).
    static constexpr Duration kStageGiveUp = std::chrono::seconds(1);
    static constexpr Duration kAttractRetry = std::chrono::seconds(60);
    Instant attractRetryAt{};  // an attract stage given up: when its characters come back
    Status drawFallback(const display::Frame& f, const render::RenderTarget& target);
    void giveUpStage(const std::string& why);
    void abandonShow(const std::string& why);  // its character dropped, the problem picture
    void dropFailedActors();
    FailureStreak drawStreak, stageStreak;
    std::string drawError;                   // the latest refusal, for giveUpStage
    bool fellBack = false;                   // this frame shows the problem picture instead
    std::vector<CharacterAsset*> actorCast;  // the asset each of `actors` plays
};

}  // namespace puppet::firmware
