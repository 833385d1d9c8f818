// The KMS display's logic on fakes: connector and mode choice, CRTC choice and the page-flip
// loop (modeset, flips on events, buffer release after the flip, framebuffer cache, atomic to
// legacy fallback). The real device cannot run here (no /dev/dri).

#include <gtest/gtest.h>

#include <puppet/display/kms/KmsLogic.hpp>
#include <puppet/display/kms/Presenter.hpp>

#include "FakeKmsDevice.hpp"

namespace puppet::display::kms {
namespace {

using namespace std::chrono_literals;

std::vector<ConnectorInfo> board() {
    ConnectorInfo hdmi{31,
                       "HDMI-A-1",
                       true,
                       {{1920, 1080, 60.0, true, false},
                        {1920, 1080, 50.0, false, false},
                        {1920, 1080, 59.94, false, false},
                        {1280, 720, 60.0, false, false},
                        {1920, 1080, 60.0, false, true}},
                       0b011,
                       -1};
    ConnectorInfo hdmi2{32, "HDMI-A-2", false, {}, 0b011, -1};
    ConnectorInfo dsi{40, "DSI-1", true, {{800, 480, 60.0, true, false}}, 0b100, 2};
    return {hdmi, hdmi2, dsi};
}

TEST(KmsMode, ParsesPreferredSizesAndRates) {
    EXPECT_TRUE(parseMode("preferred")->preferred);
    EXPECT_TRUE(parseMode("")->preferred);
    const auto m = parseMode("1280x720@59.94");
    ASSERT_TRUE(m);
    EXPECT_FALSE(m->preferred);
    EXPECT_EQ(m->width, 1280);
    EXPECT_EQ(m->height, 720);
    EXPECT_DOUBLE_EQ(m->refreshHz, 59.94);
    EXPECT_EQ(parseMode("800x480")->refreshHz, 0.0);
    for (const char* bad :
         {"1920", "1920x", "x1080", "1920x1080@", "1920x1080@0", "axb", "0x10", "1920x1080p"}) {
        EXPECT_FALSE(parseMode(bad)) << bad;
    }
}

TEST(KmsMode, AutoPrefersTheConnectedInternalPanel) {
    const auto c = chooseOutput(board(), "auto", "preferred");
    ASSERT_TRUE(c);
    EXPECT_EQ(board()[c->connector].name, "DSI-1");
    EXPECT_EQ(c->mode, 0u);
}

TEST(KmsMode, NamedConnectorAndSizePicksTheBestRate) {
    const auto any = chooseOutput(board(), "HDMI-A-1", "1920x1080");
    ASSERT_TRUE(any);
    EXPECT_EQ(any->mode, 0u) << "highest progressive rate: 60 Hz (not the interlaced one)";
    const auto ntsc = chooseOutput(board(), "HDMI-A-1", "1920x1080@59.94");
    ASSERT_TRUE(ntsc);
    EXPECT_EQ(ntsc->mode, 2u);
    const auto pref = chooseOutput(board(), "HDMI-A-1", "preferred");
    EXPECT_EQ(pref->mode, 0u);
}

TEST(KmsMode, ErrorsSayWhatTheBoardHas) {
    auto missing = chooseOutput(board(), "HDMI-A-3", "preferred");
    ASSERT_FALSE(missing);
    EXPECT_NE(missing.error().message.find("HDMI-A-2 (disconnected)"), std::string::npos)
        << missing.error().message;
    auto unplugged = chooseOutput(board(), "HDMI-A-2", "preferred");
    ASSERT_FALSE(unplugged);
    EXPECT_NE(unplugged.error().message.find("nothing connected"), std::string::npos);
    auto noMode = chooseOutput(board(), "DSI-1", "1024x600");
    ASSERT_FALSE(noMode);
    EXPECT_NE(noMode.error().message.find("800x480@60.00 (preferred)"), std::string::npos)
        << noMode.error().message;
    auto none = chooseOutput({board()[1]}, "auto", "preferred");
    ASSERT_FALSE(none);
    EXPECT_NE(none.error().message.find("no connected display"), std::string::npos);
}

TEST(KmsCrtc, KeepsTheCurrentCrtcElseTheFirstFreeAllowedOne) {
    const auto b = board();
    EXPECT_EQ(*chooseCrtc(b[2], 3), 2) << "the DSI panel keeps the CRTC the console used";
    EXPECT_EQ(*chooseCrtc(b[0], 3), 0);
    EXPECT_EQ(*chooseCrtc(b[0], 3, 0b001), 1) << "CRTC 0 busy";
    EXPECT_FALSE(chooseCrtc(b[0], 3, 0b011));
    EXPECT_FALSE(chooseCrtc(b[2], 2)) << "only CRTC 2 may drive it, and there are 2 CRTCs";
}

TEST(KmsPresenter, FirstFrameSetsTheModeThenFramesFlip) {
    FakeKmsDevice dev(3);
    Presenter p(dev);
    EXPECT_TRUE(p.atomic());
    ASSERT_TRUE(p.present());
    EXPECT_TRUE(p.modeSet());
    EXPECT_EQ(dev.modesets, 1);
    EXPECT_EQ(dev.flipsQueued, 0);
    EXPECT_FALSE(p.flipPending());
    for (int i = 0; i < 10; ++i) {
        ASSERT_TRUE(p.present());
    }
    EXPECT_EQ(dev.modesets, 1);
    EXPECT_EQ(dev.flipsQueued, 10);
    EXPECT_EQ(dev.legacyCalls, 0);
    EXPECT_TRUE(dev.violations.empty()) << dev.violations.front();
}

TEST(KmsPresenter, ReleasesTheOldBufferOnlyAfterTheFlipCompletes) {
    FakeKmsDevice dev(3);
    dev.autoVsync = false;
    Presenter p(dev);
    ASSERT_TRUE(p.present());  // modeset: buffer 1 on screen
    const BufferId first = p.onScreen();
    ASSERT_TRUE(p.present());  // flip to buffer 2 queued
    EXPECT_TRUE(p.flipPending());
    EXPECT_EQ(p.onScreen(), first) << "still scanning out the first buffer";
    EXPECT_EQ(dev.releases, 0);
    ASSERT_TRUE(p.dispatch());  // no event yet: nothing happens
    EXPECT_EQ(dev.releases, 0);
    dev.vsync();
    ASSERT_TRUE(p.dispatch());
    EXPECT_FALSE(p.flipPending());
    EXPECT_NE(p.onScreen(), first);
    EXPECT_EQ(dev.releases, 1) << "the first buffer went back to the surface";
    EXPECT_EQ(p.flips(), 1u);
    EXPECT_TRUE(dev.violations.empty()) << dev.violations.front();
}

TEST(KmsPresenter, WaitsForTheFlipBeforeQueuingAnother) {
    FakeKmsDevice dev(3);
    dev.autoVsync = false;
    Presenter p(dev);
    ASSERT_TRUE(p.present());
    ASSERT_TRUE(p.present());
    const auto st = p.present(20ms);  // the display never reaches vblank
    ASSERT_FALSE(st);
    EXPECT_NE(st.error().message.find("did not complete"), std::string::npos);
    dev.vsync();
    ASSERT_TRUE(p.present(20ms)) << "waits for the event, then flips";
    EXPECT_EQ(dev.flipsQueued, 2);
    EXPECT_TRUE(dev.violations.empty()) << dev.violations.front();
}

TEST(KmsPresenter, AFlipEventThatNeverComesCostsTwoFramesNotEveryFrame) {
    FakeKmsDevice dev(3);
    Presenter p(dev);
    ASSERT_TRUE(p.present(20ms));  // modeset
    ASSERT_TRUE(p.present(20ms));  // a flip, and its event
    dev.loseFlipEvents = true;
    ASSERT_TRUE(p.present(20ms));  // this flip's event is lost
    dev.loseFlipEvents = false;
    EXPECT_FALSE(p.present(20ms)) << "the first wait out: perhaps only late";
    const int modesets = dev.modesets;
    ASSERT_TRUE(p.present(20ms)) << "the second: taken as lost, the mode set again";
    EXPECT_EQ(dev.modesets, modesets + 1);
    EXPECT_FALSE(p.flipPending());
    const std::uint64_t flips = p.flips();
    for (int i = 0; i < 10; ++i) {
        ASSERT_TRUE(p.present(20ms)) << "a wait that timed out would fail: flips work again";
    }
    EXPECT_EQ(p.flips(), flips + 9) << "each completed with its event";
    EXPECT_EQ(dev.modesets, modesets + 1);
    EXPECT_TRUE(dev.violations.empty()) << dev.violations.front();
}

TEST(KmsPresenter, AFlipLostWhileWaitingForAFreeBufferIsRecoveredToo) {
    // The display waits for a flip before drawing when no buffer is free: that wait must count
    // too, else a lost event failed every frame there (present() was never reached).
    FakeKmsDevice dev(3);
    Presenter p(dev);
    ASSERT_TRUE(p.present(20ms));
    dev.loseFlipEvents = true;
    ASSERT_TRUE(p.present(20ms));  // this flip's event is lost
    dev.loseFlipEvents = false;
    EXPECT_FALSE(p.awaitFlip(20ms)) << "the first wait out: perhaps only late";
    ASSERT_TRUE(p.awaitFlip(20ms)) << "the second: taken as lost";
    EXPECT_FALSE(p.flipPending());
    const int modesets = dev.modesets;
    ASSERT_TRUE(p.present(20ms));
    EXPECT_EQ(dev.modesets, modesets + 1) << "the mode set again";
    ASSERT_TRUE(p.present(20ms)) << "and flips again";
    EXPECT_TRUE(dev.violations.empty()) << dev.violations.front();
}

TEST(KmsPresenter, ABusyModesetWhileRecoveringIsTriedAgainAndKeepsAtomic) {
    // The flip taken as lost was only late (a panel in power saving): the driver refuses the
    // modeset with EBUSY. That is no reason to give up atomic commits for good.
    FakeKmsDevice dev(3);
    Presenter p(dev);
    ASSERT_TRUE(p.present(20ms));
    dev.loseFlipEvents = true;
    ASSERT_TRUE(p.present(20ms));
    dev.loseFlipEvents = false;
    EXPECT_FALSE(p.present(20ms));
    dev.busyModesets = 1;
    EXPECT_FALSE(p.present(20ms)) << "the modeset of the recovery is refused";
    EXPECT_TRUE(p.atomic()) << "still atomic";
    const int modesets = dev.modesets;
    ASSERT_TRUE(p.present(20ms)) << "the next frame sets the mode";
    EXPECT_EQ(dev.modesets, modesets + 1);
    ASSERT_TRUE(p.present(20ms)) << "and flips again";
    EXPECT_EQ(dev.legacyCalls, 0);
    EXPECT_TRUE(dev.violations.empty()) << dev.violations.front();
}

TEST(KmsPresenter, CachesOneFramebufferPerBufferObject) {
    FakeKmsDevice dev(3);
    Presenter p(dev);
    for (int i = 0; i < 60; ++i) {
        ASSERT_TRUE(p.present());
    }
    EXPECT_EQ(dev.framebuffersAdded, 3) << "one drmModeAddFB2 per gbm_bo, ever";
    EXPECT_TRUE(dev.violations.empty()) << dev.violations.front();
}

TEST(KmsPresenter, FallsBackToLegacyWhenAtomicIsRefused) {
    FakeKmsDevice dev(3);
    dev.failAtomic = true;
    Presenter p(dev);
    ASSERT_TRUE(p.present());
    EXPECT_FALSE(p.atomic());
    EXPECT_EQ(dev.atomicCalls, 1);
    for (int i = 0; i < 5; ++i) {
        ASSERT_TRUE(p.present());
    }
    EXPECT_EQ(dev.atomicCalls, 1) << "atomic is not tried again";
    EXPECT_EQ(dev.legacyCalls, 6);
    FakeKmsDevice legacyOnly(3, false);
    Presenter q(legacyOnly);
    EXPECT_FALSE(q.atomic());
    ASSERT_TRUE(q.present());
    EXPECT_EQ(legacyOnly.atomicCalls, 0);
}

TEST(KmsPresenter, ReturnsEveryBufferWhenDestroyed) {
    FakeKmsDevice dev(2);
    {
        Presenter p(dev);
        ASSERT_TRUE(p.present());
        ASSERT_TRUE(p.present());
        ASSERT_TRUE(p.present());
    }
    EXPECT_TRUE(dev.hasFreeBuffers());
    auto a = dev.lockFrontBuffer();
    auto b = dev.lockFrontBuffer();
    EXPECT_TRUE(a && b) << "both buffers are free again";
}

TEST(KmsPresenter, ReportsALockFailure) {
    FakeKmsDevice dev(1);
    Presenter p(dev);
    ASSERT_TRUE(p.present());
    const auto st = p.present();  // the only buffer is on screen
    ASSERT_FALSE(st);
    EXPECT_NE(st.error().message.find("no free buffer"), std::string::npos);
}

}  // namespace
}  // namespace puppet::display::kms
