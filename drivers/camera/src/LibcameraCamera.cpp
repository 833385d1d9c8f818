#include <algorithm>
#include <cstdint>
#include <map>
#include <mutex>
#include <poll.h>
#include <stdexcept>
#include <sys/mman.h>
#include <utility>
#include <vector>

#include <libcamera/camera.h>
#include <libcamera/camera_manager.h>
#include <libcamera/formats.h>
#include <libcamera/framebuffer.h>
#include <libcamera/framebuffer_allocator.h>
#include <libcamera/property_ids.h>
#include <libcamera/request.h>
#include <libcamera/stream.h>

#include <puppet/base/Log.hpp>
#include <puppet/drivers/EventFd.hpp>
#include <puppet/drivers/FrameDecode.hpp>
#include <puppet/drivers/LibcameraCamera.hpp>

namespace puppet::drivers {

namespace {

constexpr std::string_view kComponent = "camera";

std::optional<PixelFormat> formatOf(const libcamera::PixelFormat& f) {
    namespace fmt = libcamera::formats;
    if (f == fmt::RGB888) {
        return PixelFormat::Bgr24;  // DRM RGB888 is B, G, R in memory
    }
    if (f == fmt::BGR888) {
        return PixelFormat::Rgb24;
    }
    if (f == fmt::XRGB8888) {
        return PixelFormat::Bgrx32;
    }
    if (f == fmt::YUYV) {
        return PixelFormat::Yuyv;
    }
    if (f == fmt::NV12) {
        return PixelFormat::Nv12;
    }
    if (f == fmt::MJPEG) {
        return PixelFormat::Mjpeg;
    }
    return std::nullopt;
}

// One process-wide manager: libcamera allows a single CameraManager.
std::shared_ptr<libcamera::CameraManager> manager() {
    static std::mutex mutex;
    static std::weak_ptr<libcamera::CameraManager> shared;
    std::lock_guard lock(mutex);
    if (auto m = shared.lock()) {
        return m;
    }
    auto m = std::make_shared<libcamera::CameraManager>();
    if (const int r = m->start(); r < 0) {
        throw std::runtime_error("libcamera's camera manager does not start: " + errnoText(-r));
    }
    shared = m;
    return m;
}

// One mmap of a dmabuf, unmapped on destruction.
struct Mapping {
    Mapping(void* d, std::size_t n) : data(d), length(n) {}
    Mapping(const Mapping&) = delete;
    Mapping& operator=(const Mapping&) = delete;
    ~Mapping() { ::munmap(data, length); }
    void* data;
    std::size_t length;
};

}  // namespace

struct LibcameraCamera::Impl : std::enable_shared_from_this<LibcameraCamera::Impl> {
    Impl(EventLoop& l, LibcameraConfig c, LibcameraCamera& o)
        : loop(l),
          config(std::move(c)),
          owner(o),
          stillTimer(l, [this] { onStillTimeout(); }),
          frameTimer(l, [this] { onFrameTimeout(); }),
          reopenTimer(l, [this] { reopen(); }),
          retryTimer(l, [this] { retryRefused(); }),
          completedWatch(l, completedWake.fd(), POLLIN, [this](short) { drainCompleted(); }) {}
    ~Impl() { teardown(); }

    void setup();
    void teardown();
    Status start();
    void stop();
    bool rearm(libcamera::Request* r);
    void queue(libcamera::Request* r);
    // libcamera's thread:
    void requestComplete(libcamera::Request* r);
    void cameraRemoved(std::shared_ptr<libcamera::Camera> c);
    void cameraAdded(std::shared_ptr<libcamera::Camera> c);
    // The loop's thread:
    void drainCompleted();
    void process(libcamera::Request* r);
    void onStillTimeout();
    // A usable frame or still: the stream is alive (the watchdog starts over).
    void streamAlive() {
        frameTimer.start(config.frameTimeout);
        timeoutsInRow = 0;
    }
    void onFrameTimeout();
    void reopen();  // set up again after a teardown, retried until it works
    void retryRefused();
    void finishStill(Result<Frame> r);
    std::span<const std::uint8_t> bytesOf(libcamera::FrameBuffer* b);

