// Golden images on Mesa's software renderer, compared with a tolerance (RenderHarness.hpp), each
// with a verifier that checks the behaviour the image is meant to show, independently of the
// golden: hand-built lists for the renderer (stencil clip, order and alpha) and the demo
// character (front, back, left, right, limb swap, an enclosed part clipped at its parent's edge,
// two characters overlapping in the right order).
//
// Regenerate with PUPPET_UPDATE_GOLDEN=1 only after looking at the .actual.png / .diff.png a
// failing run writes into the build tree's tests/render folder.

#include <cmath>
#include <cstdlib>
#include <memory>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include <puppet/retarget/Retarget.hpp>
#include <puppet/scene/Character.hpp>
#include <puppet/scene/Stage.hpp>

#include "DemoCharacter.hpp"
#include "RenderHarness.hpp"

namespace puppet::testing {
namespace {

using scene::DrawList;

constexpr int W = 256, H = 192;

Canvas::Options canvas(int samples) {
    Canvas::Options o;
    o.width = W;
    o.height = H;
    o.samples = samples;
    return o;
}

// Pixels of an ID render whose id satisfies `pred`.
template <class Pred>
std::vector<std::pair<int, int>> pixelsWhere(const Canvas& c, Pred pred) {
    std::vector<std::pair<int, int>> out;
    for (int y = 0; y < c.height(); ++y) {
        for (int x = 0; x < c.width(); ++x) {
            const glm::ivec4 p = c.at(x, y);
            if (p.a == 0) {
                continue;
            }
            const auto id = static_cast<std::uint32_t>(p.r | p.g << 8 | p.b << 16);
            if (pred(id)) {
                out.emplace_back(x, y);
            }
        }
    }
    return out;
}

// ---- the renderer on hand-built lists ----------------------------------------------------------

TEST(Golden, StencilClipsAPartAtItsParentsEdge) {
    PUPPET_REQUIRE_CANVAS(c, canvas(4));
    auto parent = discTexture(128, 70, 150, 230);
    auto part = discTexture(64, 240, 90, 40);
    DrawList list;
    list.clearColor = {1, 1, 1, 1};
    list.addTransform(pixelTransform(W, H));
    const auto p = list.addTexture(parent.ref), q = list.addTexture(part.ref);
    addQuad(list, p, 0, 40, 16, 200, 176);  // disc, centre (120, 96), radius ~79
    const auto mask = addQuad(list, p, 0, 40, 16, 200, 176);
    list.commands[mask].stencilWrite = 1;
    const auto inside = addQuad(list, q, 0, 150, 50, 230, 130);  // straddles the right edge
    list.commands[inside].stencilTest = 1;
    addQuad(list, q, 0, 4, 4, 44, 44);  // unclipped, for comparison
    ASSERT_TRUE(c.draw(list));
    EXPECT_TRUE(matchesGolden("stencil_clip", c.image()));
    // Verifier: orange only inside the blue disc (or in the unclipped corner disc).
    int orangeOutside = 0, orangeInside = 0;
    for (int y = 0; y < H; ++y) {
        for (int x = 0; x < W; ++x) {
            const glm::ivec4 px = c.at(x, y);
            const bool orange = px.r > 200 && px.g < 150 && px.b < 110;
            const double d = std::hypot(x + 0.5 - 120, y + 0.5 - 96);
            if (orange && d > 80.5 && !(x < 46 && y < 46)) {
                ++orangeOutside;
            }
            orangeInside += orange && d < 78 ? 1 : 0;
        }
    }
    EXPECT_EQ(orangeOutside, 0);
    EXPECT_GT(orangeInside, 1500);
}

TEST(Golden, DrawsTranslucentLayersInOrder) {
    PUPPET_REQUIRE_CANVAS(c, canvas(4));
    auto red = solidTexture(4, 4, 230, 40, 40, 160);
    auto green = solidTexture(4, 4, 40, 200, 60, 160);
    auto blue = solidTexture(4, 4, 40, 80, 230, 160);
    DrawList list;
    list.clearColor = {0.9f, 0.88f, 0.8f, 1};
    list.addTransform(pixelTransform(W, H));
    addQuad(list, list.addTexture(red.ref), 0, 20, 20, 150, 130);
    addQuad(list, list.addTexture(green.ref), 0, 70, 50, 200, 160);
    addQuad(list, list.addTexture(blue.ref), 0, 120, 80, 240, 180);
    ASSERT_TRUE(c.draw(list));
    EXPECT_TRUE(matchesGolden("alpha_order", c.image()));
    // Verifier: where all three overlap, the last (blue) dominates, then green, then red.
    const glm::ivec4 all = c.at(135, 110);
    EXPECT_GT(all.b, all.g);
    EXPECT_GT(all.g, all.r);
    const glm::ivec4 redGreen = c.at(100, 70);
    EXPECT_GT(redGreen.g, redGreen.r) << "green over red";
}

// ---- the demo character -------------------------------------------------------------------------

// Adds `tag` << 20 to the ids of everything the wrapped character appends (to tell two
// characters apart in an ID render).
class Tagged : public scene::Actor {
public:
    Tagged(scene::Character& c, std::uint32_t tag) : c_(c), tag_(tag) {}
    Result<scene::ActorPose> advance(double s) override { return c_.advance(s); }
    Status append(const scene::FrameContext& f, DrawList& out) override {
        const std::size_t first = out.commands.size();
        auto st = c_.append(f, out);
        for (std::size_t i = first; i < out.commands.size(); ++i) {
            out.commands[i].id |= tag_ << 20;
        }
        return st;
    }

private:
    scene::Character& c_;
    std::uint32_t tag_;
};

class GoldenCharacter : public ::testing::Test {
protected:
    void SetUp() override {
        auto d = demoRig();
        ASSERT_TRUE(d) << "the demo drawing's rig did not build: " << d.error().message;
        demo_ = *d;
        clip_ = standingClip(false);
        raised_ = standingClip(true);
        binding_ = *retarget::bindClip(clip_);
        raisedBinding_ = *retarget::bindClip(raised_);
    }

