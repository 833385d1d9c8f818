// puppet-clips: authors the motion clips the kiosk ships (tools/clips/src/Catalogue.cpp) and
// writes them as .clip files, optionally with a .bvh beside each for people to look at.
//
//   puppet-clips --out DIR [--bvh] [--expect NAME...]
//   puppet-clips --list
//
// --expect makes the build fail when the build's list of clip files and the catalogue differ.

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <puppet/base/Text.hpp>
#include <puppet/clips/Authoring.hpp>
#include <puppet/motion/ClipFile.hpp>

int main(int argc, char** argv) {
    CLI::App app{"Author Paper Puppet's motion clips and write them as .clip files"};
    std::string out;
    bool bvh = false;
    bool list = false;
    std::vector<std::string> expect;
    app.add_option("-o,--out", out, "folder for the .clip files");
    app.add_flag("--bvh", bvh, "also write each clip's rig motion as .bvh");
    app.add_flag("--list", list, "print the catalogue and exit");
    app.add_option("--expect", expect, "the clip names the build expects (all of them)");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : 2;
    }
    const auto specs = puppet::clips::catalogue();
    if (list) {
        for (const auto& s : specs) {
            std::printf("%-14s %5.2f s  %.*s\n", std::string(s.name).c_str(), s.period,
                        static_cast<int>(s.summary.size()), s.summary.data());
        }
        return 0;
    }
    if (out.empty()) {
        std::fprintf(stderr, "puppet-clips: --out DIR is required (or --list)\n");
        return 2;
    }
    if (!expect.empty()) {
        std::vector<std::string> names;
        for (const auto& s : specs) {
            names.emplace_back(s.name);
        }
        if (names != expect) {
            std::string have;
            for (const auto& n : names) {
                have += " " + n;
            }
            std::fprintf(stderr,
                         "puppet-clips: the build lists other clips than the catalogue has:%s\n",
                         have.c_str());
            return 1;
        }
    }
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    if (ec) {
        std::fprintf(stderr, "puppet-clips: cannot create %s: %s\n", out.c_str(),
                     ec.message().c_str());
        return 1;
    }
    for (const auto& spec : specs) {
        auto authored = puppet::clips::author(spec.name);
        if (!authored) {
            std::fprintf(stderr, "puppet-clips: %s\n", authored.error().message.c_str());
            return 1;
        }
        const std::filesystem::path base = std::filesystem::path(out) / std::string(spec.name);
        // The writer's messages name the file; a refused clip's do not.
        const auto failed = [](const std::string& file, const std::string& message) {
            std::fprintf(stderr, "puppet-clips: %s\n", puppet::about(file, message).c_str());
            return 1;
        };
        if (auto s = puppet::motion::saveClip(authored->clip, base.string() + ".clip"); !s) {
            return failed(base.string() + ".clip", s.error().message);
        }
        if (bvh) {
            if (auto s = puppet::motion::saveBvh(authored->bvh, base.string() + ".bvh"); !s) {
                return failed(base.string() + ".bvh", s.error().message);
            }
        }
    }
    return 0;
}
