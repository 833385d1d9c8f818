// A button script of any text parses or fails with a line number; parsed times never go back.
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include <puppet/drivers/Buttons.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace puppet::drivers;
    const std::vector<ButtonLine> lines = {{"capture", "17", true}, {"next", "27", false}};
    auto steps =
        parseButtonScript(std::string_view(reinterpret_cast<const char*>(data), size), lines);
    if (steps) {
        for (std::size_t i = 1; i < steps->size(); ++i) {
            if ((*steps)[i].at < (*steps)[i - 1].at || (*steps)[i].button >= lines.size()) {
                __builtin_trap();
            }
        }
    }
    return 0;
}
