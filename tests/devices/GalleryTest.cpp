#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/drivers/FileSystem.hpp>
#include <puppet/drivers/Gallery.hpp>
#include <puppet/drivers/MemoryFileSystem.hpp>
#include <puppet/testing/ScratchDir.hpp>

namespace puppet::drivers {

bool operator==(const GalleryEntry& a, const GalleryEntry& b) {
    return a.name == b.name && a.createdUnixMs == b.createdUnixMs && a.rig == b.rig &&
           a.thumbnail == b.thumbnail;
}

namespace {

using Model = MemoryFileSystem::CrashModel;
constexpr Model kModels[] = {Model::SyncedOnly, Model::NamespaceKept, Model::TornData,
                             Model::Everything};

std::vector<std::uint8_t> pngThumbnail(int seed) {
    cv::Mat img(48, 64, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::circle(img, {20 + seed % 20, 24}, 10 + seed % 7, cv::Scalar(seed * 40 % 255, 0, 200), 3);
    std::vector<std::uint8_t> png;
    EXPECT_TRUE(cv::imencode(".png", img, png));
    return png;
}

GalleryEntry makeEntry(const std::string& name, int seed, std::size_t rigBytes = 3000) {
    GalleryEntry e;
    e.name = name;
    e.createdUnixMs = 1700000000000 + seed;
    e.rig.resize(rigBytes);
    std::uint32_t x = 2463534242u + static_cast<std::uint32_t>(seed);
    for (auto& b : e.rig) {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        b = static_cast<std::uint8_t>(x);
    }
    e.thumbnail = pngThumbnail(seed);
    return e;
}

GalleryConfig memoryConfig() {
    GalleryConfig c;
    c.root = "/gallery";
    return c;
}

// Every entry of a freshly opened gallery, loaded and checked, oldest first.
std::vector<GalleryEntry> loadAll(Gallery& g) {
    std::vector<GalleryEntry> out;
    const auto items = g.items();
    for (auto it = items.rbegin(); it != items.rend(); ++it) {
        auto e = g.load(it->id);
        EXPECT_TRUE(e) << e.error().message;
        if (e) {
            out.push_back(*e);
        }
    }
    return out;
}

TEST(Gallery, SavesAndLoadsAcrossReopen) {
    MemoryFileSystem fs;
    const auto a = makeEntry("Anna's dragon", 1);
    const auto b = makeEntry("Bob", 2);
    {
        auto g = Gallery::open(fs, memoryConfig());
        ASSERT_TRUE(g) << g.error().message;
        auto ida = (*g)->save(a);
        auto idb = (*g)->save(b);
        ASSERT_TRUE(ida && idb);
        EXPECT_LT(*ida, *idb);
        ASSERT_EQ((*g)->items().size(), 2u);
        EXPECT_EQ((*g)->items()[0].name, "Bob");  // newest first
    }
    EXPECT_TRUE(fs.exists("/gallery/entry-0000000001.ppg"));
    auto g = Gallery::open(fs, memoryConfig());
    ASSERT_TRUE(g);
    EXPECT_EQ(loadAll(**g), (std::vector<GalleryEntry>{a, b}));
    EXPECT_TRUE((*g)->problems().empty());
    // Numbering continues after the newest on disk.
    auto idc = (*g)->save(makeEntry("C", 3));
    ASSERT_TRUE(idc);
    EXPECT_EQ(*idc, 3u);
}

TEST(Gallery, OldestIsRemovedBeyondMaxEntries) {
    MemoryFileSystem fs;
    auto config = memoryConfig();
    config.maxEntries = 3;
    auto g = Gallery::open(fs, config);
    ASSERT_TRUE(g);
    for (int i = 1; i <= 5; ++i) {
        ASSERT_TRUE((*g)->save(makeEntry("n" + std::to_string(i), i)));
    }
    ASSERT_EQ((*g)->size(), 3u);
    EXPECT_EQ((*g)->items()[0].name, "n5");
    EXPECT_EQ((*g)->items()[2].name, "n3");
    EXPECT_FALSE(fs.exists("/gallery/entry-0000000001.ppg"));
    EXPECT_FALSE(fs.exists("/gallery/entry-0000000002.ppg"));
    EXPECT_TRUE(fs.exists("/gallery/entry-0000000003.ppg"));
}

TEST(Gallery, OldestIsRemovedBeyondTotalBytes) {
    MemoryFileSystem fs;
    auto config = memoryConfig();
    const auto one = Gallery::encode(makeEntry("x", 1, 10000)).size();
    config.maxTotalBytes = one * 2 + one / 2;  // room for two
    auto g = Gallery::open(fs, config);
    ASSERT_TRUE(g);
    for (int i = 1; i <= 4; ++i) {
        ASSERT_TRUE((*g)->save(makeEntry("x", i, 10000)));
    }
    EXPECT_EQ((*g)->size(), 2u);
    EXPECT_LE((*g)->totalBytes(), config.maxTotalBytes);
    EXPECT_EQ((*g)->items().back().id, 3u);
}

TEST(Gallery, BadInputIsRefusedWithAReason) {
    MemoryFileSystem fs;
    auto g = Gallery::open(fs, memoryConfig());
    ASSERT_TRUE(g);
    auto noPng = makeEntry("a", 1);
    noPng.thumbnail = {1, 2, 3, 4, 5, 6, 7, 8, 9};
    auto r = (*g)->save(noPng);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, Errc::InvalidArgument);
    EXPECT_NE(r.error().message.find("PNG"), std::string::npos);
    auto noRig = makeEntry("a", 1);
    noRig.rig.clear();
    EXPECT_FALSE((*g)->save(noRig));
    auto longName = makeEntry(std::string(300, 'x'), 1);
    EXPECT_FALSE((*g)->save(longName));
    EXPECT_EQ((*g)->size(), 0u);
    EXPECT_EQ((*g)->load(99).error().code, Errc::NotFound);
    EXPECT_EQ((*g)->replace(99, makeEntry("a", 1)).error().code, Errc::NotFound);
    GalleryConfig empty;
    empty.root = "";
    EXPECT_FALSE(Gallery::open(fs, empty));
}

TEST(Gallery, CorruptEntryIsQuarantinedOnOpenAndReported) {
    MemoryFileSystem fs;
    const auto a = makeEntry("a", 1);
    const auto b = makeEntry("b", 2);
    {
        auto g = Gallery::open(fs, memoryConfig());
        ASSERT_TRUE(g);
        ASSERT_TRUE((*g)->save(a));
        ASSERT_TRUE((*g)->save(b));
    }
    auto bytes = *fs.contents("/gallery/entry-0000000001.ppg");
    bytes[bytes.size() / 2] ^= 0x40;  // one flipped bit in the payload
    fs.setContents("/gallery/entry-0000000001.ppg", bytes);
    auto g = Gallery::open(fs, memoryConfig());
    ASSERT_TRUE(g);
    ASSERT_EQ((*g)->problems().size(), 1u);
    EXPECT_EQ((*g)->problems()[0].file, "entry-0000000001.ppg");
    EXPECT_TRUE((*g)->problems()[0].quarantined);
    EXPECT_NE((*g)->problems()[0].reason.find("checksum"), std::string::npos)
        << (*g)->problems()[0].reason;
    EXPECT_EQ(loadAll(**g), std::vector<GalleryEntry>{b});
    EXPECT_FALSE(fs.exists("/gallery/entry-0000000001.ppg"));
    EXPECT_EQ(fs.contents("/gallery/quarantine/entry-0000000001.ppg"), bytes);
}

TEST(Gallery, TruncatedAndForeignFilesAreQuarantined) {
    MemoryFileSystem fs;
    {
        auto g = Gallery::open(fs, memoryConfig());
        ASSERT_TRUE(g);
        ASSERT_TRUE((*g)->save(makeEntry("a", 1)));
        ASSERT_TRUE((*g)->save(makeEntry("b", 2)));
    }
    auto bytes = *fs.contents("/gallery/entry-0000000002.ppg");
    bytes.resize(bytes.size() - 100);
    fs.setContents("/gallery/entry-0000000002.ppg", bytes);
    fs.setContents("/gallery/entry-0000000007.ppg", {'h', 'e', 'l', 'l', 'o'});
    fs.setContents("/gallery/notes.txt", {'k'});  // not ours: left alone
    auto g = Gallery::open(fs, memoryConfig());
    ASSERT_TRUE(g);
    EXPECT_EQ((*g)->size(), 1u);
    EXPECT_EQ((*g)->problems().size(), 2u);
    EXPECT_TRUE(fs.exists("/gallery/notes.txt"));
    // The next id is above every name seen, damaged ones included.
    auto id = (*g)->save(makeEntry("c", 3));
    ASSERT_TRUE(id);
    EXPECT_EQ(*id, 8u);
}

TEST(Gallery, CorruptionFoundOnLoadIsQuarantined) {
    MemoryFileSystem fs;
    auto g = Gallery::open(fs, memoryConfig());
    ASSERT_TRUE(g);
    auto id = (*g)->save(makeEntry("a", 1));
    ASSERT_TRUE(id);
    auto bytes = *fs.contents("/gallery/entry-0000000001.ppg");
    bytes[40] ^= 1;
    fs.setContents("/gallery/entry-0000000001.ppg", bytes);  // bit rot after open
    auto e = (*g)->load(*id);
    ASSERT_FALSE(e);
    EXPECT_EQ(e.error().code, Errc::Corrupt);
    EXPECT_EQ((*g)->size(), 0u);
    ASSERT_EQ((*g)->problems().size(), 1u);
    EXPECT_TRUE(fs.exists("/gallery/quarantine/entry-0000000001.ppg"));
}

TEST(Gallery, LoadingEveryEntryWhileSomeTurnOutBrokenVisitsEachOnce) {
    // The kiosk's start: load every listed entry; two of four were damaged after open, so
    // load() drops them from the list while the caller walks it.
    MemoryFileSystem fs;
    auto g = Gallery::open(fs, memoryConfig());
    ASSERT_TRUE(g);
    for (int i = 1; i <= 4; ++i) {
        ASSERT_TRUE((*g)->save(makeEntry("n" + std::to_string(i), i)));
    }
    for (const char* f : {"/gallery/entry-0000000004.ppg", "/gallery/entry-0000000003.ppg"}) {
        auto bytes = *fs.contents(f);
        bytes[40] ^= 1;
        fs.setContents(f, bytes);
    }
    std::vector<EntryId> good, bad;
    for (const auto& item : (*g)->items()) {
        (((*g)->load(item.id)) ? good : bad).push_back(item.id);
    }
    EXPECT_EQ(bad, (std::vector<EntryId>{4, 3}));
    EXPECT_EQ(good, (std::vector<EntryId>{2, 1}));
    EXPECT_EQ((*g)->size(), 2u);
    EXPECT_EQ((*g)->items().size(), 2u);
    EXPECT_EQ((*g)->problems().size(), 2u);
}

TEST(Gallery, QuarantineKeepsOnlyTheNewestFiles) {
    MemoryFileSystem fs;
    auto config = memoryConfig();
    config.maxQuarantined = 2;
    ASSERT_TRUE(Gallery::open(fs, config));
    for (int i = 1; i <= 5; ++i) {
        fs.setContents("/gallery/" + Gallery::fileName(static_cast<EntryId>(i)), {1, 2, 3});
    }
    auto g = Gallery::open(fs, config);
    ASSERT_TRUE(g);
    EXPECT_EQ((*g)->problems().size(), 5u);
    auto q = fs.listDirectory("/gallery/quarantine");
    ASSERT_TRUE(q);
    ASSERT_EQ(q->size(), 2u);
    EXPECT_EQ((*q)[0].name, "entry-0000000004.ppg");
    EXPECT_EQ((*q)[1].name, "entry-0000000005.ppg");
}

TEST(Gallery, EntriesFromANewerFirmwareAreLeftInPlaceAfterARollback) {
    // 20 characters saved by a firmware whose entry format is version 2; this build reads 1.
    // They are not damaged: none may be quarantined, let alone deleted by the quarantine's cap.
    MemoryFileSystem fs;
    auto config = memoryConfig();
    config.maxQuarantined = 2;
    std::vector<std::vector<std::uint8_t>> newer;
    {
        auto g = Gallery::open(fs, config);  // the newer firmware's gallery, 48 entries at most
        ASSERT_TRUE(g);
        for (int i = 1; i <= 20; ++i) {
            auto id = (*g)->save(makeEntry("n" + std::to_string(i), i));
            ASSERT_TRUE(id);
            const std::string f = "/gallery/" + Gallery::fileName(*id);
            auto bytes = *fs.contents(f);
            bytes[8] = 2;  // the header's version
            fs.setContents(f, bytes);
            newer.push_back(bytes);
        }
    }
    config.maxEntries = 4;  // and this one keeps fewer: the bounds count only what it reads
    for (int boot = 0; boot < 2; ++boot) {
        auto g = Gallery::open(fs, config);
        ASSERT_TRUE(g);
        EXPECT_EQ((*g)->size(), static_cast<std::size_t>(boot)) << "only what this build saved";
        ASSERT_EQ((*g)->problems().size(), 20u);
        EXPECT_FALSE((*g)->problems()[0].quarantined);
        EXPECT_NE((*g)->problems()[0].reason.find("version 2"), std::string::npos);
        EXPECT_FALSE(fs.exists("/gallery/quarantine/entry-0000000001.ppg"));
        auto id = (*g)->save(makeEntry("after the rollback", 99 + boot));
        ASSERT_TRUE(id);
        EXPECT_EQ(*id, 21u + static_cast<EntryId>(boot)) << "ids stay above the newer entries";
    }
    for (std::size_t i = 0; i < newer.size(); ++i) {
        EXPECT_EQ(fs.contents("/gallery/" + Gallery::fileName(i + 1)), newer[i])
            << "entry " << i + 1 << " untouched";
    }
    // A staff clear removes them too: they are children's drawings all the same.
    auto g = Gallery::open(fs, config);
    ASSERT_TRUE(g);
    EXPECT_EQ((*g)->removeUnread(), 20u);
    EXPECT_FALSE(fs.exists("/gallery/entry-0000000001.ppg"));
    EXPECT_FALSE(fs.exists("/gallery/entry-0000000020.ppg"));
    EXPECT_EQ((*g)->removeUnread(), 0u);
}

TEST(Gallery, LeftoverTemporaryFileIsRemovedOnOpen) {
    MemoryFileSystem fs;
    ASSERT_TRUE(Gallery::open(fs, memoryConfig()));
    fs.setContents("/gallery/.tmp-1-entry-0000000001.ppg", {1, 2, 3});
    auto g = Gallery::open(fs, memoryConfig());
    ASSERT_TRUE(g);
    EXPECT_FALSE(fs.exists("/gallery/.tmp-1-entry-0000000001.ppg"));
    EXPECT_TRUE((*g)->problems().empty());
    EXPECT_EQ((*g)->size(), 0u);
}

// Records the calls of an atomic write, then forwards them.
class RecordingFileSystem final : public FileSystem {
public:
    explicit RecordingFileSystem(FileSystem& inner) : inner_(inner) {}
    std::vector<std::string> calls;
    SysResult<int> openForWrite(const std::string& p) override {
        calls.push_back("open " + p);
        return inner_.openForWrite(p);
    }
    SysResult<std::size_t> write(int fd, std::span<const std::uint8_t> b) override {
        if (calls.empty() || calls.back() != "write") {
            calls.push_back("write");
        }
        return inner_.write(fd, b);
    }
    SysStatus fsync(int fd) override {
        calls.push_back("fsync");
        return inner_.fsync(fd);
    }
    SysStatus close(int fd) override {
        calls.push_back("close");
        return inner_.close(fd);
    }
    SysStatus rename(const std::string& a, const std::string& b) override {
        calls.push_back("rename " + a + " " + b);
        return inner_.rename(a, b);
    }
    SysStatus unlink(const std::string& p) override {
        calls.push_back("unlink " + p);
        return inner_.unlink(p);
    }
    SysStatus makeDirectory(const std::string& p) override { return inner_.makeDirectory(p); }
    SysStatus fsyncDirectory(const std::string& p) override {
        calls.push_back("fsyncdir " + p);
        return inner_.fsyncDirectory(p);
    }
    SysResult<std::vector<std::uint8_t>> readFile(const std::string& p, std::uint64_t m) override {
        return inner_.readFile(p, m);
    }
    SysResult<std::vector<DirEntry>> listDirectory(const std::string& p) override {
        return inner_.listDirectory(p);
    }

private:
    FileSystem& inner_;
};

TEST(Gallery, SaveIsTempWriteFsyncCloseRenameFsyncFolder) {
    MemoryFileSystem mem;
    RecordingFileSystem fs(mem);
    auto g = Gallery::open(fs, memoryConfig());
    ASSERT_TRUE(g);
    fs.calls.clear();
    ASSERT_TRUE((*g)->save(makeEntry("a", 1)));
    const std::vector<std::string> expected = {
        "open /gallery/.tmp-1-entry-0000000001.ppg",
        "write",
        "fsync",
        "close",
        "rename /gallery/.tmp-1-entry-0000000001.ppg /gallery/entry-0000000001.ppg",
        "fsyncdir /gallery",
    };
    EXPECT_EQ(fs.calls, expected);
}

// The state a reopened gallery shows must be exactly one of `allowed` (oldest first), with no
// broken entry shown or quarantined.
void expectOneOf(MemoryFileSystem& fs, const GalleryConfig& config,
                 const std::vector<std::vector<GalleryEntry>>& allowed, const std::string& where) {
    auto g = Gallery::open(fs, config);
    ASSERT_TRUE(g) << where << ": " << g.error().message;
    EXPECT_TRUE((*g)->problems().empty())
        << where << ": " << (*g)->problems().front().file << " " << (*g)->problems().front().reason;
    const auto state = loadAll(**g);
    EXPECT_TRUE(std::find(allowed.begin(), allowed.end(), state) != allowed.end())
        << where << ": the gallery shows " << state.size() << " entries, not an allowed state";
    auto listed = fs.listDirectory(config.root);
    ASSERT_TRUE(listed);
    for (const auto& d : *listed) {
        EXPECT_FALSE(d.name.starts_with(".tmp-")) << where << ": " << d.name << " left behind";
    }
}

// Runs `op` on a gallery holding `before`, with the power cut after every possible number of
// calls, under every crash model; checks the reopened gallery each time. `op` returns whether
// it succeeded: when the power stayed on, it must have, and the new state (allowed.back()) is
// owed under every model (a success that is not durable fails here).
template <class Op>
void cutEverywhere(const GalleryConfig& config, const std::vector<GalleryEntry>& before, Op op,
                   const std::vector<std::vector<GalleryEntry>>& allowed) {
    for (const Model model : kModels) {
        std::size_t steps = 0;
        for (std::size_t n = 0;; ++n) {
            MemoryFileSystem fs;
            bool ok = false;
            {
                auto g = Gallery::open(fs, config);
                ASSERT_TRUE(g);
                for (const auto& e : before) {
                    ASSERT_TRUE((*g)->save(e));
                }
                fs.cutPowerAfter(n);
                ok = op(**g);
            }
            const bool cut = fs.powerCut();
            fs.powerCycle(model);
            const std::string where = "model " + std::to_string(static_cast<int>(model)) +
                                      ", cut after " + std::to_string(n) + " calls";
            if (!cut) {
                EXPECT_TRUE(ok) << where << ": the operation failed with the power on";
            }
            const std::vector<std::vector<GalleryEntry>> owed{allowed.back()};
            expectOneOf(fs, config, cut ? allowed : owed, where);
            if (!cut) {
                steps = n;
                break;
            }
        }
        // The operation really had several syscall boundaries to cut at.
        EXPECT_GE(steps, 6u);
    }
}

TEST(GalleryPowerCut, SaveInterruptedAtEveryStepKeepsOldOrNew) {
    const auto a = makeEntry("a", 1);
    const auto b = makeEntry("b", 2);
    const auto c = makeEntry("c", 3, 50000);
    cutEverywhere(memoryConfig(), {a, b}, [&](Gallery& g) { return static_cast<bool>(g.save(c)); },
                  {{a, b}, {a, b, c}});
}

TEST(GalleryPowerCut, ReplaceInterruptedAtEveryStepKeepsOldOrNew) {
    const auto a = makeEntry("a", 1);
    const auto b = makeEntry("b", 2);
    const auto b2 = makeEntry("b renamed", 22, 7000);
    cutEverywhere(memoryConfig(), {a, b},
                  [&](Gallery& g) { return static_cast<bool>(g.replace(2, b2)); },
                  {{a, b}, {a, b2}});
}

TEST(GalleryPowerCut, SaveThatEvictsInterruptedAtEveryStep) {
    auto config = memoryConfig();
    config.maxEntries = 2;
    const auto a = makeEntry("a", 1);
    const auto b = makeEntry("b", 2);
    const auto c = makeEntry("c", 3);
    // A cut between the rename and the eviction leaves three files; reopening enforces the bound.
    cutEverywhere(config, {a, b}, [&](Gallery& g) { return static_cast<bool>(g.save(c)); },
                  {{a, b}, {b, c}});
}

TEST(GalleryPowerCut, TheModelCatchesAWriteWithoutFsync) {
    // A control for the tests above: renaming a file that was never fsynced is exactly the bug
    // they guard against, and the crash model must expose it.
    MemoryFileSystem fs;
    const auto a = makeEntry("a", 1);
    {
        auto g = Gallery::open(fs, memoryConfig());
        ASSERT_TRUE(g);
        ASSERT_TRUE((*g)->save(a));
    }
    const auto bytes = Gallery::encode(makeEntry("a changed", 2));
    auto fd = fs.openForWrite("/gallery/.tmp-x");
    ASSERT_TRUE(fd);
    ASSERT_TRUE(fs.write(*fd, bytes));
    ASSERT_TRUE(fs.close(*fd));
    ASSERT_TRUE(fs.rename("/gallery/.tmp-x", "/gallery/entry-0000000001.ppg"));
    ASSERT_TRUE(fs.fsyncDirectory("/gallery"));
    fs.powerCycle(Model::NamespaceKept);
    auto g = Gallery::open(fs, memoryConfig());
    ASSERT_TRUE(g);
    EXPECT_EQ((*g)->size(), 0u);
    ASSERT_EQ((*g)->problems().size(), 1u);  // the zero-length file is caught, not shown
    EXPECT_TRUE((*g)->problems()[0].quarantined);
}

TEST(GalleryFullDisk, SaveFailsCleanlyAndKeepsWhatWasSaved) {
    MemoryFileSystem fs;
    const auto a = makeEntry("a", 1);
    const auto b = makeEntry("b", 2);
    auto g = Gallery::open(fs, memoryConfig());
    ASSERT_TRUE(g);
    ASSERT_TRUE((*g)->save(a));
    ASSERT_TRUE((*g)->save(b));
    fs.setCapacity(fs.usedBytes() + 1000);  // less than one more entry
    auto r = (*g)->save(makeEntry("c", 3, 20000));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, Errc::IoError);
    EXPECT_NE(r.error().message.find("disk is full"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("2 saved entries are untouched"), std::string::npos);
    EXPECT_EQ((*g)->size(), 2u);
    // The partial temporary file was removed, so the space is free again.
    auto listed = fs.listDirectory("/gallery");
    ASSERT_TRUE(listed);
    EXPECT_EQ(listed->size(), 2u);
    EXPECT_EQ(loadAll(**g), (std::vector<GalleryEntry>{a, b}));
    // A replace that does not fit leaves the old entry.
    EXPECT_FALSE((*g)->replace(1, makeEntry("a2", 5, 20000)));
    fs.setCapacity(std::nullopt);
    ASSERT_TRUE((*g)->save(makeEntry("c", 3, 20000)));
    fs.powerCycle(Model::SyncedOnly);
    auto reopened = Gallery::open(fs, memoryConfig());
    ASSERT_TRUE(reopened);
    EXPECT_EQ((*reopened)->size(), 3u);
    EXPECT_EQ((*reopened)->load(1).value(), a);
}

TEST(GalleryFullDisk, FailedFsyncKeepsTheOldEntry) {
    MemoryFileSystem fs;
    const auto a = makeEntry("a", 1);
    auto g = Gallery::open(fs, memoryConfig());
    ASSERT_TRUE(g);
    ASSERT_TRUE((*g)->save(a));
    fs.failNext(MemoryFileSystem::Call::Fsync, EIO);
    auto s = (*g)->replace(1, makeEntry("a2", 2));
    ASSERT_FALSE(s);
    EXPECT_NE(s.error().message.find("Input/output error"), std::string::npos) << s.error().message;
    EXPECT_EQ((*g)->load(1).value(), a);
    EXPECT_EQ((*g)->items()[0].name, "a");
    EXPECT_FALSE(fs.exists("/gallery/.tmp-2-entry-0000000001.ppg"));
}

TEST(GalleryFullDisk, UnreadableFolderFailsOpenWithTheReason) {
    MemoryFileSystem fs;
    fs.failNext(MemoryFileSystem::Call::ListDirectory, EACCES);
    auto g = Gallery::open(fs, memoryConfig());
    ASSERT_FALSE(g);
    EXPECT_EQ(g.error().code, Errc::IoError);
    EXPECT_NE(g.error().message.find("Permission denied"), std::string::npos);
}

class StoragePosix : public ::testing::Test {
protected:
    const puppet::testing::ScratchDir dir_{
        std::string("puppet-gallery-") +
        ::testing::UnitTest::GetInstance()->current_test_info()->name()};
};

TEST_F(StoragePosix, RealFolderRoundTripAndQuarantine) {
    auto fs = makePosixFileSystem();
    GalleryConfig config;
    config.root = (dir_ / "gallery").string();
    const auto a = makeEntry("a", 1);
    const auto b = makeEntry("b", 2);
    {
        auto g = Gallery::open(*fs, config);
        ASSERT_TRUE(g) << g.error().message;
        ASSERT_TRUE((*g)->save(a));
        ASSERT_TRUE((*g)->save(b));
    }
    {
        std::fstream f(dir_ / "gallery" / "entry-0000000002.ppg",
                       std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(60);
        f.put('\x5a');
    }
    std::ofstream(dir_ / "gallery" / ".tmp-9-entry-0000000003.ppg") << "partial";
    auto g = Gallery::open(*fs, config);
    ASSERT_TRUE(g);
    EXPECT_EQ(loadAll(**g), std::vector<GalleryEntry>{a});
    ASSERT_EQ((*g)->problems().size(), 1u);
    EXPECT_TRUE(std::filesystem::exists(dir_ / "gallery" / "quarantine" / "entry-0000000002.ppg"));
    EXPECT_FALSE(std::filesystem::exists(dir_ / "gallery" / ".tmp-9-entry-0000000003.ppg"));
}

TEST_F(StoragePosix, FactoryFallsBackToMemoryWhenTheFolderIsUnusable) {
    GalleryConfig config;
    config.root = (dir_ / "missing-parent" / "gallery").string();
    auto opened = openGallery(config);
    ASSERT_TRUE(opened.gallery);
    EXPECT_EQ(opened.backend, "memory");
    ASSERT_EQ(opened.failures.size(), 1u);
    EXPECT_NE(opened.failures[0].find("No such file or directory"), std::string::npos);
    EXPECT_TRUE(opened.gallery->save(makeEntry("kept until restart", 1)));

    config.root = (dir_ / "gallery").string();
    auto real = openGallery(config);
    EXPECT_EQ(real.backend, "posix");
    EXPECT_TRUE(real.failures.empty());
}

}  // namespace
}  // namespace puppet::drivers
