#pragma once

// Every display backend this build has (link puppet::display_all): KMS when PUPPET_HAVE_KMS,
// headless EGL when PUPPET_HAVE_EGL; null always ends the chain (see Factory.hpp).

#include <memory>
#include <vector>

#include <puppet/display/Factory.hpp>

namespace puppet::display {

// In fallback order: "kms", then "headless".
std::vector<Backend> builtinBackends();

// openDisplay(config, builtinBackends(), attempts).
std::unique_ptr<Display> openBuiltinDisplay(const DisplayConfig& config,
                                            std::vector<OpenAttempt>* attempts = nullptr);

}  // namespace puppet::display
