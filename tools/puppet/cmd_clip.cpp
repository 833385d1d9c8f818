// `puppet clip info FILE [--json] [--mapping MAP]`: what a BVH (or a built .clip) holds and how
// it maps onto the 16 drawing joints.
// `puppet clip build FILE.bvh [--mapping MAP] -o OUT.clip`: the runtime clip.

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <puppet/base/Joints.hpp>
#include <puppet/motion/Bvh.hpp>
#include <puppet/motion/ClipBuilder.hpp>
#include <puppet/motion/ClipFile.hpp>
#include <puppet/motion/Skeleton.hpp>

#include "Command.hpp"

namespace {

using namespace puppet;
using namespace puppet::motion;

int badInput(const std::string& file, const std::string& message) {
    return cli::report("clip", cli::kExitBadInput, file, message);
}

bool isClipFile(const std::filesystem::path& p) {
    std::string ext = p.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return ext == ".clip";
}

Result<Clip> clipFrom(const std::string& file, const std::string& mappingPath) {
    std::optional<MappingFile> mapping;
    if (!mappingPath.empty()) {
        auto m = loadMappingFile(mappingPath);
        if (!m) {
            return tl::unexpected(m.error());
        }
        mapping = std::move(*m);
    }
    return loadMotion(file, mapping ? &*mapping : nullptr);
}

nlohmann::ordered_json describe(const Clip& clip) {
    const ClipInfo& info = clip.info;
    nlohmann::ordered_json j;
    j["name"] = info.name;
    j["joints"] = info.sourceJoints;
    j["end_sites"] = info.sourceEndSites;
    j["channels"] = info.sourceChannels;
    j["frames"] = clip.frameCount;
    j["frame_time"] = clip.frameTime;
    j["duration"] = clip.duration();
    j["convention"] = info.convention;
    j["up_axis"] = std::string(info.upNegative ? "-" : "") + info.upAxis;
    j["unit"] = info.unitName;
    j["unit_scale"] = info.unitScale;
    j["height_m"] = info.heightMetres;
    j["turn_degrees"] = info.turnDegrees;
    j["max_turn_degrees"] = info.maxTurnDegrees;
    j["has_toes"] = clip.hasToes;
    j["loops"] = clip.loops;
    auto& mapping = j["mapping"];
    mapping = nlohmann::ordered_json::object();
    for (int k = 0; k < kJointCount; ++k) {
        mapping[std::string(kJointNames[static_cast<std::size_t>(k)])] =
            info.mapping[static_cast<std::size_t>(k)];
    }
    j["toes"] = {{"right_toe", info.toeMapping[0]}, {"left_toe", info.toeMapping[1]}};
    return j;
}

int runClip(int argc, char** argv) {
    CLI::App app{"Motion clips: inspect a BVH or .clip file, or build a runtime clip from a BVH"};
    app.require_subcommand(1);
    std::string file;
    std::string mappingPath;
    std::string out;
    bool json = false;
    auto* info =
        app.add_subcommand("info", "print what a .bvh or .clip holds and its joint mapping");
    info->add_option("file", file, "a .bvh or .clip file")->required();
    info->add_flag("--json", json, "one JSON object");
    info->add_option("--mapping", mappingPath, "a mapping file (core/motion/MAPPING.md)");
    auto* build = app.add_subcommand("build", "build a runtime .clip from a BVH");
    build->add_option("file", file, "the .bvh file")->required();
    build->add_option("--mapping", mappingPath, "a mapping file (core/motion/MAPPING.md)");
    build->add_option("-o,--output", out, "the .clip to write")->required();
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        return code == 0 ? cli::kExitOk : cli::kExitUsage;
    }

    if (build->parsed() && isClipFile(file)) {
        return badInput(file, "clip build reads a BVH file, not a .clip");
    }
    // A built clip's mapping is part of it: a mapping file would be silently ignored.
    if (isClipFile(file) && !mappingPath.empty()) {
        std::fprintf(stderr,
                     "puppet clip: --mapping applies to a BVH file; %s holds its mapping "
                     "already (rebuild it from the BVH with the mapping)\n",
                     file.c_str());
        return cli::kExitUsage;
    }
    // Loaders choose the format by the name, and the motion capture must never be overwritten.
    if (build->parsed() && !isClipFile(out)) {
        std::fprintf(stderr, "puppet clip: -o %s: the output must end in .clip\n", out.c_str());
        return cli::kExitUsage;
    }
    auto clip = clipFrom(file, mappingPath);
    if (!clip) {
        return badInput(file, clip.error().message);
    }
    if (info->parsed()) {
        const auto j = describe(*clip);
        if (json) {
            std::printf("%s\n", j.dump().c_str());
        } else {
            for (const auto& [key, value] : j.items()) {
                if (value.is_object()) {
                    std::printf("%s:\n", key.c_str());
                    for (const auto& [k, v] : value.items()) {
                        std::printf("  %-15s %s\n", k.c_str(), v.get<std::string>().c_str());
                    }
                } else {
                    std::printf("%-17s %s\n", (key + ":").c_str(),
                                value.is_string() ? value.get<std::string>().c_str()
                                                  : value.dump().c_str());
                }
            }
        }
        return cli::kExitOk;
    }
    if (auto s = saveClip(*clip, out); !s) {
        return badInput(out, s.error().message);
    }
    std::printf("%s: %u frames of %.6g s, %s, up %c, %s, turn %.1f degrees -> %s\n", file.c_str(),
                clip->frameCount, clip->frameTime, clip->info.convention.c_str(), clip->info.upAxis,
                clip->info.unitName.c_str(), clip->info.turnDegrees, out.c_str());
    return cli::kExitOk;
}

const cli::Register reg{
    {"clip", "inspect BVH and .clip motion files; build runtime clips", &runClip}};

}  // namespace
