// The whole understanding on synthetic drawings (known joints and parts) and on the
// predecessor's real characters (their masks and joints as the reference).

#include <array>
#include <cmath>
#include <filesystem>
#include <map>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <yaml-cpp/yaml.h>

#include <puppet/annotation/Cues.hpp>
#include <puppet/annotation/Document.hpp>
#include <puppet/annotation/ImportAd.hpp>
#include <puppet/annotation/Understand.hpp>
#include <puppet/image/MaskOps.hpp>
#include <puppet/image/Read.hpp>
#include <puppet/testing/ScratchDir.hpp>
#include <puppet/testing/TestData.hpp>

#include "../image/Synthetic.hpp"

namespace puppet::annotation {
namespace {

using testing::FigureSpec;

const Part* partLabelled(const Annotation& a, const std::string& label, int nth = 0) {
    for (const auto& p : a.parts) {
        if (p.label == label && nth-- == 0) {
            return &p;
        }
    }
    return nullptr;
}

cv::Point2d centre(const cv::Mat1b& m) {
    const cv::Moments mo = cv::moments(m, true);
    return {mo.m10 / mo.m00, mo.m01 / mo.m00};
}

// Understands a synthetic page; returns the annotation with everything in page px (the page is
// the input image here: drawingToImage maps back).
struct Synth {
    Understanding u;
    testing::FigureTruth truth;
};

Synth understandPage(const FigureSpec& f, cv::Size size = {900, 1200}) {
    cv::Mat3b page = testing::blankPage(size);
    Synth s;
    s.truth = testing::drawFigure(page, f);
    auto u = understand(page);
    EXPECT_TRUE(u) << u.error().message;
    if (u) {
        s.u = std::move(*u);
    }
    return s;
}

FigureSpec standard() {
    FigureSpec f;
    f.top = {450, 150};
    f.height = 950;
    return f;
}

TEST(Understand, SyntheticFigureJointsAreFoundWithoutSwaps) {
    for (bool armsUp : {false, true}) {
        FigureSpec f = standard();
        f.armsUp = armsUp;
        const Synth s = understandPage(f);
        const Annotation& a = s.u.annotation;
        ASSERT_FALSE(a.mask.empty());
        for (int j = 0; j < kJointCount; ++j) {
            const cv::Point2d got = toImage(a, a.joints[static_cast<std::size_t>(j)]);
            const cv::Point2d want = s.truth.joints[static_cast<std::size_t>(j)];
            EXPECT_LT(cv::norm(got - want), 0.1 * f.height)
                << kJointNames[static_cast<std::size_t>(j)] << (armsUp ? " (arms up)" : "")
                << ": got " << got << ", want " << want;
        }
        // The figure's own left is on the drawing's right.
        EXPECT_GT(a.joints[static_cast<std::size_t>(index(Joint::LeftHand))].x,
                  a.joints[static_cast<std::size_t>(index(Joint::RightHand))].x);
        EXPECT_GT(a.joints[static_cast<std::size_t>(index(Joint::LeftFoot))].x,
                  a.joints[static_cast<std::size_t>(index(Joint::RightFoot))].x);
    }
}

TEST(Understand, MirroredDrawingGivesMirroredJoints) {
    cv::Mat3b page = testing::blankPage({900, 1200});
    FigureSpec f = standard();
    f.armsUp = true;
    testing::drawFigure(page, f);
    // Lengthen one arm so that the drawing is not symmetric.
    cv::line(page, {170, 235}, {110, 150}, cv::Scalar(60, 40, 30), 38);
    cv::Mat3b flipped;
    cv::flip(page, flipped, 1);
    auto a = understand(page), b = understand(flipped);
    ASSERT_TRUE(a && b);
    for (int j = 0; j < kJointCount; ++j) {
        const auto name = std::string(kJointNames[static_cast<std::size_t>(j)]);
        // The mirror image of joint j is joint j with left and right exchanged.
        std::string other = name;
        if (name.rfind("left_", 0) == 0) {
            other = "right_" + name.substr(5);
        } else if (name.rfind("right_", 0) == 0) {
            other = "left_" + name.substr(6);
        }
        const auto oj = static_cast<std::size_t>(index(*jointFromName(other)));
        const cv::Point2d p =
            toImage(a->annotation, a->annotation.joints[static_cast<std::size_t>(j)]);
        const cv::Point2d q = toImage(b->annotation, b->annotation.joints[oj]);
        // The medial axis of a mirrored mask is not exactly mirrored (thinning is not symmetric):
        // shoulders and hips may move by a tenth of the height; a left/right swap moves far more.
        EXPECT_LT(std::hypot(p.x - (page.cols - 1 - q.x), p.y - q.y), 0.12 * f.height) << name;
    }
}

TEST(Understand, FaceWithEyesAndMouthBecomesParts) {
    for (bool pupils : {false, true}) {
        FigureSpec f = standard();
        f.pupils = pupils;
        const Synth s = understandPage(f);
        const Annotation& a = s.u.annotation;
        const Part* e1 = partLabelled(a, "eye", 0);
        const Part* e2 = partLabelled(a, "eye", 1);
        const Part* m = partLabelled(a, "mouth");
        ASSERT_TRUE(e1 && e2) << "two eyes" << (pupils ? " with pupils" : "");
        ASSERT_TRUE(m) << "a mouth";
        for (const Part* p : {e1, e2, m}) {
            EXPECT_EQ(p->translate, Translate::Smooth) << p->label;
            EXPECT_TRUE(p->enclosed) << p->label;
            EXPECT_TRUE(p->hideOnBack) << p->label;
            EXPECT_EQ(p->dir, Dir::None) << p->label;
        }
        // Where the truth put them (page px).
        const auto inImage = [&](const Part* p) {
            const cv::Point2d c = centre(p->mask);
            return toImage(a, {c.x, c.y});
        };
        const cv::Rect eyes = s.truth.leftEye | s.truth.rightEye;
        const cv::Rect grown(eyes.x - 10, eyes.y - 10, eyes.width + 20, eyes.height + 20);
        EXPECT_TRUE(grown.contains(inImage(e1)) && grown.contains(inImage(e2)));
        const cv::Rect mouth(s.truth.mouth.x - 10, s.truth.mouth.y - 10, s.truth.mouth.width + 20,
                             s.truth.mouth.height + 20);
        EXPECT_TRUE(mouth.contains(inImage(m))) << inImage(m) << " not in " << mouth;
        // A front face: no segment facing a side.
        EXPECT_TRUE(a.segments.empty());
        if (pupils) {
            const Part* p = partLabelled(a, "pupil");
            ASSERT_TRUE(p) << "the pupils are their own parts";
            EXPECT_EQ(p->parentKind, ParentKind::Part);
            EXPECT_TRUE(p->parent == e1->id || p->parent == e2->id);
        }
        EXPECT_TRUE(validate(a));
    }
}

TEST(Understand, SideFacingNoseTurnsTheHead) {
    for (int dir : {-1, 1}) {
        FigureSpec f = standard();
        f.faceDir = dir;
        const Synth s = understandPage(f);
        const Annotation& a = s.u.annotation;
        const Dir want = dir < 0 ? Dir::Left : Dir::Right;
        ASSERT_EQ(a.segments.size(), 2u) << "head and body";
        EXPECT_EQ(a.segments[0].label, "head");
        EXPECT_EQ(a.segments[0].dir, want);
        EXPECT_EQ(a.segments[1].dir, Dir::None);
        const Part* nose = partLabelled(a, "nose");
        ASSERT_TRUE(nose);
        EXPECT_EQ(nose->dir, want);
        EXPECT_TRUE(validate(a));
    }
}

TEST(Understand, PointedFeetFaceTheirWay) {
    FigureSpec f = standard();
    f.leftFootDir = 1;  // the figure's left foot points to the drawing's right
    f.rightFootDir = -1;
    const Synth s = understandPage(f);
    EXPECT_EQ(s.u.annotation.leftFoot.dir, Dir::Right);
    EXPECT_EQ(s.u.annotation.rightFoot.dir, Dir::Left);
    FigureSpec g = standard();
    g.leftFootDir = -1;
    g.rightFootDir = -1;  // walking to the left
    const Synth t = understandPage(g);
    EXPECT_EQ(t.u.annotation.leftFoot.dir, Dir::Left);
    EXPECT_EQ(t.u.annotation.rightFoot.dir, Dir::Left);
    const Synth r = understandPage(standard());
    EXPECT_EQ(r.u.annotation.leftFoot.dir, Dir::None) << "round feet face no side";
    EXPECT_EQ(r.u.annotation.rightFoot.dir, Dir::None);
}

TEST(Understand, PhotoOfAPageOnATableMapsBackToThePhoto) {
    cv::Mat3b page = testing::blankPage({1200, 1640});
    FigureSpec f;
    f.top = {600, 250};
    f.height = 1150;
    f.stroke = 8;
    const auto truth = testing::drawFigure(page, f);
    testing::PhotoSpec spec;
    spec.corners = {cv::Point2f(520, 150), cv::Point2f(1120, 180), cv::Point2f(1160, 1080),
                    cv::Point2f(470, 1050)};
    cv::Matx33d pageToPhoto;
    const cv::Mat3b photo = testing::renderPhoto(page, spec, &pageToPhoto);
    auto u = understand(photo);
    ASSERT_TRUE(u) << u.error().message;
    EXPECT_EQ(u->pageKind, image::PageKind::Outline);
    cv::Mat1b want;
    cv::warpPerspective(truth.mask, want, cv::Mat(pageToPhoto), photo.size(), cv::INTER_NEAREST);
    const cv::Mat1b got = maskInImage(u->annotation, photo.size());
    EXPECT_GT(image::iou(got, want), 0.8);
    const double h = cv::boundingRect(want).height;
    int near = 0;
    for (int j = 0; j < kJointCount; ++j) {
        const cv::Vec3d t =
            pageToPhoto * cv::Vec3d(truth.joints[static_cast<std::size_t>(j)].x,
                                    truth.joints[static_cast<std::size_t>(j)].y, 1.0);
        const cv::Point2d p =
            toImage(u->annotation, u->annotation.joints[static_cast<std::size_t>(j)]);
        near += cv::norm(p - cv::Point2d(t[0] / t[2], t[1] / t[2])) < 0.1 * h ? 1 : 0;
    }
    EXPECT_GE(near, 14) << "joints within 10% of the figure's height, in photo px";
    // The drawing is white paper.
    EXPECT_GT(u->annotation.image(3, 3)[0], 230);
}

TEST(Understand, TheUnderstoodDocumentSavesAndLoads) {
    FigureSpec f = standard();
    f.faceDir = 1;
    const Synth s = understandPage(f);
    const puppet::testing::ScratchDir scratch("puppet-understood");
    const auto dir = scratch / "doc";
    SaveOptions o;
    o.maskFile = "drawing_mask.png";
    ASSERT_TRUE(save(s.u.annotation, dir, o));
    const auto back = load(dir);
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(back->parts.size(), s.u.annotation.parts.size());
    EXPECT_EQ(back->segments.size(), s.u.annotation.segments.size());
    EXPECT_EQ(cv::norm(cv::Mat(back->source.drawingToImage),
                       cv::Mat(s.u.annotation.source.drawingToImage)),
              0.0);
}

TEST(Understand, RefusalsSayWhy) {
    cv::Mat3b blank = testing::blankPage({900, 1200});
    auto b = understand(blank);
    ASSERT_FALSE(b);
    EXPECT_EQ(b.error().code, Errc::NoFigure);
    cv::Mat3b noise(900, 1200);
    cv::randu(noise, cv::Scalar::all(0), cv::Scalar::all(256));
    auto n = understand(noise);
    ASSERT_FALSE(n);
    EXPECT_TRUE(n.error().code == Errc::NoFigure || n.error().code == Errc::BadImage);
    auto s = understand(testing::scribble({900, 1200}, 5));
    ASSERT_FALSE(s);
    EXPECT_NE(s.error().message.find("scribble"), std::string::npos) << s.error().message;
    cv::Mat3b page = testing::blankPage({900, 1200});
    testing::drawFigure(page, standard());
    cv::Mat3b blurred;
    cv::GaussianBlur(page, blurred, {0, 0}, 9.0);
    auto bl = understand(blurred);
    ASSERT_FALSE(bl);
    EXPECT_EQ(bl.error().code, Errc::BadImage);
    EXPECT_NE(bl.error().message.find("blurred"), std::string::npos) << bl.error().message;
    EXPECT_FALSE(understand(cv::Mat3b()));
    // A single pen line across the page (it used to be meshed for 20 s) and a photo of a sliver
    // (its page preview lost its proportions and OpenCV threw).
    cv::Mat3b line = testing::blankPage({900, 1200});
    cv::line(line, {80, 600}, {820, 600}, cv::Scalar(40, 40, 40), 12);
    auto l = understand(line);
    ASSERT_FALSE(l);
    EXPECT_EQ(l.error().code, Errc::NoFigure);
    EXPECT_NE(l.error().message.find("line"), std::string::npos) << l.error().message;
    for (const cv::Size sliver : {cv::Size(2, 16384), cv::Size(40, 3000), cv::Size(3000, 200)}) {
        auto v = understand(cv::Mat3b(sliver, cv::Vec3b(230, 230, 230)));
        ASSERT_FALSE(v) << sliver;
        EXPECT_EQ(v.error().code, Errc::BadImage) << sliver;
        EXPECT_NE(v.error().message.find("too small or too narrow"), std::string::npos)
            << v.error().message;
    }
}

// A 1200 x 1640 sheet askew on a dark table, its bottom out of the 2040 x 1800 photo.
cv::Mat3b crookedOnATable(const cv::Mat3b& page, cv::Mat* pageToPhoto = nullptr) {
    const std::array<cv::Point2f, 4> from = {cv::Point2f(0, 0), cv::Point2f(1200, 0),
                                             cv::Point2f(1200, 1640), cv::Point2f(0, 1640)};
    const std::array<cv::Point2f, 4> to = {cv::Point2f(310, 470), cv::Point2f(1545, 340),
                                           cv::Point2f(1720, 2030), cv::Point2f(485, 2160)};
    const cv::Mat h = cv::getPerspectiveTransform(from.data(), to.data());
    cv::Mat3b photo(1800, 2040, cv::Vec3b(45, 55, 69));
    cv::warpPerspective(page, photo, h, photo.size(), cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
    if (pageToPhoto != nullptr) {
        *pageToPhoto = h;
    }
    return photo;
}

TEST(Understand, ACrookedSheetRunningOutOfTheFrameKeepsTheChildsFigure) {
    // The sheet askew on a dark table, its bottom out of the photo: no outline, so the paper is
    // the sheet's region grown a little. The growth once took in a band of table whose dark edge
    // became the "figure" (the whole sheet's side), and the child's drawing a second figure.
    cv::Mat3b page = testing::blankPage({1200, 1640}, {235, 240, 240});
    FigureSpec f;
    f.top = {600, 500};
    f.height = 700;
    f.stroke = 6;
    const auto truth = testing::drawFigure(page, f);
    cv::Mat pageToPhoto;
    const cv::Mat3b photo = crookedOnATable(page, &pageToPhoto);
    auto u = understand(photo);
    ASSERT_TRUE(u) << u.error().message;
    EXPECT_EQ(u->pageKind, image::PageKind::Cropped);
    cv::Mat1b want;
    cv::warpPerspective(truth.mask, want, pageToPhoto, photo.size(), cv::INTER_NEAREST);
    const cv::Mat1b got = maskInImage(u->annotation, photo.size());
    EXPECT_GT(image::iou(got, want), 0.8)
        << cv::boundingRect(got) << " vs " << cv::boundingRect(want);
    EXPECT_FALSE(u->doubtful) << "the figure is whole";
}

TEST(Understand, AFigureCutByThePhotosEdgeIsSaidNotAskedAbout) {
    // The same sheet, its figure drawn lower: the photo's bottom edge cuts its legs. Said; not
    // doubtful (the kiosk's check screen first), since a sheet filling the photo with a figure
    // drawn to its edge is what a document camera close to the sheet sees every time.
    cv::Mat3b page = testing::blankPage({1200, 1640}, {235, 240, 240});
    FigureSpec f;
    f.top = {600, 850};
    f.height = 700;
    f.stroke = 6;
    testing::drawFigure(page, f);
    auto u = understand(crookedOnATable(page));
    ASSERT_TRUE(u) << u.error().message;
    bool cut = false;
    for (const auto& w : u->warnings) {
        cut = cut || w.find("figure cut off") != std::string::npos;
    }
    EXPECT_TRUE(cut);
    EXPECT_FALSE(u->doubtful);
}

TEST(Understand, ATexturedSurfaceIsNotAFigure) {
    // Grey card or a textured table filling the photo (blotches of 13 grey levels): they join
    // into one "figure" covering the frame. Refused as no figure.
    cv::Mat1f grain(900, 1200);
    cv::randn(grain, 0.0, 1.0);
    cv::GaussianBlur(grain, grain, {0, 0}, 3.0);
    cv::Scalar mean, sd;
    cv::meanStdDev(grain, mean, sd);
    cv::Mat1b grey;
    grain.convertTo(grey, CV_8U, 13.0 / sd[0], 200.0 - 13.0 * mean[0] / sd[0]);
    cv::Mat3b card;
    cv::cvtColor(grey, card, cv::COLOR_GRAY2BGR);
    auto t = understand(card);
    ASSERT_FALSE(t) << "a figure " << cv::boundingRect(maskInImage(t->annotation, card.size()));
    EXPECT_EQ(t.error().code, Errc::NoFigure) << t.error().message;
}

// --- the predecessor's characters ------------------------------------------------------------

std::map<std::string, cv::Point2d> joints(const std::filesystem::path& cfg) {
    std::map<std::string, cv::Point2d> out;
    for (const auto& j : YAML::LoadFile(cfg.string())["skeleton"]) {
        out[j["name"].as<std::string>()] = {j["loc"][0].as<double>(), j["loc"][1].as<double>()};
    }
    return out;
}

class RealCharacter : public ::testing::TestWithParam<const char*> {};

TEST_P(RealCharacter, MaskAndJointsMatchThePredecessor) {
    const std::string c = GetParam();
    PUPPET_REQUIRE_DATA(dir, "animated-drawings/characters/" + c);
    auto img = image::readImage(dir / "texture.png");
    ASSERT_TRUE(img) << img.error().message;
    auto u = understand(*img);
    ASSERT_TRUE(u) << u.error().message;
    const cv::Mat1b ref =
        image::binarize(cv::imread((dir / "mask.png").string(), cv::IMREAD_GRAYSCALE));
    const cv::Mat1b got = maskInImage(u->annotation, img->size());
    EXPECT_GE(image::iou(got, ref), 0.90) << "mask IoU against the predecessor's mask.png";
    const auto gt = joints(dir / "char_cfg.yaml");
    const double h = cv::boundingRect(ref).height;
    int ok = 0;
    for (int j = 0; j < kJointCount; ++j) {
        const std::string n{kJointNames[static_cast<std::size_t>(j)]};
        const cv::Point2d p =
            toImage(u->annotation, u->annotation.joints[static_cast<std::size_t>(j)]);
        const double e = cv::norm(p - gt.at(n)) / h;
        ok += e <= 0.1 ? 1 : 0;
        std::printf("  %s %-15s %.3f\n", c.c_str(), n.c_str(), e);
    }
    EXPECT_GE(ok, 13) << "at least 80% of the joints within 10% of the figure's height";
    // No left/right swap: the figure's left hand and foot are on the drawing's right.
    EXPECT_GT(u->annotation.joints[static_cast<std::size_t>(index(Joint::LeftHand))].x,
              u->annotation.joints[static_cast<std::size_t>(index(Joint::RightHand))].x);
    EXPECT_GT(u->annotation.joints[static_cast<std::size_t>(index(Joint::LeftFoot))].x,
              u->annotation.joints[static_cast<std::size_t>(index(Joint::RightFoot))].x);
}

INSTANTIATE_TEST_SUITE_P(Understand, RealCharacter,
                         ::testing::Values("char1", "char2", "char3", "char4"));

double boxIou(cv::Rect a, cv::Rect b) {
    const double i = (a & b).area();
    return i / (a.area() + b.area() - i);
}

TEST(Understand, RealPhotosHaveAFigure) {
    for (const char* p : {"characters/char4/original_img.png", "characters/char5/image.png",
                          "characters/char6/image.png", "drawings/garlic.png"}) {
        PUPPET_REQUIRE_DATA(path, std::string("animated-drawings/") + p);
        auto img = image::readImage(path);
        ASSERT_TRUE(img) << img.error().message;
        auto u = understand(*img);
        ASSERT_TRUE(u) << p << ": " << u.error().message;
        const std::string s = p;
        if (s.find("char5") != std::string::npos || s.find("char6") != std::string::npos) {
            const auto box = YAML::LoadFile((path.parent_path() / "bounding_box.yaml").string());
            const double k = std::max(img->cols, img->rows) / 1000.0;
            const cv::Rect want(
                static_cast<int>(box["left"].as<double>() * k),
                static_cast<int>(box["top"].as<double>() * k),
                static_cast<int>((box["right"].as<double>() - box["left"].as<double>()) * k),
                static_cast<int>((box["bottom"].as<double>() - box["top"].as<double>()) * k));
            const cv::Rect got = cv::boundingRect(maskInImage(u->annotation, img->size()));
            EXPECT_GE(boxIou(got, want), 0.7) << p << ": " << got << " vs " << want;
        }
    }
}

TEST(Understand, NonBipedsGetABipedSkeletonInsideThem) {
    for (const char* c : {"char5", "char6"}) {
        PUPPET_REQUIRE_DATA(dir, std::string("animated-drawings/characters/") + c);
        auto img = image::readImage(dir / "texture.png");
        ASSERT_TRUE(img);
        auto u = understand(*img);
        ASSERT_TRUE(u) << c << ": " << u.error().message;
        EXPECT_TRUE(validate(u->annotation)) << "every joint inside the figure";
        EXPECT_LT(u->confidence, 0.9);
    }
}

}  // namespace
}  // namespace puppet::annotation
