#include <puppet/testing/TestData.hpp>

#include <cstdlib>

namespace puppet::testing {

namespace {

std::optional<std::filesystem::path> existing(const char* value) {
    if (value == nullptr || *value == '\0') {
        return std::nullopt;
    }
    std::filesystem::path p(value);
    std::error_code ec;
    if (std::filesystem::is_directory(p, ec)) {
        return std::filesystem::canonical(p, ec);
    }
    return std::nullopt;
}

}  // namespace

std::optional<std::filesystem::path> dataDir() {
    if (const char* env = std::getenv("PUPPET_DATA_DIR"); env != nullptr && *env != '\0') {
        return existing(env);  // an explicit setting is never silently replaced
    }
    if (auto p = existing(std::getenv("PUPPET_DEFAULT_DATA_DIR"))) {
        return p;
    }
    return existing(PUPPET_BUILD_DEFAULT_DATA_DIR);
}

std::optional<std::filesystem::path> dataPath(const std::string& relative) {
    auto dir = dataDir();
    if (!dir) {
        return std::nullopt;
    }
    auto p = *dir / relative;
    std::error_code ec;
    if (!std::filesystem::exists(p, ec)) {
        return std::nullopt;
    }
    return p;
}

std::filesystem::path sourceDir() {
    if (const char* env = std::getenv("PUPPET_SOURCE_DIR"); env != nullptr && *env != '\0') {
        return env;
    }
    return PUPPET_BUILD_SOURCE_DIR;
}

}  // namespace puppet::testing
