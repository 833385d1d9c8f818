#pragma once

// The page-flip loop of the KMS display (kmscube's drm-atomic / drm-legacy), over a KmsDevice:
// - the first frame sets the mode, every later frame queues a page flip with an event;
// - a frame waits for the previous flip before queuing the next (one flip in flight; vsync);
// - the buffer that was on screen is released to the surface only after the flip that
//   replaced it completed;
// - framebuffers are created once per buffer object and cached on it;
// - atomic first; when the driver refuses an atomic commit, legacy from then on (logged);
// - a flip whose event has not come for kMissedFlipsBeforeModeset waits in a row is taken as
//   done (its event lost) and the next frame sets the mode again, which needs no event: a lost
//   event must not leave every later frame waiting out the timeout.

#include <chrono>
#include <cstdint>

#include <puppet/base/Result.hpp>
#include <puppet/display/kms/KmsDevice.hpp>

namespace puppet::display::kms {

class Presenter {
public:
    explicit Presenter(KmsDevice& device, bool preferAtomic = true);
    ~Presenter();  // waits (bounded) for a pending flip, then releases every buffer
    Presenter(const Presenter&) = delete;
    Presenter& operator=(const Presenter&) = delete;

    static constexpr int kMissedFlipsBeforeModeset = 2;

    // Call after eglSwapBuffers: shows the new front buffer.
    Status present(std::chrono::milliseconds flipTimeout = std::chrono::milliseconds(500));
    // Blocks until no flip is pending (or the timeout passes: an error).
    Status waitForFlip(std::chrono::milliseconds timeout);
    // waitForFlip, counting the waits that time out: after kMissedFlipsBeforeModeset in a row
    // the flip's event is taken as lost (its buffer counts as on screen, the next present()
    // sets the mode again) and this succeeds. present() waits this way, and so must a display
    // that waits for a free buffer before drawing (else a lost event fails every frame).
    Status awaitFlip(std::chrono::milliseconds timeout);
    // Handles flip events that are ready, without blocking (for an external poll() loop on
    // eventFd()).
    Status dispatch();

    bool flipPending() const { return pending_ != 0; }
    bool atomic() const { return atomic_; }
    bool modeSet() const { return modeSet_; }
    std::uint64_t flips() const { return flips_; }
    BufferId onScreen() const { return scanout_; }

private:
    void flipped();

    KmsDevice& device_;
    bool atomic_;
    bool modeSet_ = false;
    BufferId scanout_ = 0;  // on screen now
    BufferId pending_ = 0;  // queued flip, on screen after its event
    std::uint64_t flips_ = 0;
    int missedFlips_ = 0;      // waits in a row that timed out
    bool recovering_ = false;  // a flip was taken as lost: the next modeset may meet EBUSY
};

}  // namespace puppet::display::kms
