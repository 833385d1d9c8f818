// `puppet rig` and `puppet rig-show` run as shipped (integration): a synthetic annotation folder
// in, a rig file, its JSON summary and the PNGs out; bad input gives an exit code and a reason.

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Document.hpp>
#include <puppet/base/BinaryIO.hpp>
#include <puppet/testing/ScratchDir.hpp>

#include "SyntheticFigure.hpp"

namespace puppet::rig {
namespace {

namespace fs = std::filesystem;

int run(const std::string& args, std::string* out = nullptr) {
    const puppet::testing::ScratchDir scratch("puppet-rig-cli-out");
    const fs::path log = scratch / "out.txt";
    const std::string cmd = std::string(PUPPET_CLI) + " " + args + " >" + log.string() + " 2>&1";
    const int status = std::system(cmd.c_str());
    if (out) {
        std::ifstream in(log);
        std::stringstream ss;
        ss << in.rdbuf();
        *out = ss.str();
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

class RigCli : public ::testing::Test {
protected:
    void SetUp() override { ASSERT_TRUE(annotation::save(testing::figure(), dir / "ann")); }
    const puppet::testing::ScratchDir scratch_{"puppet-rig-cli"};
    const fs::path dir = scratch_.path();
};

TEST_F(RigCli, RigWritesTheFileAndPrintsItsSummary) {
    std::string out;
    ASSERT_EQ(
        run("rig " + (dir / "ann").string() + " -o " + (dir / "a.rig").string() + " --json", &out),
        0)
        << out;
    const auto line = out.substr(out.find('{'));
    const auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j["views"], 2);
    EXPECT_EQ(j["meshes"], nlohmann::json::array({2, 2}));
    EXPECT_GT(j["vertices"].get<int>(), 200);
    EXPECT_GT(j["triangles"].get<int>(), j["vertices"].get<int>());
    EXPECT_GE(j["min_angle_deg"].get<double>(), 20.0);
    EXPECT_EQ(j["parts"], 8);
    EXPECT_GT(j["build_ms"].get<double>(), 0.0);
    EXPECT_GT(fs::file_size(dir / "a.rig"), 1000u);

    ASSERT_EQ(run("rig-show " + (dir / "a.rig").string() + " -o " + (dir / "show").string(), &out),
              0)
        << out;
    for (const char* f : {"left_variant0_none-right_mesh.png", "right_variant1_none-left_front.png",
                          "left_variant0_none-right_mask.png", "right_variant0_none-right_back.png",
                          "left_part10.png", "background.png"}) {
        EXPECT_TRUE(fs::exists(dir / "show" / f)) << f;
    }
}

TEST_F(RigCli, AnnotateRefusingAPhotoSaysTheFolderStillHoldsTheEarlierResult) {
    // A blank page annotated into the folder of an earlier drawing: nothing is written, the
    // earlier annotation stays, and the message says it is not this photo's.
    const fs::path doc = dir / "ann" / std::string(annotation::kDocumentFile);
    const auto earlier = bin::readFile(doc, 1 << 20);
    ASSERT_TRUE(earlier && !earlier->empty());
    const fs::path blank = dir / "blank.png";
    ASSERT_TRUE(cv::imwrite(blank.string(), cv::Mat3b(480, 640, cv::Vec3b(255, 255, 255))));
    std::string out;
    EXPECT_EQ(run("annotate " + blank.string() + " -o " + (dir / "ann").string(), &out), 3) << out;
    EXPECT_NE(out.find("no figure"), std::string::npos) << out;
    EXPECT_NE(out.find("still holds an earlier annotation, not this photo's"), std::string::npos)
        << out;
    const auto now = bin::readFile(doc, 1 << 20);
    ASSERT_TRUE(now);
    EXPECT_EQ(*now, *earlier);
    // Into a new folder, a refusal says only why.
    EXPECT_EQ(run("annotate " + blank.string() + " -o " + (dir / "new").string(), &out), 3);
    EXPECT_EQ(out.find("earlier"), std::string::npos) << out;
}

TEST_F(RigCli, ARigNeverOverwritesADrawingOrItsAnnotation) {
    // `-o` naming the photo or the annotation once replaced it with rig bytes, exit 0.
    {
        std::ofstream photo(dir / "photo.png", std::ios::binary);
        photo << "the child's photo";
    }
    std::string out;
    EXPECT_EQ(run("rig " + (dir / "ann").string() + " -o " + (dir / "photo.png").string(), &out),
              2);
    EXPECT_NE(out.find("must end in .rig"), std::string::npos) << out;
    std::ifstream photo(dir / "photo.png", std::ios::binary);
    std::stringstream kept;
    kept << photo.rdbuf();
    EXPECT_EQ(kept.str(), "the child's photo");
    EXPECT_EQ(
        run("rig " + (dir / "ann").string() + " -o " + (dir / "ann" / "annotations.json").string(),
            &out),
        2);
    EXPECT_TRUE(annotation::load(dir / "ann")) << "the annotation is intact";
}

TEST_F(RigCli, BadInputFailsWithAReason) {
    std::string out;
    EXPECT_EQ(run("rig " + (dir / "missing").string() + " -o " + (dir / "x.rig").string(), &out),
              1);
    EXPECT_NE(out.find("puppet rig"), std::string::npos);
    EXPECT_EQ(run("rig", &out), 2);
    {
        std::ofstream bad(dir / "bad.rig", std::ios::binary);
        bad << "PUPRIG not really a rig";
    }
    EXPECT_EQ(run("rig-show " + (dir / "bad.rig").string() + " -o " + (dir / "s").string(), &out),
              1);
    EXPECT_NE(out.find("bad.rig"), std::string::npos) << out;
    // An output folder that does not exist is said before the build (half a minute for a large
    // drawing), as a usage error.
    EXPECT_EQ(
        run("rig " + (dir / "ann").string() + " -o " + (dir / "nowhere" / "x.rig").string(), &out),
        2);
    EXPECT_NE(out.find("there is no folder"), std::string::npos) << out;
}

// The folder annotate writes holds the document and the two pictures beside it, all from the
// same photo; an unreadable photo prints the documented JSON ({figure, reason, ms}).
TEST_F(RigCli, AnnotateWritesItsPicturesWithTheDocumentAndSaysWhyAPhotoIsUnreadable) {
    cv::Mat3b page(900, 700, cv::Vec3b(245, 245, 245));
    cv::circle(page, {350, 200}, 80, {40, 40, 40}, cv::FILLED);
    cv::rectangle(page, cv::Rect(300, 280, 100, 260), {40, 40, 40}, cv::FILLED);
    cv::line(page, {310, 300}, {150, 450}, {40, 40, 40}, 24);
    cv::line(page, {390, 300}, {550, 450}, {40, 40, 40}, 24);
    cv::line(page, {320, 530}, {260, 820}, {40, 40, 40}, 28);
    cv::line(page, {380, 530}, {440, 820}, {40, 40, 40}, 28);
    const fs::path photo = dir / "figure.png";
    ASSERT_TRUE(cv::imwrite(photo.string(), page));
    std::string out;
    ASSERT_EQ(run("annotate " + photo.string() + " -o " + (dir / "a").string(), &out), 0) << out;
    for (const char* f : {"annotations.json", "mask.png", "overlay.png"}) {
        EXPECT_TRUE(fs::exists(dir / "a" / f)) << f;
    }
    for (const auto& e : fs::directory_iterator(dir / "a")) {
        EXPECT_NE(e.path().filename().string().front(), '.') << "a temporary file left behind";
    }
    {
        std::ofstream bad(dir / "broken.png", std::ios::binary);
        bad << "\x89PNG\r\n\x1a\n not the rest of a PNG";
    }
    ASSERT_EQ(
        run("annotate " + (dir / "broken.png").string() + " -o " + (dir / "b").string() + " --json",
            &out),
        1);
    const auto brace = out.find("{\"figure\"");
    ASSERT_NE(brace, std::string::npos) << out;
    const auto j = nlohmann::json::parse(out.substr(brace, out.find('\n', brace) - brace));
    EXPECT_EQ(j["figure"], false);
    EXPECT_TRUE(j["reason"].is_string());
    EXPECT_TRUE(j["ms"].is_number());
    EXPECT_FALSE(fs::exists(dir / "b" / "annotations.json"));
}

}  // namespace
}  // namespace puppet::rig
