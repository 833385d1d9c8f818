// `puppet rig DIR -o FILE.rig [--json]`: builds the 2.5D rig (spec section 2) of an annotation
// document (as written by `puppet annotate` or `puppet import-ad`) and saves it as one file.

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <puppet/annotation/Document.hpp>
#include <puppet/base/BinaryIO.hpp>
#include <puppet/rig/Build.hpp>
#include <puppet/rig/RigFile.hpp>

#include "Command.hpp"

namespace {

int runRig(int argc, char** argv) {
    using namespace puppet;
    CLI::App app{"Build the 2.5D character rig of an annotation document and save it."};
    std::string in, out;
    bool json = false, noBackground = false;
    app.add_option("DIR", in, "annotation folder (annotations.json + PNG masks)")->required();
    app.add_option("-o,--output", out, "rig file to write")->required();
    app.add_flag("--json", json,
                 "print views, meshes, vertices, triangles, min_angle_deg, parts, build_ms");
    app.add_flag("--no-background", noBackground, "skip the story-mode background");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? cli::kExitOk : cli::kExitUsage;
    }
    // The loaders choose the format by the name, and a drawing or its annotation must never be
    // overwritten by a rig.
    if (std::filesystem::path(out).extension() != ".rig") {
        std::fprintf(stderr, "puppet rig: -o %s: the output must end in .rig\n", out.c_str());
        return cli::kExitUsage;
    }
    // Before the build (half a minute for a large drawing), not after it.
    {
        const std::filesystem::path folder = std::filesystem::path(out).parent_path();
        std::error_code ec;
        if (!folder.empty() && !std::filesystem::is_directory(folder, ec)) {
            std::fprintf(stderr, "puppet rig: -o %s: there is no folder %s\n", out.c_str(),
                         folder.c_str());
            return cli::kExitUsage;
        }
    }
    auto a = annotation::load(in);
    if (!a) {
        return cli::report(
            "rig", a.error().code == Errc::NoFigure ? cli::kExitNoFigure : cli::kExitBadInput, in,
            a.error().message);
    }
    rig::BuildOptions options;
    options.background = !noBackground;
    rig::BuildReport report;
    auto r = rig::build(*a, options, &report);
    if (!r) {
        return cli::report(
            "rig", r.error().code == Errc::NoFigure ? cli::kExitNoFigure : cli::kExitBadInput, in,
            r.error().message);
    }
    auto bytes = rig::encode(*r);
    if (!bytes) {
        std::fprintf(stderr, "puppet rig: %s\n", bytes.error().message.c_str());
        return cli::kExitBadInput;
    }
    if (auto s = bin::writeFile(out, *bytes); !s) {
        std::fprintf(stderr, "puppet rig: %s\n", s.error().message.c_str());
        return cli::kExitBadInput;
    }
    if (json) {
        nlohmann::json j;
        std::size_t maxV = 0, maxF = 0, totalV = 0, totalF = 0;
        double minAngle = 180;
        nlohmann::json meshes = nlohmann::json::array(), detail = nlohmann::json::array();
        for (const auto& v : r->views) {
            meshes.push_back(v.variants.size());
            for (const auto& var : v.variants) {
                const auto q = rig::quality(var.mesh);
                maxV = std::max(maxV, var.mesh.rest.size());
                maxF = std::max(maxF, var.mesh.triangles.size());
                totalV += var.mesh.rest.size();
                totalF += var.mesh.triangles.size();
                minAngle = std::min(minAngle, q.minAngleDeg);
                detail.push_back({{"view", name(v.side)},
                                  {"feet", {name(var.feet.dl), name(var.feet.dr)}},
                                  {"vertices", var.mesh.rest.size()},
                                  {"triangles", var.mesh.triangles.size()},
                                  {"handles", var.handleVertices.size()},
                                  {"min_angle_deg", q.minAngleDeg}});
            }
        }
        j["views"] = r->views.size();
        j["meshes"] = meshes;
        j["vertices"] = maxV;  // of the largest mesh (one figure)
        j["triangles"] = maxF;
        j["vertices_total"] = totalV;
        j["triangles_total"] = totalF;
        j["min_angle_deg"] = minAngle;
        j["parts"] = r->views[0].parts.size();
        j["textures"] = r->textures.size();
        j["views_shared"] = r->viewsShared;
        j["build_ms"] = report.totalMs;
        j["stages_ms"] = {{"views", report.viewsMs},   {"textures", report.texturesMs},
                          {"feet", report.feetMs},     {"mesh", report.meshMs},
                          {"labels", report.labelsMs}, {"arap", report.arapMs},
                          {"parts", report.partsMs},   {"background", report.backgroundMs}};
        j["file_bytes"] = bytes->size();
        j["mesh_detail"] = detail;
        j["notes"] = report.notes;
        std::printf("%s\n", j.dump().c_str());
    }
    return cli::kExitOk;
}

const puppet::cli::Register reg{{"rig", "build the 2.5D rig of an annotation folder", &runRig}};

}  // namespace
