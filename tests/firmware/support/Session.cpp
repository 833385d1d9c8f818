#include "Session.hpp"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <sys/wait.h>

#include <nlohmann/json.hpp>

#include <puppet/testing/TestData.hpp>

namespace puppet::testing {

std::string Session::states() const {
    std::string joined;
    std::vector<std::string> seen;
    for (const auto& e : events) {
        if (std::find(seen.begin(), seen.end(), e.state) == seen.end()) {
            seen.push_back(e.state);
            joined += (joined.empty() ? "" : ">") + e.state;
        }
    }
    return joined;
}

std::string readAll(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

SessionOptions framesOff() {
    SessionOptions o;
    o.args = {"--every", "0"};
    return o;
}

const KioskEvent* Session::find(const std::string& state, const std::string& detail,
                                std::size_t from) const {
    for (std::size_t i = from; i < events.size(); ++i) {
        if (events[i].state == state &&
            (detail.empty() || events[i].detail.find(detail) != std::string::npos)) {
            return &events[i];
        }
    }
    return nullptr;
}

std::size_t Session::indexOf(const KioskEvent* e) const {
    return e == nullptr ? events.size() : static_cast<std::size_t>(e - events.data());
}

std::size_t Session::count(const std::string& state, const std::string& detail) const {
    std::size_t n = 0;
    for (const auto& e : events) {
        n += e.state == state && (detail.empty() || e.detail.find(detail) != std::string::npos);
    }
    return n;
}

std::size_t Session::frames() const {
    std::size_t n = 0;
    std::error_code ec;
    for (const auto& f : std::filesystem::directory_iterator(out / "frames", ec)) {
        n += f.path().extension() == ".png";
    }
    return n;
}

std::string Session::dump() const {
    std::ostringstream s;
    s << "exit " << exitCode << "\n";
    for (const auto& e : events) {
        s << e.tMs << " " << e.state << " " << e.detail << "\n";
    }
    const std::size_t tail = log.size() > 3000 ? log.size() - 3000 : 0;
    s << "--- log tail ---\n" << log.substr(tail);
    return s.str();
}

std::filesystem::path freshDir(const std::string& name) {
    // In the build tree: each build's sessions apart (two builds testing at once must not
    // remove each other's folders), and re-used by the next run instead of piling up in /tmp.
    const auto d = std::filesystem::path(PUPPET_TEST_SESSIONS_DIR) / name;
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d);
    return d;
}

namespace {
std::string quote(const std::string& s) {
    std::string q = "'";
    for (char c : s) {
        q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    }
    return q + "'";
}
}  // namespace

Session runSession(const std::string& script, const std::filesystem::path& out,
                   const SessionOptions& options) {
    Session s;
    s.out = out;
    std::filesystem::create_directories(out);
    const auto scriptFile = out / "session.txt";
    {
        std::ofstream f(scriptFile);
        f << script;
    }
    const auto board = options.board.empty() ? sourceDir() / "board" / "sim" : options.board;
    std::string cmd = "env";
    // A session sees only the environment its test gives it: on a kiosk (or under a unit)
    // these would send it to the real gallery, camera or service manager.
    for (const char* name :
         {"PUPPET_ASSETS_DIR", "PUPPET_GALLERY_DIR", "PUPPET_CAMERA_DEVICE", "PUPPET_TOUCH_DEVICE",
          "PUPPET_GPIO_CHIP", "PUPPET_DRM_DEVICE", "PUPPET_DRM_CONNECTOR", "PUPPET_LOG_FILE",
          "PUPPET_CLIP_SET", "PUPPET_CAMERA_BACKEND", "PUPPET_BOARD", "STATE_DIRECTORY",
          "NOTIFY_SOCKET", "WATCHDOG_USEC", "JOURNAL_STREAM"}) {
        if (options.env.count(name) == 0) {
            cmd += std::string(" -u ") + name;
        }
    }
    for (const auto& [k, v] : options.env) {
        cmd += " " + k + "=" + quote(v);
    }
    cmd += " " + quote(PUPPET_KIOSK_BIN) + " --board " + quote(board.string()) + " --script " +
           quote(scriptFile.string()) + " --out " + quote(out.string());
    for (const auto& a : options.args) {
        cmd += " " + quote(a);
    }
    cmd += " 2> " + quote((out / "log.txt").string()) + " > /dev/null";
    const int r = std::system(cmd.c_str());
    s.exitCode = WIFEXITED(r) ? WEXITSTATUS(r) : 128 + WTERMSIG(r);
    s.log = readAll(out / "log.txt");
    std::istringstream ev(readAll(out / "events.jsonl"));
    std::string line;
    while (std::getline(ev, line)) {
        if (line.empty()) {
            continue;
        }
        try {
            const auto j = nlohmann::json::parse(line);
            s.events.push_back({j.at("t_ms").get<std::int64_t>(), j.at("state").get<std::string>(),
                                j.value("detail", std::string())});
        } catch (const nlohmann::json::exception&) {
            // A power cut may leave a torn last line; the others still count.
        }
    }
    return s;
}

std::optional<double> numberAfter(const std::string& text, const std::string& key) {
    const auto p = text.find(key);
    if (p == std::string::npos) {
        return std::nullopt;
    }
    char* end = nullptr;
    const double v = std::strtod(text.c_str() + p + key.size(), &end);
    if (end == text.c_str() + p + key.size()) {
        return std::nullopt;
    }
    return v;
}

}  // namespace puppet::testing
