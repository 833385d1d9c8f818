#include <algorithm>
#include <chrono>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/firmware/Characters.hpp>
#include <puppet/motion/ClipFile.hpp>
#include <puppet/rig/Build.hpp>
#include <puppet/rig/RigFile.hpp>

namespace puppet::firmware {

namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

Result<std::unique_ptr<CharacterAsset>> withModel(std::unique_ptr<CharacterAsset> c) {
    auto model = scene::CharacterModel::create(c->rig);
    if (!model) {
        return fail(model.error().code, "character model: " + model.error().message);
    }
    c->model.emplace(std::move(*model));
    return c;
}

}  // namespace

annotation::UnderstandOptions understandOptions(int drawingPx) {
    annotation::UnderstandOptions o;
    o.drawingSide = drawingPx;
    return o;
}

Result<std::unique_ptr<CharacterAsset>> buildCharacter(annotation::Annotation a, std::string name,
                                                       double confidence) {
    const auto t0 = std::chrono::steady_clock::now();
    rig::BuildOptions options;
    options.background = false;  // the kiosk plays on its stage, not on the page
    rig::BuildReport report;
    auto built = rig::build(a, options, &report);
    if (!built) {
        return fail(built.error().code, "rig: " + built.error().message);
    }
    auto c = std::make_unique<CharacterAsset>();
    c->name = std::move(name);
    c->rig = std::move(*built);
    c->rig.name = c->name;
    c->annotation = std::move(a);
    c->confidence = confidence;
    c->notes = report.notes;
    auto withM = withModel(std::move(c));
    if (withM) {
        (*withM)->buildMs = msSince(t0);
    }
    return withM;
}

Result<std::unique_ptr<CharacterAsset>> loadCharacter(const drivers::GalleryEntry& entry,
                                                      drivers::EntryId id) {
    auto r = rig::decode(entry.rig);
    if (!r) {
        return fail(r.error().code, "gallery entry " + std::to_string(id) + " (" + entry.name +
                                        "): " + r.error().message);
    }
    auto c = std::make_unique<CharacterAsset>();
    c->name = entry.name;
    c->rig = std::move(*r);
    c->galleryId = id;
    return withModel(std::move(c));
}

Result<drivers::GalleryEntry> encodeCharacter(const CharacterAsset& character,
                                              std::int64_t createdUnixMs) {
    drivers::GalleryEntry e;
    e.name = character.name;
    e.createdUnixMs = createdUnixMs;
    auto bytes = rig::encode(character.rig);
    if (!bytes) {
        return fail(bytes.error().code, "rig file: " + bytes.error().message);
    }
    e.rig = std::move(*bytes);
    // The thumbnail: the drawing's front texture (the first variant's) at 128 px.
    const rig::View& v = character.rig.views[0];
    if (!v.variants.empty() && v.variants[0].textureFront >= 0 &&
        static_cast<std::size_t>(v.variants[0].textureFront) < character.rig.textures.size()) {
        const cv::Mat4b& tex =
            character.rig.textures[static_cast<std::size_t>(v.variants[0].textureFront)].rgba;
        if (!tex.empty()) {
            const double s = 128.0 / std::max(tex.cols, tex.rows);
            cv::Mat4b small;
            cv::resize(tex, small, {}, s, s, cv::INTER_AREA);
            cv::imencode(".png", small, e.thumbnail);
        }
    }
    return e;
}

const std::vector<std::string>& clipSetNames() {
    static const std::vector<std::string> names{"all", "dance", "walk", "calm"};
    return names;
}

namespace {

const std::vector<std::string>& setMembers(const std::string& set) {
    static const std::vector<std::string> all{"wave",      "dance", "turnaround",    "jump",
                                              "spin",      "walk",  "jumping_jacks", "skip",
                                              "cartwheel", "march", "run",           "circle_walk"};
    static const std::vector<std::string> dance{"dance", "spin",      "jumping_jacks", "jump",
                                                "wave",  "cartwheel", "skip"};
    static const std::vector<std::string> walk{"walk",  "turnaround", "circle_walk",
                                               "march", "run",        "skip"};
    static const std::vector<std::string> calm{"wave", "walk", "turnaround", "march", "idle"};
    static const std::vector<std::string> none;
    if (set == "all") {
        return all;
    }
    if (set == "dance") {
        return dance;
    }
    if (set == "walk") {
        return walk;
    }
    if (set == "calm") {
        return calm;
    }
    return none;
}

}  // namespace

Result<ClipLibrary> ClipLibrary::load(const std::filesystem::path& folder) {
    ClipLibrary lib;
    std::error_code ec;
    std::vector<std::filesystem::path> files;
    for (const auto& e : std::filesystem::directory_iterator(folder, ec)) {
        if (e.path().extension() == ".clip") {
            files.push_back(e.path());
        }
    }
    if (ec) {
        return fail(Errc::NotFound, "no clip folder at " + folder.string() + ": " + ec.message());
    }
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
        auto clip = motion::loadClip(f);
        if (!clip) {
            lib.notes_.push_back(f.filename().string() + ": " + clip.error().message);
            continue;
        }
        auto binding = retarget::bindClip(*clip);
        if (!binding) {
            lib.notes_.push_back(f.filename().string() + ": " + binding.error().message);
            continue;
        }
        auto entry = std::make_unique<ClipEntry>();
        entry->name = f.stem().string();
        entry->clip = std::move(*clip);
        entry->binding = *binding;
        lib.clips_.push_back(std::move(entry));
    }
    if (lib.clips_.empty()) {
        std::string why = "no usable clip in " + folder.string();
        for (const auto& n : lib.notes_) {
            why += "; " + n;
        }
        return fail(Errc::NotFound, why);
    }
    return lib;
}

const ClipEntry* ClipLibrary::find(std::string_view name) const {
    for (const auto& c : clips_) {
        if (c->name == name) {
            return c.get();
        }
    }
    return nullptr;
}

std::vector<const ClipEntry*> ClipLibrary::set(const std::string& name) const {
    std::vector<const ClipEntry*> out;
    for (const std::string& n : setMembers(name)) {
        if (const ClipEntry* c = find(n)) {
            out.push_back(c);
        }
    }
    if (out.empty() && name != "all") {
        for (const auto& c : clips_) {
            if (c->name.rfind(name, 0) == 0) {
                out.push_back(c.get());
            }
        }
    }
    if (out.empty()) {
        for (const std::string& n : setMembers("all")) {
            if (const ClipEntry* c = find(n)) {
                out.push_back(c);
            }
        }
    }
    if (out.empty()) {
        for (const auto& c : clips_) {
            out.push_back(c.get());
        }
    }
    return out;
}

std::vector<const ClipEntry*> ClipLibrary::attract() const {
    std::vector<const ClipEntry*> out;
    for (const char* n : {"dance", "jumping_jacks", "wave", "spin", "skip", "jump"}) {
        if (const ClipEntry* c = find(n)) {
            out.push_back(c);
        }
    }
    if (out.empty()) {
        for (const auto& c : clips_) {
            out.push_back(c.get());
        }
    }
    return out;
}

}  // namespace puppet::firmware
