#include <string>

#include <puppet/display/Display.hpp>

namespace puppet::display {

Status Display::read(Image&) {
    return fail(Errc::Unsupported, std::string(name()) + " display cannot read its frames back");
}

Status run(Display& display, const DrawFn& draw) {
    while (true) {
        auto frame = display.beginFrame();
        if (!frame) {
            return tl::unexpected(frame.error());
        }
        auto more = draw(*frame);
        if (!more) {
            return tl::unexpected(more.error());
        }
        if (auto st = display.present(); !st) {
            return st;
        }
        if (!*more) {
            return {};
        }
    }
}

}  // namespace puppet::display
