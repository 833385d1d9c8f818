#include <puppet/display/Backends.hpp>

#if defined(PUPPET_DISPLAY_KMS)
#include <puppet/display/KmsDisplay.hpp>
#endif
#if defined(PUPPET_DISPLAY_HEADLESS)
#include <puppet/display/HeadlessDisplay.hpp>
#endif

namespace puppet::display {

std::vector<Backend> builtinBackends() {
    std::vector<Backend> b;
#if defined(PUPPET_DISPLAY_KMS)
    b.push_back({"kms", [](const DisplayConfig& c) {
                     return openKmsDisplay(c);
                 }});
#endif
#if defined(PUPPET_DISPLAY_HEADLESS)
    b.push_back({"headless", [](const DisplayConfig& c) -> Result<std::unique_ptr<Display>> {
                     HeadlessConfig h;
                     h.size = c.size;
                     h.rotation = c.rotation;
                     h.samples = c.samples;
                     h.refreshHz = c.refreshHz;
                     auto d = HeadlessDisplay::open(h);
                     if (!d) {
                         return tl::unexpected(d.error());
                     }
                     return std::unique_ptr<Display>(std::move(*d));
                 }});
#endif
    return b;
}

std::unique_ptr<Display> openBuiltinDisplay(const DisplayConfig& config,
                                            std::vector<OpenAttempt>* attempts) {
    return openDisplay(config, builtinBackends(), attempts);
}

}  // namespace puppet::display
