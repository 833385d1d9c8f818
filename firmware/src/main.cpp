// puppet-kiosk: the appliance. On a board it runs as a systemd service (board/<name>/); on this
// machine, `--board board/sim --script FILE --out DIR` runs a simulated session headless.

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <unistd.h>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include <puppet/annotation/Understand.hpp>
#include <puppet/base/Log.hpp>
#include <puppet/firmware/BoardConfig.hpp>
#include <puppet/firmware/Characters.hpp>
#include <puppet/firmware/Kiosk.hpp>
#include <puppet/firmware/Pictures.hpp>
#include <puppet/firmware/Script.hpp>
#include <puppet/firmware/Service.hpp>
#include <puppet/image/Read.hpp>
#include <puppet/rig/RigFile.hpp>

namespace {

using namespace puppet::firmware;

// The packaged board of the machine this firmware is built for: the default, and the stand-in
// when the board file cannot be used.
#if defined(__aarch64__) || defined(__arm__)
constexpr const char* kDefaultBoardName = "rpi5";
#else
constexpr const char* kDefaultBoardName = "x86-kiosk";
#endif

std::filesystem::path packagedBoards() {
    return std::filesystem::path(PUPPET_INSTALL_PREFIX) / "share/paper-puppet/board";
}

std::filesystem::path defaultBoard() {
    if (const char* b = std::getenv("PUPPET_BOARD"); b != nullptr && *b != '\0') {
        return b;
    }
    return packagedBoards() / kDefaultBoardName;
}

int writePictures(const std::filesystem::path& dir) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (!std::filesystem::is_directory(dir)) {
        std::fprintf(stderr, "puppet-kiosk --pictures: cannot make the folder %s%s%s\n",
                     dir.c_str(), ec ? ": " : "", ec ? ec.message().c_str() : "");
        return 1;
    }
    PictureBook book;
    const auto write = [&](const std::string& file, const cv::Mat& image) {
        const auto path = dir / file;
        bool ok = false;
        try {
            ok = cv::imwrite(path.string(), image);
        } catch (const cv::Exception& e) {
            std::fprintf(stderr, "%s\n", e.what());
        }
        if (!ok) {
            std::fprintf(stderr, "puppet-kiosk --pictures: cannot write %s\n", path.c_str());
        }
        return ok;
    };
    for (int i = 0; i < static_cast<int>(Icon::Count); ++i) {
        const auto icon = static_cast<Icon>(i);
        if (!write("icon-" + std::string(name(icon)) + ".png", book.iconImage(icon))) {
            return 1;
        }
    }
    for (int i = 0; i < static_cast<int>(ProblemKind::Count); ++i) {
        const auto k = static_cast<ProblemKind>(i);
        if (!write("problem-" + std::string(name(k)) + ".png", book.problemImage(k))) {
            return 1;
        }
    }
    std::printf("wrote the kiosk's pictures to %s\n", dir.c_str());
    return 0;
}

