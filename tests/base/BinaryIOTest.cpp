#include <csignal>
#include <filesystem>
#include <iterator>
#include <sys/resource.h>

#include <gtest/gtest.h>

#include <puppet/base/BinaryIO.hpp>
#include <puppet/testing/ScratchDir.hpp>

namespace puppet::bin {
namespace {

std::vector<std::uint8_t> sample() {
    Writer w;
    w.put<std::uint32_t>(0xdeadbeef);
    w.put<double>(0.25);
    const std::vector<float> xs{1.0f, 2.0f, 3.5f};
    w.putArray(std::span<const float>(xs));
    w.putString("hello");
    return seal("PUPTEST", 2, w.bytes());
}

TEST(BinaryIO, RoundTripsValues) {
    const auto file = sample();
    auto opened = open(file, "PUPTEST", 2);
    ASSERT_TRUE(opened) << opened.error().message;
    EXPECT_EQ(opened->version, 2u);
    Reader r(opened->payload);
    std::uint32_t u = 0;
    double d = 0;
    std::vector<float> xs;
    std::string s;
    ASSERT_TRUE(r.get(u));
    ASSERT_TRUE(r.get(d));
    ASSERT_TRUE(r.getArray(xs, 10));
    ASSERT_TRUE(r.getString(s, 100));
    EXPECT_EQ(u, 0xdeadbeefu);
    EXPECT_EQ(d, 0.25);
    EXPECT_EQ(xs, (std::vector<float>{1.0f, 2.0f, 3.5f}));
    EXPECT_EQ(s, "hello");
    EXPECT_TRUE(r.atEnd());
}

TEST(BinaryIO, RejectsEveryTruncation) {
    const auto file = sample();
    for (std::size_t n = 0; n < file.size(); ++n) {
        auto opened = open(std::span(file).first(n), "PUPTEST", 2);
        EXPECT_FALSE(opened) << "a file cut to " << n << " bytes was accepted";
    }
}

TEST(BinaryIO, RejectsAFlippedBitAnywhereInThePayload) {
    const auto file = sample();
    for (std::size_t i = kHeaderSize; i < file.size(); ++i) {
        auto bad = file;
        bad[i] ^= 0x10;
        auto opened = open(bad, "PUPTEST", 2);
        ASSERT_FALSE(opened);
        EXPECT_EQ(opened.error().code, Errc::Corrupt);
    }
}

TEST(BinaryIO, RejectsFutureVersionsAndOtherMagic) {
    const auto file = sample();
    auto future = open(file, "PUPTEST", 1);
    ASSERT_FALSE(future);
    EXPECT_EQ(future.error().code, Errc::Unsupported);
    auto other = open(file, "PUPRIG", 9);
    ASSERT_FALSE(other);
    EXPECT_EQ(other.error().code, Errc::ParseError);
    // The version lies outside the checksum: 0, or a bit flipped high, is a damaged header,
    // which a gallery quarantines, not a newer file it keeps for a newer firmware.
    for (const int v : {0, 18, 0x81}) {
        auto bad = file;
        bad[8] = static_cast<std::uint8_t>(v);
        auto opened = open(bad, "PUPTEST", 1);
        ASSERT_FALSE(opened);
        EXPECT_EQ(opened.error().code, Errc::Corrupt) << "version " << v;
        EXPECT_NE(opened.error().message.find("header is damaged"), std::string::npos);
    }
    auto newer = file;
    newer[8] = 17;  // 16 ahead of 1: still taken as newer
    EXPECT_EQ(open(newer, "PUPTEST", 1).error().code, Errc::Unsupported);
}

TEST(BinaryIO, RefusesCountsAboveTheLimitWithoutAllocating) {
    Writer w;
    w.put<std::uint64_t>(1ull << 60);  // a count no file could hold
    Reader r(w.bytes());
    std::vector<double> out;
    auto s = r.getArray(out, 1000);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().code, Errc::TooLarge);
    EXPECT_TRUE(out.empty());
}

TEST(BinaryIO, RefusesCountsLargerThanTheRemainingBytes) {
    Writer w;
    w.put<std::uint64_t>(500);
    w.put<double>(1.0);
    Reader r(w.bytes());
    std::vector<double> out;
    auto s = r.getArray(out, 1000);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().code, Errc::Corrupt);
}

TEST(BinaryIO, Crc32MatchesTheStandardCheckValue) {
    const std::string_view check = "123456789";
    EXPECT_EQ(crc32(std::span(reinterpret_cast<const std::uint8_t*>(check.data()), check.size())),
              0xCBF43926u);
}

