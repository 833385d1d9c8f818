#include <cerrno>
#include <cstdlib>
#include <system_error>
#include <utility>
#include <vector>

#include <puppet/testing/ScratchDir.hpp>

namespace puppet::testing {

namespace {

std::filesystem::path tempRoot() {
    for (const char* name : {"TEST_TMPDIR", "TMPDIR"}) {
        if (const char* v = std::getenv(name); v != nullptr && *v != '\0') {
            return v;
        }
    }
    return "/tmp";
}

}  // namespace

ScratchDir::ScratchDir(const std::string& prefix) {
    const std::string pattern = (tempRoot() / (prefix + "-XXXXXX")).string();
    std::vector<char> name(pattern.begin(), pattern.end());
    name.push_back('\0');
    if (::mkdtemp(name.data()) == nullptr) {
        throw std::system_error(errno, std::generic_category(), "mkdtemp " + pattern);
    }
    path_ = name.data();
}

ScratchDir::~ScratchDir() {
    if (!path_.empty()) {
        std::error_code ec;
        std::filesystem::remove_all(path_, ec);
    }
}

ScratchDir::ScratchDir(ScratchDir&& other) noexcept : path_(std::exchange(other.path_, {})) {}

}  // namespace puppet::testing
