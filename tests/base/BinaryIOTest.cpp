#include <puppet/base/BinaryIO.hpp>

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace puppet::bin
