// libFuzzer target for the rig file loader (issue 5): any bytes give a rig or an Error, never a
// crash, a hang or an unbounded allocation. An odd first byte fuzzes the payload behind a valid
// header and checksum, so mutations reach the parser instead of stopping at the checksum.

#include <cstddef>
#include <cstdint>
#include <span>

#include <puppet/base/BinaryIO.hpp>
#include <puppet/rig/RigFile.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace puppet;
    if (size == 0) {
        return 0;
    }
    const std::span<const std::uint8_t> rest(data + 1, size - 1);
    if (data[0] & 1) {
        const auto sealed = bin::seal(rig::kRigMagic, rig::kRigFileVersion, rest);
        (void)rig::decode(sealed);
    } else {
        (void)rig::decode(rest);
    }
    return 0;
}
