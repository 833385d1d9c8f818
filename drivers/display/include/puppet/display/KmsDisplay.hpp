#pragma once

// The board's display: DRM/KMS with GBM buffers and EGL on them (kmscube's structure). The
// connector and mode come from the board config (DisplayConfig::kms*), the panel rotation is
// applied in clip space, frames are shown with page flips on vsync (atomic, legacy fallback),
// every libdrm, gbm and EGL handle is RAII, and the CRTC the console had is restored on exit.
// Built only with PUPPET_HAVE_KMS; it needs /dev/dri (absent on the development machine).

#include <memory>

#include <puppet/base/Result.hpp>
#include <puppet/display/Display.hpp>
#include <puppet/display/Factory.hpp>

namespace puppet::display {

Result<std::unique_ptr<Display>> openKmsDisplay(const DisplayConfig& config);

}  // namespace puppet::display
