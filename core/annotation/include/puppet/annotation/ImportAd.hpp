#pragma once

// Import of a character annotated for the predecessor (AnimatedDrawings): a folder with
// char_cfg.yaml (16 named joints in texture pixels), mask.png and texture.png.

#include <filesystem>
#include <string>
#include <vector>

#include <puppet/annotation/Annotation.hpp>
#include <puppet/base/Result.hpp>

namespace puppet::annotation {

struct ImportNotes {
    // Repairs made on the way in, for people ("kept the largest of 3 mask pieces", ...).
    std::vector<std::string> lines;
};

// The document in texture pixels (drawing = texture.png, drawingToImage = identity): the 16
// joints, the figure mask (largest 8-connected piece, holes under 16 px filled, spec 1.2), both
// feet present.
// Joints farther than jointTolerancePx() from the mask are moved onto its nearest pixel (noted).
// Refuses (Errc::Unsupported) a skeleton that is not the 16-joint biped (six arms, four legs),
// naming the missing and the extra joints; unknown YAML keys are ignored.
//
// By default the import is a faithful conversion: the predecessor has no orientation cues, so
// there are no parts and the feet face None. With `findCues`, the same cue finder as
// `puppet annotate` (Cues.hpp) adds face parts, a turned head and the feet's directions.
struct ImportOptions {
    bool findCues = false;
};
Result<Annotation> importAnimatedDrawings(const std::filesystem::path& charDir,
                                          ImportNotes* notes = nullptr,
                                          const ImportOptions& options = {});

}  // namespace puppet::annotation