namespace fs = std::filesystem;

puppet::testing::ScratchDir freshDir(const std::string& name) {
    return puppet::testing::ScratchDir("puppet-binio-" + name);
}

// (readFile, not istreambuf_iterator: GCC 12 at -O3 warns of a null dereference in it.)
std::string contents(const fs::path& p) {
    const auto bytes = readFile(p, 1u << 20);
    return bytes ? std::string(bytes->begin(), bytes->end()) : std::string("(unreadable)");
}

std::size_t entries(const fs::path& d) {
    return static_cast<std::size_t>(
        std::distance(fs::directory_iterator(d), fs::directory_iterator()));
}

std::span<const std::uint8_t> bytesOf(const std::string& s) {
    return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

TEST(BinaryIO, WriteFileReplacesTheWholeFile) {
    const auto dir = freshDir("replace");
    ASSERT_TRUE(writeFile(dir / "a.bin", bytesOf(std::string(5000, 'x'))));
    ASSERT_TRUE(writeFile(dir / "a.bin", bytesOf("short")));
    EXPECT_EQ(contents(dir / "a.bin"), "short");
    EXPECT_EQ(entries(dir.path()), 1u) << "no temporary file is left";
}

TEST(BinaryIO, AFullDiskLeavesTheOldFile) {
    // The file-size limit makes write() fail with EFBIG part way, as a full disk would.
    const auto dir = freshDir("full");
    const std::string old(300, 'o');
    ASSERT_TRUE(writeFile(dir / "keep.rig", bytesOf(old)));
    rlimit saved{};
    ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &saved), 0);
    const auto oldHandler = std::signal(SIGXFSZ, SIG_IGN);
    rlimit small = saved;
    small.rlim_cur = 4096;
    ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
    const auto st = writeFile(dir / "keep.rig", bytesOf(std::string(100000, 'n')));
    ::setrlimit(RLIMIT_FSIZE, &saved);
    std::signal(SIGXFSZ, oldHandler);
    ASSERT_FALSE(st);
    EXPECT_EQ(st.error().code, Errc::IoError);
    EXPECT_NE(st.error().message.find("keep.rig"), std::string::npos) << st.error().message;
    EXPECT_EQ(contents(dir / "keep.rig"), old);
    EXPECT_EQ(entries(dir.path()), 1u) << "the partial temporary file is removed";
}

TEST(BinaryIO, PendingFilesReplaceTheirTargetsOnlyWhenCommitted) {
    const auto dir = freshDir("pending");
    ASSERT_TRUE(writeFile(dir / "a.png", bytesOf("old a")));
    {
        auto a = PendingFile::write(dir / "a.png", bytesOf("new a"));
        ASSERT_TRUE(a) << a.error().message;
        EXPECT_EQ(contents(dir / "a.png"), "old a") << "not before commit";
        EXPECT_EQ(entries(dir.path()), 2u);
    }
    EXPECT_EQ(contents(dir / "a.png"), "old a") << "dropped without commit";
    EXPECT_EQ(entries(dir.path()), 1u);
    auto b = PendingFile::write(dir / "b.png", bytesOf("new b"));
    ASSERT_TRUE(b);
    ASSERT_TRUE(b->commit());
    EXPECT_EQ(contents(dir / "b.png"), "new b");
    EXPECT_FALSE(b->commit()) << "a second commit has nothing to rename";
    EXPECT_EQ(entries(dir.path()), 2u);
}

TEST(BinaryIO, FoldersAreNamedAsFolders) {
    const auto dir = freshDir("folder");
    fs::create_directory(dir / "x.rig");
    const auto w = writeFile(dir / "x.rig", bytesOf("data"));
    ASSERT_FALSE(w);
    EXPECT_NE(w.error().message.find("is a folder"), std::string::npos) << w.error().message;
    const auto r = readFile(dir / "x.rig", 100);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("is a folder"), std::string::npos) << r.error().message;
    const auto missing = readFile(dir / "nope.rig", 100);
    ASSERT_FALSE(missing);
    EXPECT_EQ(missing.error().code, Errc::NotFound);
    const auto nowhere = writeFile(dir / "no" / "x.rig", bytesOf("data"));
    ASSERT_FALSE(nowhere);
    EXPECT_EQ(nowhere.error().code, Errc::NotFound);
}

}  // namespace
}  // namespace puppet::bin
