// The shipped `puppet render` run headless as a test: PNG, GIF and MP4 output of the demo
// character, and each bad input refused with the documented exit code.

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <puppet/display/HeadlessDisplay.hpp>
#include <puppet/export/Movie.hpp>
#include <puppet/export/VideoWriter.hpp>
#include <puppet/motion/ClipFile.hpp>
#include <puppet/render/Renderer.hpp>
#include <puppet/retarget/Retarget.hpp>
#include <puppet/rig/RigFile.hpp>
#include <puppet/scene/Character.hpp>
#include <puppet/scene/Stage.hpp>
#include <puppet/testing/ScratchDir.hpp>

#include "DemoCharacter.hpp"

namespace puppet::testing {
namespace {

namespace fs = std::filesystem;

class RenderCli : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        // One folder per process: CTest runs each test in its own process, in parallel.
        dir_ = new ScratchDir("puppet-render-cli");
        auto demo = demoRig();
        ASSERT_TRUE(demo) << demo.error().message;
        ASSERT_TRUE(rig::save((*demo)->rig, *dir_ / "demo.rig"));
        ASSERT_TRUE(motion::saveClip(standingClip(true), *dir_ / "stand.clip"));
    }
    static void TearDownTestSuite() {
        delete dir_;
        dir_ = nullptr;
    }

    // Runs `puppet render ARGS` and returns its exit code; stderr into `err`.
    static int render(const std::string& args, std::string* err = nullptr) {
        const fs::path errFile = *dir_ / "stderr.txt";
        const std::string cmd =
            std::string(PUPPET_CLI) + " render " + args + " 2>" + errFile.string() + " >/dev/null";
        const int status = std::system(cmd.c_str());
        if (err != nullptr) {
            err->clear();
            if (std::FILE* f = std::fopen(errFile.c_str(), "rb")) {
                char buf[4096];
                std::size_t n = 0;
                while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) {
                    err->append(buf, n);
                }
                std::fclose(f);
            }
        }
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }
    static std::string rigAndClip() {
        return (*dir_ / "demo.rig").string() + " " + (*dir_ / "stand.clip").string();
    }
    static ScratchDir* dir_;
};
ScratchDir* RenderCli::dir_ = nullptr;

TEST_F(RenderCli, WritesNumberedPngFramesOfTheRequestedSize) {
    const fs::path pattern = *dir_ / "front-%04d.png";
    ASSERT_EQ(
        render(rigAndClip() + " --size 160x120 --frames 3:5 --camera yaw=0 -o " + pattern.string()),
        0);
    EXPECT_FALSE(fs::exists(*dir_ / "front-0002.png"));
    ASSERT_TRUE(fs::exists(*dir_ / "front-0003.png"));
    ASSERT_TRUE(fs::exists(*dir_ / "front-0004.png"));
    EXPECT_FALSE(fs::exists(*dir_ / "front-0005.png")) << "--frames is half-open";
    const cv::Mat front = cv::imread((*dir_ / "front-0003.png").string());
    EXPECT_EQ(front.cols, 160);
    EXPECT_EQ(front.rows, 120);
    ASSERT_EQ(render(rigAndClip() + " --size 160x120 --frames 3:4 --camera yaw=180 -o " +
                     (*dir_ / "back-%04d.png").string()),
              0);
    const cv::Mat back = cv::imread((*dir_ / "back-0003.png").string());
    EXPECT_GT(cv::norm(front, back, cv::NORM_L1) / static_cast<double>(front.total()), 2.0)
        << "front and back views differ";
}

TEST_F(RenderCli, RendersOneLoopOfTheClipByDefault) {
    // stand.clip: 2 frames 1/30 s apart, so one loop is [0, 1/30 s): 3 frames at 90 fps. A 4th
    // at 1/30 s would be the next loop's first pose, shown twice when the animation repeats.
    const fs::path pattern = *dir_ / "loop-%04d.png";
    ASSERT_EQ(render(rigAndClip() + " --size 64x48 --fps 90 -o " + pattern.string()), 0);
    EXPECT_TRUE(fs::exists(*dir_ / "loop-0000.png"));
    EXPECT_TRUE(fs::exists(*dir_ / "loop-0002.png"));
    EXPECT_FALSE(fs::exists(*dir_ / "loop-0003.png"));
}