    // One frame of the character(s) seen from `yaw` degrees; `ids`: an ID render.
    struct Shot {
        double yaw = 0;
        bool raise = false;
        bool floor = false;
        std::vector<glm::dvec3> starts{glm::dvec3(0.0)};
    };
    DrawList frame(const Shot& shot, std::vector<std::unique_ptr<scene::Character>>& cast) {
        scene::StageOptions o;
        o.camera = *scene::parseCameraSpec("yaw=" + std::to_string(shot.yaw) +
                                           ",pitch=6,distance=2.9,height=0.55");
        o.floor = shot.floor;
        o.shadows = shot.floor;
        stage_ = std::make_unique<scene::Stage>(o);
        tags_.clear();
        for (std::size_t i = 0; i < shot.starts.size(); ++i) {
            scene::CharacterOptions co;
            co.retarget.exact = true;
            co.start = shot.starts[i];
            cast.push_back(std::make_unique<scene::Character>(*demo_->model, co));
            cast.back()->play(shot.raise ? raised_ : clip_, shot.raise ? raisedBinding_ : binding_);
            tags_.push_back(
                std::make_unique<Tagged>(*cast.back(), static_cast<std::uint32_t>(i + 1)));
            stage_->add(*tags_.back());
        }
        DrawList list;
        EXPECT_TRUE(stage_->frame(0.0, W, H, list));
        return list;
    }

