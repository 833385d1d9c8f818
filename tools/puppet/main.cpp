#include <algorithm>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "Command.hpp"

namespace puppet::cli {

std::vector<Command>& registry() {
    static std::vector<Command> commands;
    return commands;
}

}  // namespace puppet::cli

namespace {

void usage(std::FILE* out) {
    auto commands = puppet::cli::registry();
    std::sort(commands.begin(), commands.end(),
              [](const auto& a, const auto& b) { return a.name < b.name; });
    std::fprintf(out,
                 "puppet: Paper Puppet's tools (drawing -> annotations -> rig -> animation)\n\n"
                 "usage: puppet <command> [options]   (puppet <command> --help for more)\n\n");
    for (const auto& c : commands) {
        std::fprintf(out, "  %-12s %s\n", c.name.c_str(), c.summary.c_str());
    }
}

}  // namespace

int main(int argc, char** argv) {
    using namespace puppet::cli;
    if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? kExitUsage : kExitOk;
    }
    const std::string name = argv[1];
    for (const auto& c : registry()) {
        if (c.name == name) {
            std::string self = "puppet " + name;
            argv[1] = self.data();
            try {
                return c.run(argc - 1, argv + 1);
            } catch (const std::exception& e) {
                std::fprintf(stderr, "puppet %s: %s\n", name.c_str(), e.what());
                return kExitBadInput;
            }
        }
    }
    std::fprintf(stderr, "puppet: unknown command '%s'\n", name.c_str());
    usage(stderr);
    return kExitUsage;
}
