#pragma once

// The `puppet` command line: each subcommand lives in its own cmd_*.cpp and registers itself,
// so stages can add commands without touching main.cpp.
//
// Exit codes shared by every command: 0 success, 1 unreadable or bad input, 2 usage error,
// 3 "no figure" (annotate), 128 + the signal when stopped by one (render: 130 for SIGINT). A
// failing command prints one line on stderr saying why.

#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include <puppet/base/Text.hpp>

namespace puppet::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitBadInput = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitNoFigure = 3;

struct Command {
    std::string name;     // first word after `puppet`
    std::string summary;  // one line for `puppet --help`
    // argv[0] is "puppet <name>"; returns the exit code.
    std::function<int(int argc, char** argv)> run;
};

std::vector<Command>& registry();

// Prints "puppet COMMAND: " + puppet::about(what, message) on stderr; returns `code`.
inline int report(const char* command, int code, const std::string& what,
                  const std::string& message) {
    std::fprintf(stderr, "puppet %s: %s\n", command, puppet::about(what, message).c_str());
    return code;
}

struct Register {
    explicit Register(Command c) { registry().push_back(std::move(c)); }
};

}  // namespace puppet::cli
