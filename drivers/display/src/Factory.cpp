#include <puppet/base/Log.hpp>
#include <puppet/display/Factory.hpp>
#include <puppet/display/NullDisplay.hpp>

namespace puppet::display {

std::unique_ptr<Display> openDisplay(const DisplayConfig& config,
                                     const std::vector<Backend>& likely,
                                     std::vector<OpenAttempt>* attempts) {
    std::vector<const Backend*> order;
    const bool forced = config.backend != "auto" && !config.backend.empty();
    if (forced && config.backend != "null") {
        bool known = false;
        for (const Backend& b : likely) {
            if (b.name == config.backend) {
                order.push_back(&b);
                known = true;
            }
        }
        if (!known) {
            const std::string why = "no such backend in this build";
            log::warning("display", config.backend + ": " + why);
            if (attempts != nullptr) {
                attempts->push_back({config.backend, why});
            }
        }
    }
    if (!forced || config.backend != "null") {
        for (const Backend& b : likely) {
            if (!forced || b.name != config.backend) {
                order.push_back(&b);
            }
        }
    }
    for (const Backend* b : order) {
        auto display = b->open ? b->open(config) : fail(Errc::Internal, "no open function");
        if (display && *display) {
            log::info("display", "using " + b->name);
            if (attempts != nullptr) {
                attempts->push_back({b->name, {}});
            }
            return std::move(*display);
        }
        const std::string why = display ? "opened nothing" : display.error().message;
        log::warning("display", b->name + " failed: " + why);
        if (attempts != nullptr) {
            attempts->push_back({b->name, why});
        }
    }
    log::warning("display", "using null (nothing will be shown)");
    if (attempts != nullptr) {
        attempts->push_back({"null", {}});
    }
    return std::make_unique<NullDisplay>(config.size, config.rotation, config.refreshHz,
                                         config.paced);
}

}  // namespace puppet::display
