// The kiosk in this process on the simulated board: what its frame loop allocates once warm.

#include <cstdio>
#include <map>

#include <gtest/gtest.h>

#include <puppet/firmware/BoardConfig.hpp>
#include <puppet/firmware/Kiosk.hpp>
#include <puppet/firmware/Script.hpp>
#include <puppet/testing/Allocations.hpp>
#include <puppet/testing/ScratchDir.hpp>
#include <puppet/testing/TestData.hpp>

namespace puppet::firmware {
namespace {

TEST(KioskFrameLoop, AllocatesNothingPerFrameInAttractShowCheckAndStaff) {
    PUPPET_REQUIRE_DATA(photo, "animated-drawings/characters/char4/original_img.png");
    const puppet::testing::ScratchDir scratch("puppet-kiosk-frameloop");
    const auto out = scratch / "out";  // not there yet
    Variables vars{{"out", out.string()},
                   {"build_assets", PUPPET_TEST_ASSETS_DIR},
                   {"install_prefix", "/usr"}};
    auto board = loadBoard(puppet::testing::sourceDir() / "board" / "sim", vars);
    ASSERT_TRUE(board) << board.error().message;
    auto script = parseScript("0 camera show " + photo.string() +
                                  "\n4000 button play press\n4100 button play release\n"
                                  "9000 button play press\n10200 button play release\n"
                                  "14000 button play press\n14100 button play release\n"
                                  "19000 touch hold 20 20 3500\n26000 quit\n",
                              "/");
    ASSERT_TRUE(script) << script.error().message;
    KioskOptions o;
    o.board = *board;
    o.script = *script;
    o.out = out;
    o.every = 1;  // the recorder's path too
    struct Count {
        std::size_t frames = 0, allocating = 0, allocations = 0;
    };
    std::map<State, Count> counts;
    std::size_t sinceChange = 0;
    State last = State::Staff;
    std::size_t eventsBefore = 0;
    Kiosk* self = nullptr;
    o.frameProbe = [&](bool begin, std::uint64_t, State st) {
        if (begin) {
            eventsBefore = self->events().size();
            puppet::testing::countThisThread();
            return;
        }
        puppet::testing::stopCounting();
        sinceChange = st == last ? sinceChange + 1 : 0;
        last = st;
        // Warm frames only: 45 frames into a state, and no event written in this frame.
        if (sinceChange > 45 && self->events().size() == eventsBefore) {
            Count& c = counts[st];
            ++c.frames;
            const std::size_t n = puppet::testing::countedAllocations();
            c.allocations += n;
            c.allocating += n > 0;
        }
    };
    Kiosk kiosk(std::move(o));
    self = &kiosk;
    ASSERT_EQ(kiosk.run(), 0);
    for (const auto& [st, c] : counts) {
        std::printf("%s: %zu warm frames, %zu allocated (%zu allocations)\n", name(st), c.frames,
                    c.allocating, c.allocations);
    }
    ASSERT_GT(counts[State::Attract].frames, 20u);
    ASSERT_GT(counts[State::Show].frames, 20u);
    EXPECT_EQ(counts[State::Attract].allocating, 0u);
    EXPECT_EQ(counts[State::Show].allocating, 0u);
    // The helper's check screen (a long press on play) and the staff screen.
    ASSERT_GT(counts[State::Check].frames, 20u);
    ASSERT_GT(counts[State::Staff].frames, 20u);
    EXPECT_EQ(counts[State::Check].allocating, 0u);
    EXPECT_EQ(counts[State::Staff].allocating, 0u);
}

}  // namespace
}  // namespace puppet::firmware