// Understands and rigs the demo drawing's page at build time (assets/demo.rig).
int bakeDemo(const std::string& page, const std::string& out) {
    auto img = puppet::image::readImage(page);
    if (!img) {
        std::fprintf(stderr, "puppet-kiosk --bake-demo: %s\n", img.error().message.c_str());
        return 1;
    }
    auto u = puppet::annotation::understand(*img, understandOptions(640));
    if (!u) {
        std::fprintf(stderr, "puppet-kiosk --bake-demo: %s: %s\n", page.c_str(),
                     u.error().message.c_str());
        return 1;
    }
    auto c = buildCharacter(std::move(u->annotation), "demo", u->confidence);
    if (!c) {
        std::fprintf(stderr, "puppet-kiosk --bake-demo: %s\n", c.error().message.c_str());
        return 1;
    }
    if (auto st = puppet::rig::save((*c)->rig, out); !st) {
        std::fprintf(stderr, "puppet-kiosk --bake-demo: %s\n", st.error().message.c_str());
        return 1;
    }
    std::printf("rigged the demo drawing into %s (confidence %.2f)\n", out.c_str(), u->confidence);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"puppet-kiosk: the Paper Puppet appliance"};
    std::string board = defaultBoard().string();
    std::string scriptFile, out, pictures, logLevel = "info";
    std::vector<std::string> bake;
    std::uint64_t frames = 0;
    int every = 1;
    bool version = false;
    app.add_option("--board", board, "board folder (or its board.json); $PUPPET_BOARD");
    app.add_option("--script", scriptFile,
                   "a simulated session: '<ms> <device> <action> [args]' lines");
    app.add_option("--out", out, "write DIR/events.jsonl and DIR/frames/%05d.png");
    app.add_option("--frames", frames, "stop after N frames");
    app.add_option("--every", every, "write every Nth frame (0: no frames)")
        ->check(CLI::NonNegativeNumber);
    // Refused when misspelt: "warn" must not quietly log at info.
    app.add_option("--log-level", logLevel, "debug, info, warning or error")
        ->check(CLI::IsMember({"debug", "info", "warning", "error"}));
    app.add_option("--pictures", pictures, "write the interface's pictures to DIR and exit");
    app.add_flag("--version", version, "print the version and exit");
    app.add_option("--bake-demo", bake, "PAGE OUT.rig: rig the demo drawing (a build step)")
        ->expected(2);
    CLI11_PARSE(app, argc, argv);

    if (version) {
        std::printf("puppet-kiosk %s\n", PUPPET_FIRMWARE_VERSION);
        return 0;
    }
    if (!pictures.empty()) {
        return writePictures(pictures);
    }
    if (bake.size() == 2) {
        return bakeDemo(bake[0], bake[1]);
    }
    // Before any thread starts: the termination signals arrive through the loop's signalfd.
    blockTerminationSignals();
    puppet::log::setMinLevel(logLevel == "debug"     ? puppet::log::Level::Debug
                             : logLevel == "warning" ? puppet::log::Level::Warning
                             : logLevel == "error"   ? puppet::log::Level::Error
                                                     : puppet::log::Level::Info);

    KioskOptions options;
    Variables vars;
    std::error_code ec;
    std::filesystem::path outDir = out;
    if (outDir.empty()) {
        outDir = std::filesystem::temp_directory_path(ec) /
                 ("puppet-kiosk-" + std::to_string(::getpid()));
    }
    vars["out"] = std::filesystem::absolute(outDir, ec).string();
    vars["build_assets"] = PUPPET_BUILD_ASSETS_DIR;
    vars["install_prefix"] = PUPPET_INSTALL_PREFIX;
    // A board file that cannot be used does not stop the kiosk (systemd would restart it every
    // 2 s in front of a black screen): it runs on the packaged board of this machine or the
    // built-in defaults, and says why in the log and on the staff screen.
    std::vector<std::string> boardNotes;
    if (!scriptFile.empty()) {
        // A simulated session is a test: its board must be the one it names.
        auto config = loadBoard(board, vars);
        if (!config) {
            std::fprintf(stderr, "puppet-kiosk: %s\n", config.error().message.c_str());
            return kExitStartFailed;
        }
        options.board = std::move(*config);
    } else {
        options.board =
            loadBoardOrFallback(board, packagedBoards(), kDefaultBoardName, vars, boardNotes);
    }
    installLogSink(options.board.logFile);
    for (const auto& n : boardNotes) {
        puppet::log::error("board", n);
    }
    for (const auto& w : options.board.warnings) {
        puppet::log::warning("board", w);
    }
    options.notes = std::move(boardNotes);
    options.notes.insert(options.notes.end(), options.board.warnings.begin(),
                         options.board.warnings.end());
    if (!scriptFile.empty()) {
        auto s = loadScript(scriptFile);
        if (!s) {
            std::fprintf(stderr, "puppet-kiosk: %s\n", s.error().message.c_str());
            return 2;
        }
        options.script = std::move(*s);
    }
    options.out = out;
    options.maxFrames = frames;
    options.every = every;
    try {
        Kiosk kiosk(std::move(options));
        return kiosk.run();
    } catch (const std::exception& e) {
        puppet::log::error("kiosk", std::string("could not start: ") + e.what());
        return kExitStartFailed;
    }
}
