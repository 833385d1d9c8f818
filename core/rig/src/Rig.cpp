#include <algorithm>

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

bool Rig::segmentWithin(int id, int ancestor) const {
    for (std::size_t guard = 0; guard <= segments.size(); ++guard) {
        if (id == ancestor) {
            return true;
        }
        const auto it = std::find_if(segments.begin(), segments.end(),
                                     [id](const SegmentInfo& s) { return s.id == id; });
        if (it == segments.end() || it->parent < 0) {
            return false;
        }
        id = it->parent;
    }
    return false;  // a cycle (never built; a damaged file is refused before)
}

}  // namespace puppet::rig