    const DemoRig* demo_ = nullptr;
    motion::Clip clip_, raised_;
    retarget::ClipBinding binding_, raisedBinding_;
    std::unique_ptr<scene::Stage> stage_;
    std::vector<std::unique_ptr<Tagged>> tags_;
};

bool isFacePart(std::uint32_t id) {
    const std::uint32_t part = (id & 0xfffffu) - 1;
    return part >= kEyeDL && part <= kNose;
}

TEST_F(GoldenCharacter, FrontViewShowsTheFace) {
    PUPPET_REQUIRE_CANVAS(c, canvas(4));
    PUPPET_REQUIRE_CANVAS(ids, canvas(0));
    std::vector<std::unique_ptr<scene::Character>> cast;
    const DrawList list = frame({0}, cast);
    EXPECT_FALSE(cast[0]->frame().back);
    ASSERT_TRUE(c.draw(list));
    EXPECT_TRUE(matchesGolden("character_front", c.image()));
    ASSERT_TRUE(ids.draw(list, render::Shading::Ids));
    for (int part : {kEyeDL, kEyeDR, kPupilDL, kPupilDR, kMouth}) {
        const auto px = pixelsWhere(ids, [&](std::uint32_t id) {
            return (id & 0xfffffu) == static_cast<std::uint32_t>(part + 1);
        });
        EXPECT_GT(px.size(), 10u) << "part " << part << " visible from the front";
    }
}

TEST_F(GoldenCharacter, BackViewHidesTheFace) {
    PUPPET_REQUIRE_CANVAS(c, canvas(4));
    PUPPET_REQUIRE_CANVAS(ids, canvas(0));
    std::vector<std::unique_ptr<scene::Character>> cast;
    const DrawList list = frame({180}, cast);
    EXPECT_TRUE(cast[0]->frame().back);
    ASSERT_TRUE(c.draw(list));
    EXPECT_TRUE(matchesGolden("character_back", c.image()));
    ASSERT_TRUE(ids.draw(list, render::Shading::Ids));
    EXPECT_TRUE(pixelsWhere(ids, isFacePart).empty()) << "no face part from behind";
    EXPECT_GT(pixelsWhere(ids, [](std::uint32_t id) { return id != 0; }).size(), 3000u)
        << "but the character is there";
}

TEST_F(GoldenCharacter, LeftAndRightViews) {
    PUPPET_REQUIRE_CANVAS(c, canvas(4));
    PUPPET_REQUIRE_CANVAS(ids, canvas(0));
    struct View {
        double yaw;
        Dir view;
        const char* golden;
    };
    for (const View v :
         {View{60, Dir::Left, "character_left"}, View{-60, Dir::Right, "character_right"}}) {
        std::vector<std::unique_ptr<scene::Character>> cast;
        const DrawList list = frame({v.yaw}, cast);
        EXPECT_EQ(cast[0]->frame().view, v.view) << v.golden;
        EXPECT_FALSE(cast[0]->frame().back) << v.golden;
        ASSERT_TRUE(c.draw(list));
        EXPECT_TRUE(matchesGolden(v.golden, c.image()));
        // Verifier: the face has slid toward the side the character looks to (screen-left for
        // the left view): the eyes' centre is off the head's centre that way.
        ASSERT_TRUE(ids.draw(list, render::Shading::Ids));
        const auto eyes = pixelsWhere(ids, [](std::uint32_t id) {
            const std::uint32_t p = (id & 0xfffffu) - 1;
            return p == kEyeDL || p == kEyeDR || p == kPupilDL || p == kPupilDR;
        });
        const auto body = pixelsWhere(ids, [](std::uint32_t id) {
            return (id & 0xfffffu) ==
                   scene::kBodyId + static_cast<std::uint32_t>(retarget::Group::Trunk);
        });
        ASSERT_FALSE(eyes.empty());
        ASSERT_FALSE(body.empty());
        double ex = 0, bx = 0;
        int minY = H;
        for (const auto& [x, y] : eyes) {
            ex += x;
        }
        for (const auto& [x, y] : body) {
            minY = std::min(minY, y);
        }
        int headPixels = 0;
        for (const auto& [x, y] : body) {
            if (y < minY + 25) {  // the top of the trunk group: the head
                bx += x;
                ++headPixels;
            }
        }
        ex /= static_cast<double>(eyes.size());
        bx /= headPixels;
        if (v.view == Dir::Left) {
            EXPECT_LT(ex, bx - 2) << "eyes toward screen-left";
        } else {
            EXPECT_GT(ex, bx + 2) << "eyes toward screen-right";
        }
    }
}

TEST_F(GoldenCharacter, LimbSwapKeepsTheRaisedArmOnItsScreenSide) {
    PUPPET_REQUIRE_CANVAS(c, canvas(4));
    PUPPET_REQUIRE_CANVAS(ids, canvas(0));
    // The skeleton raises its own left arm: seen from the front it is on screen-right (the
    // drawing-right arm rises); from behind the limbs swap and it is on screen-left.
    for (const double yaw : {0.0, 180.0}) {
        std::vector<std::unique_ptr<scene::Character>> cast;
        Shot shot{yaw};
        shot.raise = true;
        const DrawList list = frame(shot, cast);
        EXPECT_EQ(cast[0]->frame().swapped, yaw == 180.0);
        if (yaw == 180.0) {
            ASSERT_TRUE(c.draw(list));
            EXPECT_TRUE(matchesGolden("limb_swap_back", c.image()));
        }
        ASSERT_TRUE(ids.draw(list, render::Shading::Ids));
        // The raised arm's group reaches highest; it must be on the raised side of the trunk.
        auto group = [&](retarget::Group g) {
            return pixelsWhere(ids, [g](std::uint32_t id) {
                return (id & 0xfffffu) == scene::kBodyId + static_cast<std::uint32_t>(g);
            });
        };
        auto top = [](const std::vector<std::pair<int, int>>& px) {
            int t = H;
            for (const auto& p : px) {
                t = std::min(t, p.second);
            }
            return t;
        };
        auto meanX = [](const std::vector<std::pair<int, int>>& px) {
            double m = 0;
            for (const auto& p : px) {
                m += p.first;
            }
            return px.empty() ? 0.0 : m / static_cast<double>(px.size());
        };
        const auto dl = group(retarget::Group::ArmDL), dr = group(retarget::Group::ArmDR);
        const auto trunk = group(retarget::Group::Trunk);
        ASSERT_FALSE(dl.empty());
        ASSERT_FALSE(dr.empty());
        const bool drRaised = top(dr) < top(dl) - 10;
        const bool dlRaised = top(dl) < top(dr) - 10;
        if (yaw == 0.0) {
            EXPECT_TRUE(drRaised) << "front: the drawing-right arm is the raised one";
            EXPECT_GT(meanX(dr), meanX(trunk)) << "and it is on screen-right";
        } else {
            EXPECT_TRUE(dlRaised) << "back: swapped, the drawing-left arm is raised";
            EXPECT_LT(meanX(dl), meanX(trunk)) << "and it is on screen-left";
        }
    }
}

TEST_F(GoldenCharacter, EnclosedPartIsClippedAtItsParentsEdge) {
    PUPPET_REQUIRE_CANVAS(c, canvas(4));
    PUPPET_REQUIRE_CANVAS(ids, canvas(0));
    // Nearly in profile the eyes slide to the edge of the head and would leave it.
    std::vector<std::unique_ptr<scene::Character>> cast;
    const DrawList list = frame({80}, cast);
    ASSERT_FALSE(cast[0]->frame().back);
    ASSERT_TRUE(c.draw(list));
    EXPECT_TRUE(matchesGolden("enclosed_clip", c.image()));
    auto eyePixels = [](const Canvas& canvas) {
        return pixelsWhere(canvas, [](std::uint32_t id) {
            const std::uint32_t p = (id & 0xfffffu) - 1;
            return p == kEyeDL || p == kEyeDR || p == kPupilDL || p == kPupilDR;
        });
    };
    // The head: the body groups alone (the id's low 20 bits; above them is the character's tag).
    DrawList bodyOnly = list;
    for (auto& cmd : bodyOnly.commands) {
        cmd.visible = cmd.visible && (cmd.id & 0xfffffu) >= scene::kBodyId;
    }
    ASSERT_TRUE(ids.draw(bodyOnly, render::Shading::Ids));
    ASSERT_TRUE(eyePixels(ids).empty()) << "the body-only picture must hold no eye";
    std::set<std::pair<int, int>> figure;
    for (const auto& p : pixelsWhere(ids, [](std::uint32_t id) { return id != 0; })) {
        figure.insert(p);
    }
    ASSERT_TRUE(ids.draw(list, render::Shading::Ids));
    const auto clipped = eyePixels(ids);
    ASSERT_FALSE(clipped.empty());
    for (const auto& p : clipped) {
        EXPECT_TRUE(figure.count(p))
            << "eye pixel outside the character at " << p.first << "," << p.second;
    }
    // Nested: a pupil shows only where its eye is shown (the eye clipped by the head), so never
    // past the head where the eye's quad reaches beyond it.
    DrawList noPupils = list;
    for (auto& cmd : noPupils.commands) {
        const std::uint32_t p = (cmd.id & 0xfffffu) - 1;
        cmd.visible = cmd.visible && p != kPupilDL && p != kPupilDR;
    }
    ASSERT_TRUE(ids.draw(noPupils, render::Shading::Ids));
    std::set<std::pair<int, int>> eyeShown;
    for (const auto& p : pixelsWhere(ids, [](std::uint32_t id) {
             const std::uint32_t q = (id & 0xfffffu) - 1;
             return q == kEyeDL || q == kEyeDR;
         })) {
        eyeShown.insert(p);
    }
    ASSERT_TRUE(ids.draw(list, render::Shading::Ids));
    int pupils = 0;
    for (const auto& p : pixelsWhere(ids, [](std::uint32_t id) {
             const std::uint32_t q = (id & 0xfffffu) - 1;
             return q == kPupilDL || q == kPupilDR;
         })) {
        ++pupils;
        EXPECT_TRUE(eyeShown.count(p))
            << "pupil pixel outside its eye at " << p.first << "," << p.second;
    }
    EXPECT_GT(pupils, 0);
    // Without the stencil test the same eyes do stick out: the clip is doing the work.
    DrawList unclipped = list;
    for (auto& cmd : unclipped.commands) {
        cmd.stencilTest = 0;
    }
    ASSERT_TRUE(ids.draw(unclipped, render::Shading::Ids));
    int outside = 0;
    for (const auto& p : eyePixels(ids)) {
        outside += figure.count(p) ? 0 : 1;
    }
    if (std::getenv("PUPPET_DEBUG_GOLDEN") != nullptr) {
        (void)writePng("enclosed_unclipped_ids.png", ids.image());
    }
    EXPECT_GT(outside, 5) << "this view must push an eye past the head's edge";
}

TEST_F(GoldenCharacter, TwoCharactersOverlapInDepthOrder) {
    PUPPET_REQUIRE_CANVAS(c, canvas(4));
    PUPPET_REQUIRE_CANVAS(ids, canvas(0));
    std::vector<std::unique_ptr<scene::Character>> cast;
    Shot shot{10};
    shot.floor = true;
    shot.starts = {glm::dvec3(0.1, 0, 0.4), glm::dvec3(-0.38, 0, -0.5)};  // 1 near, 2 far
    const DrawList list = frame(shot, cast);
    ASSERT_TRUE(c.draw(list));
    EXPECT_TRUE(matchesGolden("two_characters", c.image()));
    // Verifier: where both characters cover a pixel, the near one (tag 1) is on top.
    auto coverage = [&](std::uint32_t tag) {
        DrawList only = list;
        for (auto& cmd : only.commands) {
            cmd.visible = cmd.visible && (cmd.id >> 20) == tag;
        }
        EXPECT_TRUE(ids.draw(only, render::Shading::Ids));
        std::set<std::pair<int, int>> s;
        for (const auto& p : pixelsWhere(ids, [](std::uint32_t id) { return id != 0; })) {
            s.insert(p);
        }
        return s;
    };
    const auto nearPx = coverage(1), farPx = coverage(2);
    ASSERT_TRUE(ids.draw(list, render::Shading::Ids));
    int overlap = 0, nearOnTop = 0;
    for (const auto& p : nearPx) {
        if (farPx.count(p)) {
            ++overlap;
            const glm::ivec4 px = ids.at(p.first, p.second);
            const auto id = static_cast<std::uint32_t>(px.r | px.g << 8 | px.b << 16);
            nearOnTop += (id >> 20) == 1 ? 1 : 0;
        }
    }
    EXPECT_GT(overlap, 200) << "the characters overlap on screen";
    EXPECT_EQ(nearOnTop, overlap) << "the near character covers the far one everywhere";
    // And the stage drew them far to near.
    std::uint32_t firstTag = 0;
    for (const auto& cmd : list.commands) {
        if ((cmd.id >> 20) != 0) {
            firstTag = cmd.id >> 20;
            break;
        }
    }
    EXPECT_EQ(firstTag, 2u);
}

}  // namespace
}  // namespace puppet::testing