    EventLoop& loop;
    LibcameraConfig config;
    LibcameraCamera& owner;
    std::shared_ptr<libcamera::CameraManager> cm;
    std::shared_ptr<libcamera::Camera> camera;
    std::string id;
    std::unique_ptr<libcamera::CameraConfiguration> cameraConfig;
    std::unique_ptr<libcamera::FrameBufferAllocator> allocator;
    std::vector<std::unique_ptr<libcamera::Request>> requests;
    std::map<const libcamera::FrameBuffer*, std::unique_ptr<Mapping>> mappings;
    libcamera::Stream* preview = nullptr;
    libcamera::Stream* still = nullptr;
    PixelFormat previewFormat = PixelFormat::Bgr24;
    PixelFormat stillFormat = PixelFormat::Bgr24;
    Size previewSize, stillSize;
    int previewStride = 0, stillStride = 0;
    std::size_t nextStillBuffer = 0;
    bool running = false;
    bool wantPreview = false;
    bool stillOnRequest = false;  // a still buffer is attached to a queued request
    StillHandler pendingStill;
    cv::Mat bgr;
    Timer stillTimer;
    Timer frameTimer;  // re-armed by every usable frame while running
    int timeoutsInRow = 0;
    Timer reopenTimer;
    // Requests the camera refused to queue: tried again every kRetry, so the pool of a few
    // requests does not shrink until the preview dies.
    static constexpr Duration kRetry = std::chrono::milliseconds(100);
    std::vector<libcamera::Request*> refused;
    Timer retryTimer;
    // Completed requests, from libcamera's thread to the loop without allocating per frame: a
    // ring sized in setup() (a request completes once per queueing and is requeued only after
    // the loop took it) and one eventfd wake-up. Guarded by completedMutex.
    std::mutex completedMutex;
    std::vector<libcamera::Request*> completed;
    std::size_t completedHead = 0;
    std::size_t completedCount = 0;
    std::uint64_t completedOverflow = 0;
    EventFd completedWake;
    FdWatch completedWatch;
};

void LibcameraCamera::Impl::setup() {
    cm = manager();
    auto cameras = cm->cameras();
    if (cameras.empty()) {
        throw std::runtime_error("libcamera lists no cameras");
    }
    for (const auto& c : cameras) {
        if (config.cameraId.empty() || c->id() == config.cameraId) {
            camera = c;
            break;
        }
    }
    if (!camera) {
        throw std::runtime_error("libcamera has no camera '" + config.cameraId + "'");
    }
    id = camera->id();
    if (const int r = camera->acquire(); r < 0) {
        camera.reset();
        throw std::runtime_error("camera " + id + " is busy: " + errnoText(-r));
    }
    cameraConfig = camera->generateConfiguration(
        {libcamera::StreamRole::Viewfinder, libcamera::StreamRole::StillCapture});
    if (!cameraConfig || cameraConfig->size() != 2) {
        teardown();
        throw std::runtime_error("camera " + id + " cannot stream a preview and stills together");
    }
    // Both streams show the sensor's whole picture when its size is known (LibcameraConfig).
    Size previewWanted = config.preview, stillWanted = config.still;
    if (const auto pixels = camera->properties().get(libcamera::properties::PixelArraySize)) {
        const Size sensor{static_cast<int>(pixels->width), static_cast<int>(pixels->height)};
        previewWanted = previewSizeAtLeast(sensor, config.preview);
        stillWanted = stillSizeWithin(sensor, config.still);
    }
    auto& vf = cameraConfig->at(0);
    vf.pixelFormat = libcamera::formats::RGB888;
    vf.size = libcamera::Size(static_cast<unsigned>(previewWanted.width),
                              static_cast<unsigned>(previewWanted.height));
    vf.bufferCount = 4;
    auto& st = cameraConfig->at(1);
    st.pixelFormat = libcamera::formats::RGB888;
    if (stillWanted.width > 0 && stillWanted.height > 0) {
        st.size = libcamera::Size(static_cast<unsigned>(stillWanted.width),
                                  static_cast<unsigned>(stillWanted.height));
    }
    st.bufferCount = 1;
    if (cameraConfig->validate() == libcamera::CameraConfiguration::Invalid) {
        teardown();
        throw std::runtime_error("camera " + id + " refuses every configuration we asked for");
    }
    const auto pf = formatOf(vf.pixelFormat);
    const auto sf = formatOf(st.pixelFormat);
    if (!pf || !sf) {
        const std::string names = vf.pixelFormat.toString() + ", " + st.pixelFormat.toString();
        teardown();
        throw std::runtime_error("camera " + id + " offers only formats we cannot read: " + names);
    }
    if (const int r = camera->configure(cameraConfig.get()); r < 0) {
        teardown();
        throw std::runtime_error("camera " + id + " cannot be configured: " + errnoText(-r));
    }
    previewFormat = *pf;
    stillFormat = *sf;
    preview = vf.stream();
    still = st.stream();
    previewSize = {static_cast<int>(vf.size.width), static_cast<int>(vf.size.height)};
    stillSize = {static_cast<int>(st.size.width), static_cast<int>(st.size.height)};
    previewStride = static_cast<int>(vf.stride);
    stillStride = static_cast<int>(st.stride);

    allocator = std::make_unique<libcamera::FrameBufferAllocator>(camera);
    for (libcamera::Stream* s : {preview, still}) {
        if (allocator->allocate(s) < 0) {
            teardown();
            throw std::runtime_error("camera " + id + ": cannot allocate buffers");
        }
        for (const auto& b : allocator->buffers(s)) {
            // The planes of one buffer share a dmabuf; map it once from 0 to its last byte.
            const auto& planes = b->planes();
            std::size_t length = 0;
            for (const auto& p : planes) {
                length = std::max<std::size_t>(length, std::size_t{p.offset} + p.length);
            }
            void* data = ::mmap(nullptr, length, PROT_READ, MAP_SHARED, planes[0].fd.get(), 0);
            if (data == MAP_FAILED) {
                teardown();
                throw std::runtime_error("camera " + id + ": cannot map a buffer");
            }
            mappings[b.get()] = std::make_unique<Mapping>(data, length);
        }
    }
    for (const auto& b : allocator->buffers(preview)) {
        auto r = camera->createRequest(requests.size());
        if (!r || r->addBuffer(preview, b.get()) < 0) {
            teardown();
            throw std::runtime_error("camera " + id + ": cannot create a request");
        }
        requests.push_back(std::move(r));
    }
    {
        std::lock_guard lock(completedMutex);
        completed.assign(2 * requests.size(), nullptr);  // headroom for late completions
        completedHead = completedCount = 0;
    }
    camera->requestCompleted.connect(this, &Impl::requestComplete);
    log::info(kComponent,
              "libcamera " + id + ": preview " + vf.toString() + ", still " + st.toString());
}

void LibcameraCamera::Impl::teardown() {
    // stop() first: libcamera then cancels every queued request before the requests and their
    // buffers go. (libcamera forces a removed camera out of Running, so there it does nothing; a
    // completion that still reaches the ring is dropped by drainCompleted(), not dereferenced.)
    stop();
    if (camera) {
        camera->requestCompleted.disconnect(this);
    }
    {
        std::lock_guard lock(completedMutex);
        completedCount = 0;
    }
    requests.clear();
    mappings.clear();
    allocator.reset();
    cameraConfig.reset();
    if (camera) {
        camera->release();
        camera.reset();
    }
    preview = still = nullptr;
}

Status LibcameraCamera::Impl::start() {
    if (running) {
        return {};
    }
    if (!camera) {
        return fail(Errc::DeviceError, "the camera is not connected");
    }
    if (const int r = camera->start(); r < 0) {
        return fail(Errc::DeviceError, "camera " + id + " does not start: " + errnoText(-r));
    }
    running = true;
    frameTimer.start(config.frameTimeout);
    for (auto& r : requests) {
        // Cancelled by the last stop() (or completed while stopping): libcamera refuses a
        // request that was not reused.
        if (!rearm(r.get())) {
            owner.report(DeviceEventKind::Error, "camera " + id + ": a request cannot be reused",
                         loop.now());
            continue;
        }
        queue(r.get());
    }
    return {};
}

void LibcameraCamera::Impl::stop() {
    if (running && camera) {
        running = false;
        camera->stop();  // completes (cancels) every queued request before returning
    }
    stillOnRequest = false;
    refused.clear();  // start() queues every request afresh
    retryTimer.stop();
    frameTimer.stop();
    // What the stopped session completed is stale: start() requeues those requests itself.
    std::lock_guard lock(completedMutex);
    completedCount = 0;
}

bool LibcameraCamera::Impl::rearm(libcamera::Request* r) {
    if (r->findBuffer(still) == nullptr && r->findBuffer(preview) != nullptr) {
        r->reuse(libcamera::Request::ReuseBuffers);  // keeps its preview buffer
        return true;
    }
    // Back to the preview buffer alone: the still buffer rides on one request at a time and
    // queue() adds it to the next one when a still is wanted.
    r->reuse(libcamera::Request::Default);
    const auto& buffers = allocator->buffers(preview);
    return r->cookie() < buffers.size() && r->addBuffer(preview, buffers[r->cookie()].get()) == 0;
}

void LibcameraCamera::Impl::queue(libcamera::Request* r) {
    bool attached = false;
    if (pendingStill && !stillOnRequest) {
        const auto& buffers = allocator->buffers(still);
        if (r->addBuffer(still, buffers[nextStillBuffer % buffers.size()].get()) == 0) {
            stillOnRequest = attached = true;
            ++nextStillBuffer;
        }
    }
    if (camera->queueRequest(r) < 0) {
        if (refused.empty()) {
            log::warning(kComponent, "camera " + id + ": a request was refused; trying again");
        }
        if (attached) {
            // The still buffer comes off again: it rides on the next request that is queued.
            r->reuse(libcamera::Request::Default);
            const auto& buffers = allocator->buffers(preview);
            if (r->cookie() < buffers.size()) {
                (void)r->addBuffer(preview, buffers[r->cookie()].get());
            }
            stillOnRequest = false;
        }
        if (std::find(refused.begin(), refused.end(), r) == refused.end()) {
            refused.push_back(r);
        }
        retryTimer.start(kRetry);
    }
}

void LibcameraCamera::Impl::retryRefused() {
    if (!running || !camera) {
        return;
    }
    if (!wantPreview && !pendingStill) {
        stop();  // nothing wanted any more: the next start() queues every request afresh
        return;
    }
    std::vector<libcamera::Request*> again;
    again.swap(refused);
    for (libcamera::Request* r : again) {
        queue(r);  // refused again: back on the list, the timer rearmed
    }
}

void LibcameraCamera::Impl::requestComplete(libcamera::Request* r) {
    // libcamera's thread: only the pointer is handed over; the loop checks it is still ours
    // before touching the request.
    {
        std::lock_guard lock(completedMutex);
        if (completedCount == completed.size()) {
            ++completedOverflow;
            return;
        }
        completed[(completedHead + completedCount) % completed.size()] = r;
        ++completedCount;
    }
    completedWake.signal();
}

void LibcameraCamera::Impl::drainCompleted() {
    completedWake.drain();
    // The frame or still handler may destroy the camera; the Impl stays until this returns.
    const auto self = shared_from_this();
    for (;;) {
        libcamera::Request* r = nullptr;
        std::uint64_t overflow = 0;
        {
            std::lock_guard lock(completedMutex);
            overflow = std::exchange(completedOverflow, 0);
            if (completedCount > 0) {
                r = completed[completedHead];
                completedHead = (completedHead + 1) % completed.size();
                --completedCount;
            }
        }
        if (overflow > 0) {
            owner.report(
                DeviceEventKind::Error,
                "camera " + id + ": " + std::to_string(overflow) + " completed requests were lost",
                loop.now());
        }
        if (r == nullptr) {
            return;
        }
        // A request torn down (camera removed) or of another camera is not dereferenced.
        if (std::any_of(requests.begin(), requests.end(),
                        [r](const auto& own) { return own.get() == r; })) {
            process(r);
        }
    }
}

std::span<const std::uint8_t> LibcameraCamera::Impl::bytesOf(libcamera::FrameBuffer* b) {
    const auto it = mappings.find(b);
    if (it == mappings.end()) {
        return {};
    }
    std::size_t used = 0;
    const auto& meta = b->metadata();
    const auto& planes = b->planes();
    for (std::size_t i = 0; i < planes.size(); ++i) {
        used =
            std::max<std::size_t>(used, std::size_t{planes[i].offset} + meta.planes()[i].bytesused);
    }
    return {static_cast<const std::uint8_t*>(it->second->data), std::min(used, it->second->length)};
}

void LibcameraCamera::Impl::process(libcamera::Request* r) {
    if (!running) {
        return;  // cancelled by stop(): start() requeues it
    }
    const Instant now = loop.now();
    if (r->status() == libcamera::Request::RequestCancelled) {
        // The pipeline dropped it while running: requeued, or the preview would lose one of its
        // few requests each time; a still it carried goes on the next request (queue()).
        if (r->findBuffer(still) != nullptr) {
            stillOnRequest = false;
        }
        owner.reportDropped("camera " + id + ": a request was cancelled", now);
        if ((wantPreview || pendingStill) && rearm(r)) {
            queue(r);
        }
        return;
    }
    libcamera::FrameBuffer* stillBuffer = r->findBuffer(still);
    if (stillBuffer != nullptr) {
        stillOnRequest = false;  // back, whether or not anyone still waits for it (a timeout)
    }
    // A buffer the pipeline could not fill (FrameError) or dropped (FrameCancelled) is no
    // picture: the still waits for the next request, which carries its buffer again.
    const auto filled = [](const libcamera::FrameBuffer* b) {
        return b->metadata().status == libcamera::FrameMetadata::FrameSuccess;
    };
    if (stillBuffer != nullptr && pendingStill && !filled(stillBuffer)) {
        owner.reportDropped("camera " + id + ": a still frame was damaged", now);
        stillBuffer = nullptr;
    }
    if (libcamera::FrameBuffer* b = stillBuffer; b && pendingStill) {
        Frame f;
        f.time = plausibleTimestamp(
            fromNanoseconds(static_cast<std::int64_t>(b->metadata().timestamp)), now);
        f.sequence = b->metadata().sequence;
        auto s = decodeFrame(stillFormat, bytesOf(b), stillSize.width, stillSize.height,
                             stillStride, f.bgr);
        if (s) {
            streamAlive();
            finishStill(std::move(f));
        } else {
            finishStill(tl::unexpected(s.error()));
        }
    }
    if (libcamera::FrameBuffer* b = r->findBuffer(preview); b && wantPreview && !filled(b)) {
        owner.reportDropped("camera frame skipped: the pipeline flagged it", now);
    } else if (b && wantPreview) {
        if (auto s = decodeFrame(previewFormat, bytesOf(b), previewSize.width, previewSize.height,
                                 previewStride, bgr);
            s) {
            owner.decodedFrame();
            streamAlive();
            owner.emitFrame(
                Frame{bgr,
                      plausibleTimestamp(
                          fromNanoseconds(static_cast<std::int64_t>(b->metadata().timestamp)), now),
                      b->metadata().sequence});
        } else {
            owner.reportDropped("camera frame skipped: " + s.error().message, now);
        }
    } else if (b && filled(b)) {  // not shown (only a still is wanted), but the stream lives
        streamAlive();
    }
    if (!running) {
        return;  // the handler stopped the preview
    }
    if (!wantPreview && !pendingStill) {
        stop();
        return;
    }
    if (!rearm(r)) {
        owner.report(DeviceEventKind::Error, "camera " + id + ": a request cannot be reused", now);
        return;
    }
    queue(r);
}

void LibcameraCamera::Impl::cameraRemoved(std::shared_ptr<libcamera::Camera> c) {
    std::weak_ptr<Impl> self = weak_from_this();
    const std::string removed = c->id();
    loop.post([self, removed] {
        auto impl = self.lock();
        if (!impl || !impl->camera || removed != impl->id) {
            return;
        }
        impl->teardown();
        impl->owner.report(
            DeviceEventKind::Disconnected,
            "camera " + removed + " was removed; the kiosk keeps running and waits for it",
            impl->loop.now());
        impl->finishStill(fail(Errc::DeviceError, "the camera went away"));
    });
}

void LibcameraCamera::Impl::cameraAdded(std::shared_ptr<libcamera::Camera> c) {
    std::weak_ptr<Impl> self = weak_from_this();
    const std::string added = c->id();
    loop.post([self, added] {
        auto impl = self.lock();
        if (!impl || impl->camera || added != impl->id) {
            return;
        }
        try {
            impl->setup();
        } catch (const std::exception& e) {
            // Still enumerating or busy: libcamera says "added" only once, so look again.
            impl->owner.report(DeviceEventKind::Error, std::string(e.what()) + "; trying again",
                               impl->loop.now());
            impl->reopenTimer.start(impl->config.reconnectInterval);
            return;
        }
        impl->owner.report(DeviceEventKind::Reconnected, "camera " + added + " is back",
                           impl->loop.now());
        if (impl->wantPreview) {
            if (auto s = impl->start(); !s) {
                impl->owner.report(DeviceEventKind::Error, s.error().message, impl->loop.now());
            }
        }
    });
}

void LibcameraCamera::Impl::finishStill(Result<Frame> result) {
    stillTimer.stop();
    auto done = std::move(pendingStill);
    pendingStill = nullptr;
    if (done) {
        done(std::move(result));
    }
}

void LibcameraCamera::Impl::onFrameTimeout() {
    if (!running || !camera) {
        return;
    }
    ++timeoutsInRow;
    const std::string waited =
        std::to_string(static_cast<long long>(toMilliseconds(config.frameTimeout)));
    if (timeoutsInRow >= config.timeoutsBeforeReopen) {
        // Gone as far as the kiosk is concerned (the camera-gone picture), until set up again.
        const std::string why = "no usable frame from camera " + id + " for " + waited + " ms, " +
                                std::to_string(timeoutsInRow) +
                                " times in a row; setting it up again";
        timeoutsInRow = 0;
        teardown();
        owner.report(DeviceEventKind::Disconnected, why, loop.now());
        reopen();
        return;
    }
    owner.report(
        DeviceEventKind::Timeout,
        "no usable frame from camera " + id + " for " + waited + " ms; restarting the stream",
        loop.now());
    stop();
    if (auto st = start(); !st) {
        teardown();
        owner.report(DeviceEventKind::Disconnected, st.error().message + "; setting it up again",
                     loop.now());
        reopenTimer.start(config.reconnectInterval);
    }
}

void LibcameraCamera::Impl::reopen() {
    if (camera) {
        return;
    }
    try {
        setup();
    } catch (const std::exception& e) {
        log::debug(kComponent, std::string("camera not set up yet: ") + e.what());
        reopenTimer.start(config.reconnectInterval);
        return;
    }
    if (wantPreview || pendingStill) {
        if (auto st = start(); !st) {
            log::debug(kComponent, "camera set up but not started: " + st.error().message);
            teardown();
            reopenTimer.start(config.reconnectInterval);
            return;
        }
    }
    owner.report(DeviceEventKind::Reconnected, "camera " + id + " is set up again", loop.now());
}

void LibcameraCamera::Impl::onStillTimeout() {
    finishStill(fail(Errc::DeviceError, "no still from camera " + id + " in time"));
}

LibcameraCamera::LibcameraCamera(EventLoop& loop, const LibcameraConfig& config)
    : impl_(std::make_shared<Impl>(loop, config, *this)) {
    impl_->setup();
    impl_->cm->cameraRemoved.connect(impl_.get(), &Impl::cameraRemoved);
    impl_->cm->cameraAdded.connect(impl_.get(), &Impl::cameraAdded);
}

LibcameraCamera::~LibcameraCamera() {
    impl_->cm->cameraRemoved.disconnect(impl_.get());
    impl_->cm->cameraAdded.disconnect(impl_.get());
    impl_->teardown();
}

std::vector<std::string> LibcameraCamera::listCameras() {
    std::vector<std::string> ids;
    for (const auto& c : manager()->cameras()) {
        ids.push_back(c->id());
    }
    return ids;
}

std::string LibcameraCamera::description() const {
    return "libcamera " + impl_->id + " (preview " + std::to_string(impl_->previewSize.width) +
           "x" + std::to_string(impl_->previewSize.height) + ", still " +
           std::to_string(impl_->stillSize.width) + "x" + std::to_string(impl_->stillSize.height) +
           ")" + (impl_->camera ? "" : " [disconnected]");
}

bool LibcameraCamera::connected() const {
    return impl_->camera != nullptr;
}

bool LibcameraCamera::previewWanted() const {
    return impl_->wantPreview;
}

Status LibcameraCamera::startPreview() {
    impl_->wantPreview = true;
    impl_->timeoutsInRow = 0;  // a stall hours ago does not count toward this one
    return impl_->start();
}

void LibcameraCamera::stopPreview() {
    impl_->wantPreview = false;
    if (!impl_->pendingStill) {
        impl_->stop();
    }
}

Status LibcameraCamera::captureStill(StillHandler done) {
    if (impl_->pendingStill) {
        return fail(Errc::InvalidArgument, "a still is already being taken");
    }
    if (!impl_->camera) {
        return fail(Errc::DeviceError, "the camera is not connected");
    }
    impl_->pendingStill = std::move(done);
    impl_->stillTimer.start(impl_->config.stillTimeout);
    if (!impl_->running) {
        if (auto s = impl_->start(); !s) {
            impl_->pendingStill = nullptr;
            impl_->stillTimer.stop();
            return s;
        }
    }
    // The still buffer goes onto the next request that is requeued.
    return {};
}

}  // namespace puppet::drivers
