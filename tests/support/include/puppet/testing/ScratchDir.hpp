#pragma once

// A test's scratch folder: made fresh with mkdtemp under the temporary folder (as
// ::testing::TempDir(): $TEST_TMPDIR, else $TMPDIR, else /tmp), so two test runs at once never
// share a name, and removed with all it holds when the object goes (errors ignored, even on a
// failed ASSERT's early return). No gtest needed: benchmarks and fuzzers link this library too.

#include <filesystem>
#include <string>

namespace puppet::testing {

class ScratchDir {
public:
    // The folder is named `prefix` plus "-" and six random characters (a readable name for
    // whoever finds one a crashed test left). Throws std::system_error if it cannot be made.
    explicit ScratchDir(const std::string& prefix);
    ~ScratchDir();
    ScratchDir(ScratchDir&& other) noexcept;  // `other` then owns nothing
    ScratchDir(const ScratchDir&) = delete;
    ScratchDir& operator=(const ScratchDir&) = delete;
    ScratchDir& operator=(ScratchDir&&) = delete;

    const std::filesystem::path& path() const { return path_; }
    // A path inside the folder; nothing is created.
    std::filesystem::path operator/(const std::filesystem::path& name) const {
        return path_ / name;
    }

private:
    std::filesystem::path path_;
};

}  // namespace puppet::testing
