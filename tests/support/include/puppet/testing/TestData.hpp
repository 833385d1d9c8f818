#pragma once

// Where the shared test data lives: $PUPPET_DATA_DIR, else ../shared/data beside the checkout.
// Tests that need it skip with a clear message when it is absent, so a fresh clone still passes.

#include <filesystem>
#include <optional>
#include <string>

namespace puppet::testing {

std::optional<std::filesystem::path> dataDir();
// The file or folder below the data folder, if it exists.
std::optional<std::filesystem::path> dataPath(const std::string& relative);
// The project's source folder (for assets and golden files).
std::filesystem::path sourceDir();

}  // namespace puppet::testing

// Inside a TEST: binds `var` to the data path or skips the test, naming what is missing.
#define PUPPET_REQUIRE_DATA(var, relative)                                                  \
    const auto var##Opt = ::puppet::testing::dataPath(relative);                            \
    if (!var##Opt) {                                                                        \
        GTEST_SKIP() << "test data not found: " << (relative)                               \
                     << " (set PUPPET_DATA_DIR or put the shared data at ../shared/data)"; \
    }                                                                                       \
    const std::filesystem::path var = *var##Opt
