#include <puppet/rig/Rig.hpp>

namespace puppet::rig {

int View::variantFor(Dir dl, Dir dr) const {
    int best = -1;
    int bestScore = -1;
    for (std::size_t i = 0; i < variants.size(); ++i) {
        const FootKey& k = variants[i].feet;
        // A foot without variants (Dir::None) matches any request.
        const bool okL = k.dl == Dir::None || k.dl == dl;
        const bool okR = k.dr == Dir::None || k.dr == dr;
        const int score = (okL ? 2 : 0) + (okR ? 1 : 0);
        if (score > bestScore) {
            bestScore = score;
            best = static_cast<int>(i);
        }
    }
    return best;
}

}  // namespace puppet::rig
