#pragma once

// The kiosk's characters and motions, built on the worker thread and then read by the frame
// loop: a child's character (its annotation when it was just captured, its rig, the shared
// CharacterModel every on-stage instance uses), the clip library of the board's clip set, and
// the gallery's encoding (rig file + a PNG thumbnail).

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include <puppet/annotation/Annotation.hpp>
#include <puppet/annotation/Understand.hpp>
#include <puppet/base/Result.hpp>
#include <puppet/drivers/Gallery.hpp>
#include <puppet/motion/Clip.hpp>
#include <puppet/retarget/Retarget.hpp>
#include <puppet/rig/Rig.hpp>
#include <puppet/scene/CharacterModel.hpp>

namespace puppet::firmware {

// Heap-allocated and never moved: the model borrows `rig`.
struct CharacterAsset {
    std::string name;
    std::optional<annotation::Annotation> annotation;  // fresh captures: what Check edits
    rig::Rig rig;
    std::optional<scene::CharacterModel> model;
    double confidence = 1.0;  // how sure the understanding was, 0..1
    std::vector<std::string> notes;
    drivers::EntryId galleryId = 0;  // 0: not in the gallery (yet)
    bool corrected = false;          // a helper changed it after it was saved
    bool saving = false;             // a save is on the worker (the loop's thread only)
    double buildMs = 0;
};

// How the kiosk understands a photo: the drawing at `drawingPx` on its longer side (the rig and
// its textures are made at that scale; the screen shows a character at about half of it).
annotation::UnderstandOptions understandOptions(int drawingPx);

// Builds the rig and its model from an annotation.
Result<std::unique_ptr<CharacterAsset>> buildCharacter(annotation::Annotation annotation,
                                                       std::string name, double confidence);
// A gallery entry back into a character (the rig file is checked and factorized again).
Result<std::unique_ptr<CharacterAsset>> loadCharacter(const drivers::GalleryEntry& entry,
                                                      drivers::EntryId id);
// The gallery entry for a character: its rig file and a small PNG of the drawing.
Result<drivers::GalleryEntry> encodeCharacter(const CharacterAsset& character,
                                              std::int64_t createdUnixMs);

struct ClipEntry {
    std::string name;
    motion::Clip clip;
    retarget::ClipBinding binding;
};

// The named clip sets staff can choose from.
const std::vector<std::string>& clipSetNames();  // "all", "dance", "walk", "calm"

class ClipLibrary {
public:
    // Reads every *.clip in `folder`. Errors when none loads; bad files are skipped and noted.
    static Result<ClipLibrary> load(const std::filesystem::path& folder);

    // The clips of a set, in show order (a set names clips; the ones not on this board are
    // skipped; an unknown set name is taken as a prefix of clip names, else "all").
    std::vector<const ClipEntry*> set(const std::string& name) const;
    // The clips to dance with in Attract.
    std::vector<const ClipEntry*> attract() const;
    const ClipEntry* find(std::string_view name) const;
    std::size_t size() const { return clips_.size(); }
    const std::vector<std::string>& notes() const { return notes_; }

private:
    std::vector<std::unique_ptr<ClipEntry>> clips_;  // stable addresses: characters borrow them
    std::vector<std::string> notes_;
};

}  // namespace puppet::firmware
