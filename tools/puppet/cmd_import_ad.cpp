// `puppet import-ad CHAR_DIR -o DIR`: converts a character annotated for the predecessor
// (char_cfg.yaml + mask.png + texture.png) into our annotation document.

#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

#include <puppet/annotation/Document.hpp>
#include <puppet/annotation/ImportAd.hpp>

#include "Command.hpp"

namespace {

int runImportAd(int argc, char** argv) {
    using namespace puppet;
    CLI::App app{
        "Convert an AnimatedDrawings character (char_cfg.yaml, mask.png, texture.png) "
        "into an annotation document (annotations.json + PNG masks)."};
    std::string in, outDir;
    bool quiet = false, cues = false;
    app.add_option("CHAR_DIR", in, "folder with char_cfg.yaml, mask.png and texture.png")
        ->required();
    app.add_option("-o,--output", outDir, "output folder (created if missing)")->required();
    app.add_flag("-q,--quiet", quiet, "do not list the repairs made on import");
    app.add_flag("--cues", cues,
                 "also find orientation cues (face parts, turned head, feet directions) as "
                 "`puppet annotate` does; without it the import is a plain conversion");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? cli::kExitOk : cli::kExitUsage;
    }
    annotation::ImportNotes notes;
    annotation::ImportOptions options;
    options.findCues = cues;
    auto a = annotation::importAnimatedDrawings(in, &notes, options);
    if (!a) {
        return cli::report("import-ad", cli::kExitBadInput, in, a.error().message);
    }
    if (!quiet) {
        for (const auto& line : notes.lines) {
            std::fprintf(stderr, "puppet import-ad: note: %s\n", line.c_str());
        }
    }
    if (auto ok = annotation::save(*a, outDir); !ok) {
        std::fprintf(stderr, "puppet import-ad: %s\n", ok.error().message.c_str());
        return cli::kExitBadInput;
    }
    return cli::kExitOk;
}

const puppet::cli::Register reg{
    {"import-ad", "convert an AnimatedDrawings character into an annotation document",
     &runImportAd}};

}  // namespace
