#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include <puppet/base/Log.hpp>
#include <puppet/firmware/Service.hpp>
#include <puppet/testing/ScratchDir.hpp>

namespace puppet::firmware {
namespace {

std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();  // not istreambuf_iterator: g++ -O3 -Werror sees a null dereference
    return text.str();
}

TEST(LogFile, IsRotatedAtItsSizeSoItNeverFillsTheGallerysDisk) {
    // The log file lives on the gallery's disk: unbounded, weeks of lines (or a camera sending
    // bad frames) filled it and every child's save failed.
    const puppet::testing::ScratchDir scratch("puppet-logfile");
    const auto& dir = scratch.path();
    const auto file = dir / "kiosk.log";
    constexpr std::uint64_t kMax = 4096;
    installLogSink(file.string(), kMax);
    for (int i = 0; i < 150; ++i) {
        log::info("test", "line " + std::to_string(i) + " of a long day at the kiosk");
    }
    installLogSink();  // closes the file
    ASSERT_TRUE(std::filesystem::exists(file));
    ASSERT_TRUE(std::filesystem::exists(dir / "kiosk.log.1"));
    EXPECT_LE(std::filesystem::file_size(file), kMax);
    EXPECT_LE(std::filesystem::file_size(dir / "kiosk.log.1"), kMax);
    EXPECT_GT(std::filesystem::file_size(dir / "kiosk.log.1"), kMax / 2);
    // The newest line is in the file, and nothing else is kept beside the two.
    EXPECT_NE(slurp(file).find("line 149 of"), std::string::npos);
    EXPECT_EQ(slurp(file).find("line 0 of"), std::string::npos);
    int files = 0;
    for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) {
        ++files;
    }
    EXPECT_EQ(files, 2);
    // Reopened after a restart, it goes on from its size.
    installLogSink(file.string(), kMax);
    log::warning("test", "after the restart");
    installLogSink();
    EXPECT_NE(slurp(file).find("after the restart"), std::string::npos);
    EXPECT_LE(std::filesystem::file_size(file), kMax);
}

}  // namespace
}  // namespace puppet::firmware
