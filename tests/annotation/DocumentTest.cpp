#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <puppet/annotation/Document.hpp>
#include <puppet/base/BinaryIO.hpp>
#include <puppet/testing/ScratchDir.hpp>

#include "Fixtures.hpp"

namespace puppet::annotation {
namespace {

using nlohmann::json;
using testing::makeFigure;

bool same(const cv::Mat& a, const cv::Mat& b) {
    return a.size() == b.size() && a.type() == b.type() &&
           (a.empty() || cv::norm(a, b, cv::NORM_INF) == 0);
}

using puppet::testing::ScratchDir;

TEST(Document, FixtureIsValid) {
    const auto ok = validate(makeFigure());
    EXPECT_TRUE(ok) << ok.error().message;
}

TEST(Document, SaveLoadRoundTripKeepsEverything) {
    const Annotation a = makeFigure();
    const ScratchDir scratch("puppet-annotation-roundtrip");
    const auto dir = scratch / "doc";  // not there yet
    ASSERT_TRUE(save(a, dir));
    for (const char* f : {"annotations.json", "texture.png", "mask.png", "segment_1.png",
                          "segment_2.png", "part_11.png", "part_12.png", "part_13.png"}) {
        EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
    }
    EXPECT_FALSE(std::filesystem::exists(dir / "part_10.png")) << "a group has no mask file";
    const auto b = load(dir);
    ASSERT_TRUE(b) << b.error().message;
    EXPECT_TRUE(same(a.image, b->image));
    EXPECT_TRUE(same(a.mask, b->mask));
    for (std::size_t j = 0; j < a.joints.size(); ++j) {
        EXPECT_EQ(a.joints[j], b->joints[j]) << kJointNames[j];
    }
    ASSERT_EQ(a.segments.size(), b->segments.size());
    for (std::size_t i = 0; i < a.segments.size(); ++i) {
        EXPECT_EQ(a.segments[i].id, b->segments[i].id);
        EXPECT_EQ(a.segments[i].parent, b->segments[i].parent);
        EXPECT_EQ(a.segments[i].dir, b->segments[i].dir);
        EXPECT_EQ(a.segments[i].label, b->segments[i].label);
        EXPECT_EQ(a.segments[i].mirrorAxisX, b->segments[i].mirrorAxisX);
        EXPECT_TRUE(same(a.segments[i].mask, b->segments[i].mask));
    }
    ASSERT_EQ(a.parts.size(), b->parts.size());
    for (std::size_t i = 0; i < a.parts.size(); ++i) {
        const auto &p = a.parts[i], &q = b->parts[i];
        EXPECT_EQ(p.id, q.id);
        EXPECT_EQ(p.parent, q.parent);
        EXPECT_EQ(p.parentKind, q.parentKind);
        EXPECT_EQ(p.label, q.label);
        EXPECT_TRUE(same(p.mask, q.mask));
        EXPECT_EQ(p.translate, q.translate);
        EXPECT_EQ(p.dir, q.dir);
        EXPECT_EQ(p.enclosed, q.enclosed);
        EXPECT_EQ(p.hideOnBack, q.hideOnBack);
        EXPECT_EQ(p.transformLeft, q.transformLeft);
        EXPECT_EQ(p.transformRight, q.transformRight);
    }
    EXPECT_EQ(b->leftFoot.present, true);
    EXPECT_EQ(b->leftFoot.dir, Dir::Left);
    EXPECT_EQ(b->rightFoot.present, false);
    EXPECT_EQ(b->source.image, "photo.jpg");
    EXPECT_EQ(b->source.imageSize, cv::Size(1000, 1500));
    EXPECT_EQ(cv::norm(cv::Mat(b->source.drawingToImage), cv::Mat(a.source.drawingToImage)), 0.0);
}

TEST(Document, SavedJsonFollowsTheSchema) {
    const json doc = json::parse(toJson(makeFigure()));
    EXPECT_EQ(doc["format"], "puppet-annotation");
    EXPECT_EQ(doc["version"], kFormatVersion);
    EXPECT_EQ(doc["size"], json({200, 300}));
    ASSERT_EQ(doc["joints"].size(), 16u);
    EXPECT_EQ(doc["joints"][6]["name"], "right_hand");
    EXPECT_EQ(doc["joints"][6]["x"], 22.0);
    EXPECT_EQ(doc["parts"][0]["mask"], nullptr);
    EXPECT_EQ(doc["parts"][0]["transform_left"],
              json({1.0, 0.0, -8.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}))
        << "row-major, translation in the last column";
    EXPECT_EQ(doc["parts"][3]["translate"], "discrete");
    EXPECT_EQ(doc["feet"]["left"]["dir"], "left");
    EXPECT_EQ(doc["source"]["drawing_to_image"][2], 300.0);
}

TEST(Document, SaveRefusesAnInvalidDocument) {
    Annotation a = makeFigure();
    a.segments[0].id = 2;
    const ScratchDir scratch("puppet-annotation-refuse");
    const auto dir = scratch / "doc";  // not there yet
    const auto ok = save(a, dir);
    ASSERT_FALSE(ok);
    EXPECT_NE(ok.error().message.find("already used"), std::string::npos);
    EXPECT_FALSE(std::filesystem::exists(dir / "annotations.json"));
}

TEST(Document, AFailedSaveLeavesTheFolderAsItWas) {
    // The first save is the child's drawing; the second, of another drawing, cannot write its
    // last part (a folder stands where part_13.png goes): no file of the first may change and
    // no temporary file may stay behind.
    const Annotation a = makeFigure();
    const ScratchDir scratch("puppet-annotation-failedsave");
    const auto dir = scratch / "doc";  // not there yet
    ASSERT_TRUE(save(a, dir));
    std::filesystem::remove(dir / "part_13.png");
    std::filesystem::create_directory(dir / "part_13.png");
    // Every file's bytes by name.
    const auto snapshot = [&dir] {
        // (bin::readFile: GCC 12 at -O3 warns of a null dereference in istreambuf_iterator.)
        std::map<std::string, std::vector<std::uint8_t>> files;
        for (const auto& e : std::filesystem::directory_iterator(dir)) {
            if (e.is_regular_file()) {
                auto bytes = bin::readFile(e.path(), std::uint64_t{1} << 26);
                EXPECT_TRUE(bytes) << e.path();
                files[e.path().filename().string()] =
                    bytes ? std::move(*bytes) : std::vector<std::uint8_t>{};
            }
        }
        return files;
    };
    const auto before = snapshot();
    Annotation b = makeFigure();
    b.image.setTo(cv::Scalar(10, 200, 30, 255));
    b.joints[6].x += 3;
    const auto ok = save(b, dir);
    ASSERT_FALSE(ok);
    EXPECT_NE(ok.error().message.find("part_13.png"), std::string::npos) << ok.error().message;
    auto after = snapshot();
    EXPECT_EQ(after.size(), before.size()) << "no temporary file is left";
    for (const auto& [name, bytes] : before) {
        ASSERT_TRUE(after.count(name)) << name;
        EXPECT_TRUE(after[name] == bytes) << name << " changed";
    }
}

TEST(Document, ManyMasksNamingOneBigFileAreRefusedBeforeTheyFillMemory) {
    // A few KB on disk: 40 segments all naming one blank 4096 x 4096 PNG. Each was decoded in
    // full before any check (5.5 GB for 320 masks); the document's pixels now have a budget.
    const ScratchDir scratch("puppet-doc-amplified");
    const auto& dir = scratch.path();
    const cv::Mat1b blank(4096, 4096, std::uint8_t{0});
    ASSERT_TRUE(cv::imwrite((dir / "z.png").string(), blank));
    ASSERT_TRUE(cv::imwrite((dir / "t.png").string(), blank));
    json doc = json::parse(toJson(makeFigure()));
    doc["size"] = {4096, 4096};
    doc["texture"] = "t.png";
    doc["mask"] = "z.png";
    doc["segments"] = json::array();
    for (int i = 0; i < 40; ++i) {
        doc["segments"].push_back({{"id", i}, {"parent", -1}, {"dir", "none"}, {"mask", "z.png"}});
    }
    doc["parts"] = json::array();
    std::ofstream(dir / "annotations.json") << doc.dump();
    const auto a = load(dir);
    ASSERT_FALSE(a);
    EXPECT_EQ(a.error().code, Errc::TooLarge) << a.error().message;
    EXPECT_NE(a.error().message.find("together are more than"), std::string::npos)
        << a.error().message;
}

TEST(Document, LoadOfAMissingFolderSaysSo) {
    const auto r = load("/nonexistent/puppet/dir");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, Errc::NotFound);
    EXPECT_NE(r.error().message.find("annotations.json"), std::string::npos);
}

// --- validate(): one broken invariant at a time ---------------------------------------------

struct Breakage {
    const char* name;
    std::function<void(Annotation&)> breakIt;
    const char* expected;  // part of the message
};

void PrintTo(const Breakage& b, std::ostream* os) {
    *os << b.name;
}

class ValidateRejects : public ::testing::TestWithParam<Breakage> {};

TEST_P(ValidateRejects, WithAnExactMessage) {
    Annotation a = makeFigure();
    GetParam().breakIt(a);
    const auto ok = validate(a);
    ASSERT_FALSE(ok) << GetParam().name;
    EXPECT_NE(ok.error().message.find(GetParam().expected), std::string::npos)
        << "message: " << ok.error().message;
}

Segment& head(Annotation& a) {
    return a.segments[0];
}
Segment& body(Annotation& a) {
    return a.segments[1];
}
Part& part(Annotation& a, int id) {
    for (auto& p : a.parts) {
        if (p.id == id) {
            return p;
        }
    }
    throw std::logic_error("no part");
}

const Breakage kBreakages[] = {
    {"EmptyImage", [](Annotation& a) { a.image.release(); }, "drawing image is empty"},
    {"MaskWrongSize", [](Annotation& a) { a.mask = cv::Mat1b::zeros(10, 10); },
     "figure mask: mask is 10x10, the drawing is 200x300"},
    {"MaskNotBinary", [](Annotation& a) { a.mask(50, 100) = 128; },
     "figure mask: mask is not binary: value 128 at (100, 50)"},
    {"MaskEmpty", [](Annotation& a) { a.mask.setTo(0); }, "no figure pixel"},
    {"MaskTwoPieces",
     [](Annotation& a) {
         cv::circle(a.mask, {190, 290}, 3, 255, cv::FILLED);
     },
     "2 separate pieces"},
    {"JointNotFinite",
     [](Annotation& a) { a.joints[3].x = std::numeric_limits<double>::quiet_NaN(); },
     "joint neck: position is not finite"},
    {"JointOutsideDrawing",
     [](Annotation& a) {
         a.joints[6] = {-30.0, 148.0};
     },
     "joint right_hand: (-30.000000, 148.000000) is outside the drawing"},
    {"JointFarOutsideDoesNotWrapIntoTheDrawing",
     [](Annotation& a) {
         a.joints[6].x += 4294967296.0;  // 2^32 px on: an int would wrap back to the same pixel
     },
     "joint right_hand: (4294967"},
    {"JointOutsideMask",
     [](Annotation& a) {
         a.joints[9] = {190.0, 20.0};
     },
     "joint left_hand: (190, 20) is"},
    {"SegmentDuplicateId", [](Annotation& a) { body(a).id = 1; },
     "segments[1] (id 1): id 1 is already used by segments[0]"},
    {"SegmentNegativeId", [](Annotation& a) { head(a).id = -4; }, "ids must be 0 to 32767"},
    {"SegmentMissingParent", [](Annotation& a) { body(a).parent = 7; },
     "segments[1] (id 2): parent segment 7 does not exist"},
    {"SegmentMissingGrandparent",  // met first on the walk up from segments[0]
     [](Annotation& a) {
         head(a).parent = 2;
         body(a).parent = 7;
     },
     "segments[1] (id 2): parent segment 7 does not exist"},
    {"SegmentCycle",
     [](Annotation& a) {
         head(a).parent = 2;
         body(a).parent = 1;
     },
     "cycle"},
    {"SegmentSelfParent", [](Annotation& a) { head(a).parent = 1; }, "cycle"},
    {"SegmentOutsideFigure", [](Annotation& a) { head(a).mask(5, 5) = 255; },
     "segments[0] (id 1): mask has 1 pixels outside the figure mask, first at (5, 5)"},
    {"SegmentsOverlap", [](Annotation& a) { body(a).mask(70, 100) = 255; },
     "segments[1] (id 2): overlaps another segment of the figure mask in 1 pixels, first at "
     "(100, 70)"},
    {"SegmentsLeaveAGap", [](Annotation& a) { body(a).mask(150, 100) = 0; },
     "leave 1 of its pixels uncovered, first at (100, 150)"},
    {"SegmentWrongSize", [](Annotation& a) { head(a).mask = cv::Mat1b::zeros(300, 200).t(); },
     "segments[0] (id 1): mask is 300x200"},
    {"SegmentNotBinary", [](Annotation& a) { head(a).mask(50, 100) = 3; }, "not binary"},
    {"SegmentEmpty",
     [](Annotation& a) {
         body(a).mask = a.mask.clone();
         head(a).mask.setTo(0);
     },
     "segments[0] (id 1): mask has no pixel"},
    {"SegmentMirrorAxisOutside", [](Annotation& a) { head(a).mirrorAxisX = 900.0; },
     "mirror_axis_x 900"},
    {"ChildSegmentOutsideParent",
     [](Annotation& a) {
         Segment c;
         c.id = 5;
         c.parent = 1;
         c.mask = body(a).mask.clone();
         a.segments.push_back(c);
     },
     "pixels outside segment 1"},
    {"ChildSegmentsDoNotCoverParent",
     [](Annotation& a) {
         Segment c;
         c.id = 5;
         c.parent = 1;
         c.mask = head(a).mask.clone();
         c.mask.rowRange(0, 40).setTo(0);
         a.segments.push_back(c);
     },
     "the segments of segment 1 leave"},
    {"SegmentIdTooLarge", [](Annotation& a) { a.segments[0].id = 40000; },
     "ids must be 0 to 32767"},
    {"PartDuplicateId", [](Annotation& a) { part(a, 13).id = 11; },
     "parts[3] (id 11): id 11 is already used by parts[1]"},
    {"PartMissingSegmentParent", [](Annotation& a) { part(a, 13).parent = 9; },
     "parts[3] (id 13): parent segment 9 does not exist"},
    {"PartMissingPartParent", [](Annotation& a) { part(a, 11).parent = 99; },
     "parts[1] (id 11): parent part 99 does not exist"},
    {"PartRootWithParent",
     [](Annotation& a) {
         part(a, 13).parentKind = ParentKind::Root;
         part(a, 13).parent = 1;
     },
     "parent_kind root needs parent -1"},
    {"PartCycle",
     [](Annotation& a) {
         part(a, 10).parentKind = ParentKind::Part;
         part(a, 10).parent = 11;
     },
     "the part hierarchy has a cycle"},
    {"PartOutsideFigure", [](Annotation& a) { part(a, 12).mask(0, 0) = 255; },
     "parts[2] (id 12): mask has 1 pixels outside the figure mask, first at (0, 0)"},
    {"PartNotBinary", [](Annotation& a) { part(a, 12).mask(42, 112) = 100; },
     "parts[2] (id 12): mask is not binary"},
    {"PartEmptyMask", [](Annotation& a) { part(a, 13).mask.setTo(0); }, "mask has no pixel"},
    {"GroupWithoutChildren",
     [](Annotation& a) {
         part(a, 11).parentKind = ParentKind::Segment;
         part(a, 11).parent = 1;
         part(a, 12).parentKind = ParentKind::Segment;
         part(a, 12).parent = 1;
     },
     "parts[0] (id 10): a mask-less part (a group) needs at least one child part"},
    {"TransformNotAffine", [](Annotation& a) { (*part(a, 10).transformLeft)[0][2] = 0.5; },
     "transform_left is not affine"},
    {"TransformSingular",
     [](Annotation& a) { part(a, 13).transformRight = glm::dmat3(0.0, 0, 0, 0, 0, 0, 0, 0, 1); },
     "transform_right is singular"},
    {"TransformShiftTooFar", [](Annotation& a) { (*part(a, 10).transformLeft)[2][0] = 1e200; },
     "transform_left moves the part more than"},
    {"TransformScaleTooLarge", [](Annotation& a) { (*part(a, 10).transformLeft)[0][0] = 1e6; },
     "transform_left scales the part more than 64 times"},
    {"TransformNotFinite", [](Annotation& a) { (*part(a, 10).transformLeft)[2][0] = INFINITY; },
     "transform_left is not finite"},
    {"SourceSingular", [](Annotation& a) { a.source.drawingToImage = cv::Matx33d::zeros(); },
     "drawing_to_image is singular"},
    {"TooManySegments",
     [](Annotation& a) { a.segments.resize(static_cast<std::size_t>(kMaxSegments) + 1); },
     "65 segments, more than 64"},
    {"LabelTooLong", [](Annotation& a) { part(a, 13).label = std::string(200, 'x'); },
     "label longer than 64"},
};

INSTANTIATE_TEST_SUITE_P(Document, ValidateRejects, ::testing::ValuesIn(kBreakages),
                         [](const auto& i) { return std::string(i.param.name); });

// --- parseDocument(): malformed JSON and files, one at a time -------------------------------

struct MemoryFiles {
    std::map<std::string, cv::Mat> files;
    ImageReader reader() const {
        return [this](const std::string& f) -> Result<cv::Mat> {
            const auto it = files.find(f);
            if (it == files.end()) {
                return fail(Errc::NotFound, "cannot read '" + f + "'");
            }
            return it->second;
        };
    }
};

MemoryFiles filesOf(const Annotation& a) {
    MemoryFiles m;
    m.files["texture.png"] = a.image;
    m.files["mask.png"] = a.mask;
    for (const auto& s : a.segments) {
        m.files["segment_" + std::to_string(s.id) + ".png"] = s.mask;
    }
    for (const auto& p : a.parts) {
        if (!p.mask.empty()) {
            m.files["part_" + std::to_string(p.id) + ".png"] = p.mask;
        }
    }
    return m;
}

struct JsonBreakage {
    const char* name;
    std::function<void(json&, MemoryFiles&)> breakIt;
    Errc code;
    const char* expected;
};
void PrintTo(const JsonBreakage& b, std::ostream* os) {
    *os << b.name;
}

class ParseRejects : public ::testing::TestWithParam<JsonBreakage> {};

TEST_P(ParseRejects, WithAnExactMessage) {
    const Annotation a = makeFigure();
    MemoryFiles files = filesOf(a);
    json doc = json::parse(toJson(a));
    GetParam().breakIt(doc, files);
    const auto r = parseDocument(doc.dump(), files.reader());
    ASSERT_FALSE(r) << GetParam().name;
    EXPECT_EQ(r.error().code, GetParam().code) << r.error().message;
    EXPECT_NE(r.error().message.find(GetParam().expected), std::string::npos)
        << "message: " << r.error().message;
}

const JsonBreakage kJsonBreakages[] = {
    {"NotAnObject", [](json& d, MemoryFiles&) { d = json::array(); }, Errc::ParseError,
     "must be a JSON object"},
    {"WrongFormat", [](json& d, MemoryFiles&) { d["format"] = "bvh"; }, Errc::ParseError,
     "format: 'bvh' is not 'puppet-annotation'"},
    {"NewerVersion", [](json& d, MemoryFiles&) { d["version"] = 2; }, Errc::Unsupported,
     "version 2 is newer"},
    {"VersionNotInteger", [](json& d, MemoryFiles&) { d["version"] = "1"; }, Errc::ParseError,
     "version: expected an integer, found string"},
    {"NoJoints", [](json& d, MemoryFiles&) { d.erase("joints"); }, Errc::ParseError,
     "joints: missing"},
    {"FifteenJoints", [](json& d, MemoryFiles&) { d["joints"].erase(3); }, Errc::ParseError,
     "expected 16 joints, found 15"},
    {"UnknownJoint", [](json& d, MemoryFiles&) { d["joints"][4]["name"] = "tail"; },
     Errc::ParseError, "joints[4].name: 'tail' is not one of the 16 joints"},
    {"DuplicateJoint", [](json& d, MemoryFiles&) { d["joints"][4]["name"] = "root"; },
     Errc::ParseError, "joint 'root' appears twice"},
    {"JointXString", [](json& d, MemoryFiles&) { d["joints"][2]["x"] = "12"; }, Errc::ParseError,
     "joints[2].x: expected a number, found string"},
    {"BadDirection", [](json& d, MemoryFiles&) { d["segments"][0]["dir"] = "up"; },
     Errc::ParseError, "segments[0].dir: 'up' is not a direction"},
    {"BadTranslate", [](json& d, MemoryFiles&) { d["parts"][1]["translate"] = "fast"; },
     Errc::ParseError, "parts[1].translate: 'fast' is not a translate mode"},
    {"BadParentKind", [](json& d, MemoryFiles&) { d["parts"][1]["parent_kind"] = "figure"; },
     Errc::ParseError, "parts[1].parent_kind: 'figure' is not a parent kind"},
    {"EnclosedNotBool", [](json& d, MemoryFiles&) { d["parts"][2]["enclosed"] = 1; },
     Errc::ParseError, "parts[2].enclosed: expected true or false"},
    {"FootMissing", [](json& d, MemoryFiles&) { d["feet"].erase("right"); }, Errc::ParseError,
     "feet.right: missing"},
    {"FileInAnotherFolder", [](json& d, MemoryFiles&) { d["mask"] = "../etc/mask.png"; },
     Errc::ParseError, "is not a plain file name"},
    {"MissingFile", [](json& d, MemoryFiles&) { d["segments"][1]["mask"] = "nothere.png"; },
     Errc::NotFound, "segments[1].mask: cannot read 'nothere.png'"},
    {"ColourMask",
     [](json&, MemoryFiles& f) {
         f.files["part_13.png"] = cv::Mat3b(300, 200, cv::Vec3b(0, 0, 0));
     },
     Errc::Corrupt, "parts[3].mask: 'part_13.png' must be an 8-bit single-channel"},
    {"TextureSizeDiffers",
     [](json& d, MemoryFiles&) {
         d["size"] = {100, 300};
     },
     Errc::Corrupt, "texture: 'texture.png' is 200x300, size says 100x300"},
    {"MatrixOfEight", [](json& d, MemoryFiles&) { d["parts"][0]["transform_left"].erase(8); },
     Errc::ParseError, "parts[0].transform_left: expected an array of 9 numbers"},
    {"IdOutOfRange", [](json& d, MemoryFiles&) { d["parts"][0]["id"] = 1e12; }, Errc::ParseError,
     "parts[0].id: expected an integer"},
    {"HugeId", [](json& d, MemoryFiles&) { d["parts"][0]["id"] = 1LL << 40; }, Errc::ParseError,
     "out of range"},
    {"InvariantBrokenAfterParse", [](json& d, MemoryFiles&) { d["segments"][1]["id"] = 1; },
     Errc::Corrupt, "id 1 is already used"},
};

INSTANTIATE_TEST_SUITE_P(Document, ParseRejects, ::testing::ValuesIn(kJsonBreakages),
                         [](const auto& i) { return std::string(i.param.name); });

TEST(Document, NotJsonAtAll) {
    MemoryFiles none;
    const auto r = parseDocument("{\"format\": ", none.reader());
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, Errc::ParseError);
    EXPECT_NE(r.error().message.find("not valid JSON"), std::string::npos);
}

TEST(Document, UnknownKeysAreIgnored) {
    const Annotation a = makeFigure();
    const MemoryFiles files = filesOf(a);
    json doc = json::parse(toJson(a));
    doc["comment"] = "made by hand";
    doc["parts"][1]["colour"] = "blue";
    const auto r = parseDocument(doc.dump(), files.reader());
    EXPECT_TRUE(r) << r.error().message;
}

TEST(Document, TextureMayBeRgbOrGray) {
    const Annotation a = makeFigure();
    MemoryFiles files = filesOf(a);
    cv::Mat3b rgb(a.image.size(), cv::Vec3b(1, 2, 3));
    files.files["texture.png"] = rgb;
    const auto r = parseDocument(toJson(a), files.reader());
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->image(0, 0), cv::Vec4b(1, 2, 3, 255));
}

}  // namespace
}  // namespace puppet::annotation