TEST_F(RenderCli, WritesGifAndMp4) {
#ifndef PUPPET_HAVE_GIF
    GTEST_SKIP() << "this build has no GIF or MP4 export (no ffmpeg)";
#endif
    ASSERT_EQ(render(rigAndClip() + " --size 96x72 --frames 0:6 -o " + (*dir_ / "a.gif").string()),
              0);
    std::ifstream gif(*dir_ / "a.gif", std::ios::binary);
    char magic[6] = {};
    gif.read(magic, 6);
    EXPECT_EQ(std::string(magic, 6), "GIF89a");
#ifdef PUPPET_HAVE_MP4
    ASSERT_EQ(render(rigAndClip() + " --size 96x72 --frames 0:6 -o " + (*dir_ / "a.mp4").string()),
              0);
    std::ifstream mp4(*dir_ / "a.mp4", std::ios::binary);
    char box[8] = {};
    mp4.read(box, 8);
    EXPECT_EQ(std::string(box + 4, 4), "ftyp");
#endif
}

TEST_F(RenderCli, TransparentOutputKeepsOnlyTheCharacter) {
    ASSERT_EQ(render(rigAndClip() + " --size 96x72 --frames 0:2 --transparent -o " +
                     (*dir_ / "t-%d.png").string()),
              0);
    const cv::Mat img = cv::imread((*dir_ / "t-0.png").string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(img.channels(), 4);
    EXPECT_EQ(img.at<cv::Vec4b>(2, 2)[3], 0) << "no backdrop";
    double alpha = 0;
    for (int y = 0; y < img.rows; ++y) {
        for (int x = 0; x < img.cols; ++x) {
            alpha += img.at<cv::Vec4b>(y, x)[3] > 128 ? 1 : 0;
        }
    }
    EXPECT_GT(alpha, 300) << "the character is there";
}

TEST_F(RenderCli, RefusesBadInputWithTheRightExitCode) {
    std::string err;
    EXPECT_EQ(render(rigAndClip() + " --size 96 -o x.gif", &err), 2);
    EXPECT_NE(err.find("--size"), std::string::npos) << err;
    EXPECT_EQ(render(rigAndClip() + " -o out.avi", &err), 2);
    EXPECT_NE(err.find("unknown output type"), std::string::npos) << err;
    EXPECT_EQ(render(rigAndClip() + " --frames 5:2 -o x.gif", &err), 2);
    EXPECT_EQ(render(rigAndClip() + " --transparent -o x.mp4", &err), 2);
    EXPECT_EQ(render(rigAndClip() + " --mode story --characters 2 -o x.gif", &err), 2);
    EXPECT_EQ(render(rigAndClip() + " --camera zoom=3 -o x.gif", &err), 2);
    EXPECT_NE(err.find("unknown key"), std::string::npos) << err;
    EXPECT_EQ(render((*dir_ / "missing.rig").string() + " " + (*dir_ / "stand.clip").string() +
                         " -o " + (*dir_ / "x.gif").string(),
                     &err),
              1);
    EXPECT_NE(err.find("missing.rig"), std::string::npos) << err;
    const int odd = render(
        rigAndClip() + " --size 95x72 --frames 0:2 -o " + (*dir_ / "odd.mp4").string(), &err);
#ifdef PUPPET_HAVE_MP4
    EXPECT_EQ(odd, 2);
    EXPECT_NE(err.find("even"), std::string::npos) << err;
#else
    EXPECT_EQ(odd, 1) << "no MP4 in this build";
#endif
}

TEST_F(RenderCli, AMovieOfMoreThanAnHourIsAUsageError) {
    // A mistyped range rendered until the disk was full (2875 PNGs in 15 s and on).
    std::string err;
    EXPECT_EQ(
        render(rigAndClip() + " --frames 0:9223372036854775807 -o " + (*dir_ / "long.gif").string(),
               &err),
        2);
    EXPECT_NE(err.find("at most an hour"), std::string::npos) << err;
    EXPECT_EQ(render(rigAndClip() + " --frames 0:108001 -o " + (*dir_ / "long.gif").string(), &err),
              2)
        << "30 fps";
    EXPECT_FALSE(fs::exists(*dir_ / "long.gif"));
}

// Stopped by its progress callback (what `puppet render` does on SIGINT or SIGTERM): Cancelled,
// and once the writer is gone nothing is left, neither the movie nor its temporary file.
TEST_F(RenderCli, AStoppedMovieLeavesNothingBehind) {
    auto demo = demoRig();
    ASSERT_TRUE(demo) << demo.error().message;
    display::HeadlessConfig config;
    config.size = {64, 64};
    config.samples = 0;
    auto display = display::HeadlessDisplay::open(config);
    if (!display) {
        GTEST_SKIP() << "no headless OpenGL ES: " << display.error().message;
    }
    ASSERT_TRUE((*display)->makeCurrent());
    auto renderer = render::Renderer::create();
    ASSERT_TRUE(renderer) << renderer.error().message;
    const motion::Clip clip = standingClip();
    const auto binding = retarget::bindClip(clip);
    ASSERT_TRUE(binding) << binding.error().message;
    scene::Stage stage{scene::StageOptions{}};
    scene::Character character(*(*demo)->model, scene::CharacterOptions{});
    character.play(clip, *binding);
    stage.add(character);
    const ScratchDir out("puppet-movie-stop");
#ifdef PUPPET_HAVE_MP4
    const fs::path target = out / "stopped.mp4";  // written as it goes, into a temporary file
#else
    const fs::path target = out / "stopped.gif";
#endif
    {
        video::VideoOptions vo;
        vo.frameCount = 100;
        auto writer = video::openVideo(target, 64, 64, vo);
        ASSERT_TRUE(writer) << writer.error().message;
        video::MovieOptions movie;
        movie.frames = {0, 100};
        int calls = 0;
        const auto st = video::renderMovie(stage, **display, **renderer, **writer, movie,
                                           [&calls](std::int64_t done, std::int64_t) {
                                               ++calls;
                                               return done < 3;
                                           });
        ASSERT_FALSE(st);
        EXPECT_EQ(st.error().code, Errc::Cancelled) << st.error().message;
        EXPECT_EQ(calls, 3) << "it stops after the frame whose callback said so";
    }
    renderer->reset();  // with its context current
    EXPECT_TRUE(fs::is_empty(out.path())) << fs::directory_iterator(out.path())->path();
}

#ifdef PUPPET_HAVE_MP4
// Ctrl-C while an MP4 is being rendered: exit 128 + SIGINT, and neither the movie nor its
// temporary file is left. The signal is sent once frames are being written (the temporary file
// has grown), when the stop handler is in place.
TEST_F(RenderCli, SigintStopsTheMovieAndLeavesNoFile) {
    const ScratchDir out("puppet-render-sigint");
    const fs::path err = *dir_ / "sigint-stderr.txt";
    const std::string folder = out.path().string();
    // Start the render; wait until the temporary MP4 has grown; Ctrl-C; its exit status.
    const std::string script =
        "\"" + std::string(PUPPET_CLI) + "\" render " + rigAndClip() +
        " --size 64x64 --samples 0 --frames 0:100000 -o " + folder + "/stopped.mp4 2>" +
        err.string() + " & pid=$!; " + "for i in $(seq 1200); do f=$(ls -A " + folder +
        " | head -n 1); " + "if [ -n \"$f\" ] && [ -s \"" + folder +
        "/$f\" ]; then break; fi; sleep 0.05; done; " + "kill -INT $pid; wait $pid";
    const int status = std::system(("bash -c '" + script + "'").c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 128 + SIGINT);
    std::ifstream in(err);
    std::stringstream said;
    said << in.rdbuf();
    EXPECT_NE(said.str().find("on a signal"), std::string::npos)
        << "stopped by its handler, not killed: " << said.str();
    EXPECT_TRUE(fs::is_empty(out.path())) << fs::directory_iterator(out.path())->path();
}
#endif

}  // namespace
}  // namespace puppet::testing
