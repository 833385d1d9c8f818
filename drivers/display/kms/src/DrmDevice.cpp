#include "DrmDevice.hpp"

#include <cerrno>
#include <cstring>
#include <drm_fourcc.h>
#include <fcntl.h>
#include <string>
#include <unistd.h>
#include <vector>

#include <puppet/base/Log.hpp>

namespace puppet::display::kms {

namespace {

struct ResourcesDeleter {
    void operator()(drmModeRes* r) const { drmModeFreeResources(r); }
};
struct ConnectorDeleter {
    void operator()(drmModeConnector* c) const { drmModeFreeConnector(c); }
};
struct EncoderDeleter {
    void operator()(drmModeEncoder* e) const { drmModeFreeEncoder(e); }
};
struct PlaneResourcesDeleter {
    void operator()(drmModePlaneRes* p) const { drmModeFreePlaneResources(p); }
};
struct PlaneDeleter {
    void operator()(drmModePlane* p) const { drmModeFreePlane(p); }
};
struct ObjectPropertiesDeleter {
    void operator()(drmModeObjectProperties* p) const { drmModeFreeObjectProperties(p); }
};
struct PropertyDeleter {
    void operator()(drmModePropertyRes* p) const { drmModeFreeProperty(p); }
};
struct AtomicDeleter {
    void operator()(drmModeAtomicReq* r) const { drmModeAtomicFree(r); }
};
using Resources = std::unique_ptr<drmModeRes, ResourcesDeleter>;
using Connector = std::unique_ptr<drmModeConnector, ConnectorDeleter>;
using Encoder = std::unique_ptr<drmModeEncoder, EncoderDeleter>;
using PlaneResources = std::unique_ptr<drmModePlaneRes, PlaneResourcesDeleter>;
using Plane = std::unique_ptr<drmModePlane, PlaneDeleter>;
using ObjectProperties = std::unique_ptr<drmModeObjectProperties, ObjectPropertiesDeleter>;
using Property = std::unique_ptr<drmModePropertyRes, PropertyDeleter>;
using AtomicReq = std::unique_ptr<drmModeAtomicReq, AtomicDeleter>;

std::string errnoText(int e) {
    return std::strerror(e);
}

double refresh(const drmModeModeInfo& m) {
    if (m.htotal == 0 || m.vtotal == 0) {
        return m.vrefresh;
    }
    double hz = m.clock * 1000.0 / (static_cast<double>(m.htotal) * m.vtotal);
    if (m.flags & DRM_MODE_FLAG_INTERLACE) {
        hz *= 2;
    }
    return hz;
}

std::string connectorName(const drmModeConnector& c) {
    const char* type = drmModeGetConnectorTypeName(c.connector_type);
    return std::string(type != nullptr ? type : "Unknown") + "-" +
           std::to_string(c.connector_type_id);
}

// The id of the property `name` on a DRM object, 0 if it has none.
std::uint32_t propertyId(int fd, std::uint32_t object, std::uint32_t type, const char* name,
                         std::uint64_t* value = nullptr) {
    ObjectProperties props(drmModeObjectGetProperties(fd, object, type));
    if (!props) {
        return 0;
    }
    for (std::uint32_t i = 0; i < props->count_props; ++i) {
        Property p(drmModeGetProperty(fd, props->props[i]));
        if (p && std::strcmp(p->name, name) == 0) {
            if (value != nullptr) {
                *value = props->prop_values[i];
            }
            return p->prop_id;
        }
    }
    return 0;
}

// The framebuffer cached on a buffer object: removed when gbm destroys the bo.
struct CachedFb {
    int fd;
    std::uint32_t fb;
};

void destroyCachedFb(gbm_bo*, void* data) {
    auto* c = static_cast<CachedFb*>(data);
    if (c->fb != 0) {
        drmModeRmFB(c->fd, c->fb);
    }
    delete c;
}

gbm_bo* asBo(BufferId b) {
    return reinterpret_cast<gbm_bo*>(b);
}

// Cards to try: the configured one, or /dev/dri/card0..15.
std::vector<std::string> candidateCards(const std::string& configured) {
    if (!configured.empty() && configured != "auto") {
        return {configured};
    }
    std::vector<std::string> out;
    for (int i = 0; i < 16; ++i) {
        out.push_back("/dev/dri/card" + std::to_string(i));
    }
    return out;
}

}  // namespace

UniqueFd::~UniqueFd() {
    if (fd_ >= 0) {
        ::close(fd_);
    }
}

UniqueFd& UniqueFd::operator=(UniqueFd&& o) noexcept {
    if (this != &o) {
        if (fd_ >= 0) {
            ::close(fd_);
        }
        fd_ = o.release();
    }
    return *this;
}

double DrmDevice::refreshHz() const {
    return refresh(mode_);
}

Result<std::unique_ptr<DrmDevice>> DrmDevice::open(const DisplayConfig& config) {
    std::unique_ptr<DrmDevice> d(new DrmDevice());
    std::string tried;
    Resources res;
    std::vector<ConnectorInfo> infos;
    std::vector<Connector> connectors;
    std::string card;
    for (const std::string& path : candidateCards(config.kmsDevice)) {
        UniqueFd fd(::open(path.c_str(), O_RDWR | O_CLOEXEC));
        if (fd.get() < 0) {
            if (errno != ENOENT || path == config.kmsDevice) {
                tried += path + ": " + errnoText(errno) + "; ";
            }
            continue;
        }
        Resources r(drmModeGetResources(fd.get()));
        if (!r) {
            tried += path + ": no KMS resources (a render-only GPU); ";
            continue;
        }
        std::vector<ConnectorInfo> list;
        std::vector<Connector> conns;
        for (int i = 0; i < r->count_connectors; ++i) {
            Connector c(drmModeGetConnector(fd.get(), r->connectors[i]));
            if (!c) {
                continue;
            }
            ConnectorInfo info;
            info.id = c->connector_id;
            info.name = connectorName(*c);
            info.connected = c->connection == DRM_MODE_CONNECTED;
            for (int m = 0; m < c->count_modes; ++m) {
                const drmModeModeInfo& mi = c->modes[m];
                info.modes.push_back({mi.hdisplay, mi.vdisplay, refresh(mi),
                                      (mi.type & DRM_MODE_TYPE_PREFERRED) != 0,
                                      (mi.flags & DRM_MODE_FLAG_INTERLACE) != 0});
            }
            for (int e = 0; e < c->count_encoders; ++e) {
                Encoder enc(drmModeGetEncoder(fd.get(), c->encoders[e]));
                if (enc) {
                    info.possibleCrtcs |= enc->possible_crtcs;
                }
            }
            if (c->encoder_id != 0) {
                Encoder enc(drmModeGetEncoder(fd.get(), c->encoder_id));
                for (int k = 0; enc && k < r->count_crtcs; ++k) {
                    if (r->crtcs[k] == enc->crtc_id) {
                        info.currentCrtc = k;
                    }
                }
            }
            list.push_back(std::move(info));
            conns.push_back(std::move(c));
        }
        bool anyConnected = false;
        for (const auto& i : list) {
            anyConnected = anyConnected || i.connected;
        }
        if (!anyConnected && (config.kmsDevice.empty() || config.kmsDevice == "auto")) {
            tried += path + ": nothing connected; ";
            continue;
        }
        d->fd_ = std::move(fd);
        res = std::move(r);
        infos = std::move(list);
        connectors = std::move(conns);
        card = path;
        break;
    }
    if (d->fd_.get() < 0) {
        return fail(Errc::NotFound, "no DRM/KMS card with a display (" +
                                        (tried.empty() ? std::string("no /dev/dri/card*") : tried) +
                                        ")");
    }
    const int fd = d->fd_.get();
    auto choice = chooseOutput(infos, config.kmsConnector, config.kmsMode);
    if (!choice) {
        return fail(choice.error().code, card + ": " + choice.error().message);
    }
    const drmModeConnector& conn = *connectors[choice->connector];
    d->connectorId_ = conn.connector_id;
    d->mode_ = conn.modes[choice->mode];
    auto crtcIndex =
        chooseCrtc(infos[choice->connector], static_cast<std::uint32_t>(res->count_crtcs));
    if (!crtcIndex) {
        return tl::unexpected(crtcIndex.error());
    }
    d->crtcId_ = res->crtcs[*crtcIndex];
    d->savedCrtc_.reset(drmModeGetCrtc(fd, d->crtcId_));
    d->description_ = card + " " + infos[choice->connector].name + " " +
                      describe(infos[choice->connector].modes[choice->mode]);

    // Atomic when the driver offers it and every property we set exists.
    if (drmSetClientCap(fd, DRM_CLIENT_CAP_UNIVERSAL_PLANES, 1) == 0 &&
        drmSetClientCap(fd, DRM_CLIENT_CAP_ATOMIC, 1) == 0) {
        PlaneResources planes(drmModeGetPlaneResources(fd));
        for (std::uint32_t i = 0; planes && i < planes->count_planes && d->planeId_ == 0; ++i) {
            Plane p(drmModeGetPlane(fd, planes->planes[i]));
            std::uint64_t type = 0;
            if (p && (p->possible_crtcs >> *crtcIndex & 1u) != 0 &&
                propertyId(fd, p->plane_id, DRM_MODE_OBJECT_PLANE, "type", &type) != 0 &&
                type == DRM_PLANE_TYPE_PRIMARY) {
                d->planeId_ = p->plane_id;
            }
        }
        if (d->planeId_ != 0) {
            if (auto st = d->findAtomicProperties(); st) {
                d->atomic_ = true;
            } else {
                log::info("display", "legacy KMS: " + st.error().message);
            }
        }
    }
    if (d->atomic_ &&
        drmModeCreatePropertyBlob(fd, &d->mode_, sizeof d->mode_, &d->modeBlob_) != 0) {
        log::info("display", "legacy KMS: cannot create the mode blob");
        d->atomic_ = false;
    }

    d->gbm_.reset(gbm_create_device(fd));
    if (!d->gbm_) {
        return fail(Errc::DeviceError, card + ": gbm_create_device failed");
    }
    d->surface_.reset(gbm_surface_create(d->gbm_.get(), d->mode_.hdisplay, d->mode_.vdisplay,
                                         d->format_, GBM_BO_USE_SCANOUT | GBM_BO_USE_RENDERING));
    if (!d->surface_) {
        return fail(Errc::DeviceError, card + ": gbm_surface_create " +
                                           std::to_string(d->mode_.hdisplay) + "x" +
                                           std::to_string(d->mode_.vdisplay) + " failed");
    }
    return d;
}

void DrmDevice::restoreCrtc() {
    const int fd = fd_.get();
    if (fd >= 0 && savedCrtc_) {
        if (savedCrtc_->mode_valid != 0 && savedCrtc_->buffer_id != 0) {
            drmModeSetCrtc(fd, savedCrtc_->crtc_id, savedCrtc_->buffer_id, savedCrtc_->x,
                           savedCrtc_->y, &connectorId_, 1, &savedCrtc_->mode);
        } else {
            // It was off (no console on it): off again, not showing our last frame.
            drmModeSetCrtc(fd, savedCrtc_->crtc_id, 0, 0, 0, nullptr, 0, nullptr);
        }
    }
    savedCrtc_.reset();
}

DrmDevice::~DrmDevice() {
    restoreCrtc();
    const int fd = fd_.get();
    if (fd >= 0 && modeBlob_ != 0) {
        drmModeDestroyPropertyBlob(fd, modeBlob_);
    }
}

Status DrmDevice::findAtomicProperties() {
    const int fd = fd_.get();
    Props p;
    p.connectorCrtcId = propertyId(fd, connectorId_, DRM_MODE_OBJECT_CONNECTOR, "CRTC_ID");
    p.crtcModeId = propertyId(fd, crtcId_, DRM_MODE_OBJECT_CRTC, "MODE_ID");
    p.crtcActive = propertyId(fd, crtcId_, DRM_MODE_OBJECT_CRTC, "ACTIVE");
    AtomicFlip::PlaneProps& q = p.plane;
    const std::pair<std::uint32_t*, const char*> plane[] = {
        {&q.fbId, "FB_ID"},   {&q.crtcId, "CRTC_ID"}, {&q.srcX, "SRC_X"},   {&q.srcY, "SRC_Y"},
        {&q.srcW, "SRC_W"},   {&q.srcH, "SRC_H"},     {&q.crtcX, "CRTC_X"}, {&q.crtcY, "CRTC_Y"},
        {&q.crtcW, "CRTC_W"}, {&q.crtcH, "CRTC_H"}};
    for (const auto& [id, name] : plane) {
        *id = propertyId(fd, planeId_, DRM_MODE_OBJECT_PLANE, name);
        if (*id == 0) {
            return fail(Errc::Unsupported, std::string("the primary plane has no ") + name);
        }
    }
    if (p.connectorCrtcId == 0 || p.crtcModeId == 0 || p.crtcActive == 0) {
        return fail(Errc::Unsupported, "connector or CRTC lacks atomic properties");
    }
    props_ = p;
    flip_ = AtomicFlip(planeId_, p.plane, crtcId_, mode_.hdisplay, mode_.vdisplay);
    return {};
}

bool DrmDevice::hasFreeBuffers() const {
    return gbm_surface_has_free_buffers(surface_.get()) > 0;
}

Result<BufferId> DrmDevice::lockFrontBuffer() {
    gbm_bo* bo = gbm_surface_lock_front_buffer(surface_.get());
    if (bo == nullptr) {
        return fail(Errc::DeviceError, "gbm_surface_lock_front_buffer: no buffer (swap first)");
    }
    return reinterpret_cast<BufferId>(bo);
}

void DrmDevice::releaseBuffer(BufferId buffer) {
    gbm_surface_release_buffer(surface_.get(), asBo(buffer));
}

FramebufferId DrmDevice::cachedFramebuffer(BufferId buffer) const {
    const auto* c = static_cast<const CachedFb*>(gbm_bo_get_user_data(asBo(buffer)));
    return c != nullptr ? c->fb : 0;
}

Result<FramebufferId> DrmDevice::addFramebuffer(BufferId buffer) {
    gbm_bo* bo = asBo(buffer);
    std::uint32_t handles[4] = {}, strides[4] = {}, offsets[4] = {};
    std::uint64_t modifiers[4] = {};
    const int planes = gbm_bo_get_plane_count(bo);
    const std::uint64_t modifier = gbm_bo_get_modifier(bo);
    for (int i = 0; i < planes && i < 4; ++i) {
        handles[i] = gbm_bo_get_handle_for_plane(bo, i).u32;
        strides[i] = gbm_bo_get_stride_for_plane(bo, i);
        offsets[i] = gbm_bo_get_offset(bo, i);
        modifiers[i] = modifier;
    }
    std::uint32_t fb = 0;
    int err = -1;
    if (modifier != DRM_FORMAT_MOD_INVALID) {
        err = drmModeAddFB2WithModifiers(fd_.get(), gbm_bo_get_width(bo), gbm_bo_get_height(bo),
                                         gbm_bo_get_format(bo), handles, strides, offsets,
                                         modifiers, &fb, DRM_MODE_FB_MODIFIERS);
    }
    if (err != 0) {
        err = drmModeAddFB2(fd_.get(), gbm_bo_get_width(bo), gbm_bo_get_height(bo),
                            gbm_bo_get_format(bo), handles, strides, offsets, &fb, 0);
    }
    if (err != 0) {
        return fail(Errc::DeviceError, "drmModeAddFB2: " + errnoText(errno));
    }
    gbm_bo_set_user_data(bo, new CachedFb{fd_.get(), fb}, destroyCachedFb);
    return fb;
}

// The mode set goes through libdrm (it happens once); flips use the prepared request.
Status DrmDevice::modesetAtomic(FramebufferId fb) {
    AtomicReq req(drmModeAtomicAlloc());
    if (!req) {
        return fail(Errc::DeviceError, "drmModeAtomicAlloc failed");
    }
    drmModeAtomicReq* r = req.get();
    drmModeAtomicAddProperty(r, connectorId_, props_.connectorCrtcId, crtcId_);
    drmModeAtomicAddProperty(r, crtcId_, props_.crtcModeId, modeBlob_);
    drmModeAtomicAddProperty(r, crtcId_, props_.crtcActive, 1);
    const auto& ids = flip_.props();
    const auto& values = flip_.values();
    for (std::size_t i = 0; i < AtomicFlip::kProps; ++i) {
        drmModeAtomicAddProperty(r, flip_.plane(), ids[i], i == 0 ? fb : values[i]);
    }
    if (drmModeAtomicCommit(fd_.get(), r, DRM_MODE_ATOMIC_ALLOW_MODESET, nullptr) != 0) {
        return fail(Errc::DeviceError, "atomic modeset: " + errnoText(errno));
    }
    return {};
}

Status DrmDevice::flipAtomic(FramebufferId fb) {
    drm_mode_atomic request =
        flip_.request(fb, DRM_MODE_ATOMIC_NONBLOCK | DRM_MODE_PAGE_FLIP_EVENT);
    if (drmIoctl(fd_.get(), DRM_IOCTL_MODE_ATOMIC, &request) != 0) {
        return fail(Errc::DeviceError, "atomic flip: " + errnoText(errno));
    }
    return {};
}

Status DrmDevice::modesetLegacy(FramebufferId fb) {
    if (drmModeSetCrtc(fd_.get(), crtcId_, fb, 0, 0, &connectorId_, 1, &mode_) != 0) {
        return fail(Errc::DeviceError, "drmModeSetCrtc: " + errnoText(errno));
    }
    return {};
}

Status DrmDevice::flipLegacy(FramebufferId fb) {
    if (drmModePageFlip(fd_.get(), crtcId_, fb, DRM_MODE_PAGE_FLIP_EVENT, nullptr) != 0) {
        return fail(Errc::DeviceError, "drmModePageFlip: " + errnoText(errno));
    }
    return {};
}

// Flip events carry no user data of ours: one flip is in flight at a time, and the callback of
// the handleEvents() call that reads it is the one to run.
thread_local const std::function<void()>* DrmDevice::current_ = nullptr;

Status DrmDevice::handleEvents(const std::function<void()>& onFlip) {
    drmEventContext ctx{};
    ctx.version = 2;
    ctx.page_flip_handler = [](int, unsigned int, unsigned int, unsigned int, void*) {
        if (current_ != nullptr && *current_) {
            (*current_)();
        }
    };
    current_ = &onFlip;
    const int err = drmHandleEvent(fd_.get(), &ctx);
    current_ = nullptr;
    if (err != 0) {
        return fail(Errc::DeviceError, "drmHandleEvent: " + errnoText(errno));
    }
    return {};
}

}  // namespace puppet::display::kms
