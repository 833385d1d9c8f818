// R12 on the GPU (Mesa, headless): an ID render of a character's draw list. The enclosed eye's
// pixels stay inside its masked ancestor (the head layer) even where its keyview pushes it past
// the head's edge, and the hide-on-back eye has zero pixels exactly when the figure is seen from
// the back.

#include <cmath>
#include <numbers>
#include <optional>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <puppet/scene/Character.hpp>

#include "RenderHarness.hpp"
#include "StickRig.hpp"

namespace puppet::scene {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kW = 128, kH = 112;
constexpr std::uint32_t kEyeId = 3;  // part id 2 + 1
constexpr std::uint32_t kHeadId = 999;

struct Counts {
    int eye = 0, eyeOutsideHead = 0, head = 0;
};

std::uint32_t idAt(const puppet::testing::Canvas& c, int x, int y) {
    const glm::ivec4 p = c.at(x, y);
    return static_cast<std::uint32_t>(p.r) | static_cast<std::uint32_t>(p.g) << 8 |
           static_cast<std::uint32_t>(p.b) << 16;
}

// The character in the T-pose seen at view angle `theta`, its draw list made with the region
// around the head (C x in [-40, 45], y in [180, 255]) filling the canvas.
struct HeadShot {
    HeadShot(const rig::Rig& rig, double theta)
        : model(CharacterModel::create(rig)),
          clip(retarget::testing::clipFrom({retarget::testing::tPose()})),
          binding(*retarget::bindClip(clip)) {
        EXPECT_TRUE(model) << model.error().message;
        if (!model) {
            return;
        }
        CharacterOptions o;
        o.retarget.exact = true;
        Character& c = character.emplace(*model, o);
        c.play(clip, binding);
        const auto pose = c.advance(0);
        EXPECT_TRUE(pose);
        const double yaw = kPi - theta;  // the skeleton faces +Z: theta = pi - camera yaw
        EXPECT_TRUE(
            c.update(pose->root + glm::dvec3(3.3 * std::sin(yaw), 0.5, 3.3 * std::cos(yaw))));
        EXPECT_NEAR(std::remainder(c.frame().theta - theta, 2 * kPi), 0, 1e-9);
        // C -> canvas px, then px -> clip; the list's transform is viewProjection * model.
        glm::mat4 cToPx(1.0f);
        cToPx[0][0] = 1.5f;
        cToPx[1][1] = -1.5f;
        cToPx[3][0] = 40 * 1.5f;
        cToPx[3][1] = 255 * 1.5f;
        const glm::mat4 vp = puppet::testing::pixelTransform(kW, kH) * cToPx *
                             glm::inverse(glm::mat4(c.modelMatrix()));
        list.clearColor = glm::vec4(0, 0, 0, 1);
        EXPECT_TRUE(c.appendTo(list, vp));
    }
    Result<CharacterModel> model;
    motion::Clip clip;
    retarget::ClipBinding binding;
    std::optional<Character> character;
    DrawList list;
};

// Renders the character seen at view angle `theta` in ID shading (HeadShot); then the head
// layer alone.
Counts render(puppet::testing::Canvas& canvas, const rig::Rig& rig, double theta, bool enclosed) {
    HeadShot shot(rig, theta);
    DrawList& list = shot.list;
    if (!enclosed) {
        for (auto& cmd : list.commands) {
            if (cmd.stencilWrite) {
                cmd.visible = false;
            }
            cmd.stencilTest = 0;
        }
    }
    EXPECT_TRUE(canvas.draw(list, render::Shading::Ids));
    std::vector<std::uint32_t> ids(kW * kH);
    for (int y = 0; y < kH; ++y) {
        for (int x = 0; x < kW; ++x) {
            ids[static_cast<std::size_t>(y * kW + x)] = idAt(canvas, x, y);
        }
    }
    // The head alone: its stencil-write command drawn as a visible quad.
    DrawList head = list;
    head.commands.clear();
    for (const auto& cmd : list.commands) {
        if (cmd.stencilWrite) {
            DrawCmd h = cmd;
            h.stencilWrite = 0;
            h.clearStencil = false;
            h.visible = true;
            h.id = kHeadId;
            head.commands.push_back(h);
        }
    }
    EXPECT_EQ(head.commands.size(), 1u);
    EXPECT_TRUE(canvas.draw(head, render::Shading::Ids));
    Counts n;
    for (int y = 0; y < kH; ++y) {
        for (int x = 0; x < kW; ++x) {
            const bool inHead = idAt(canvas, x, y) == kHeadId;
            const bool eye = ids[static_cast<std::size_t>(y * kW + x)] == kEyeId;
            n.head += inHead;
            n.eye += eye;
            n.eyeOutsideHead += eye && !inHead;
        }
    }
    return n;
}

TEST(EnclosureRender, EnclosedPartsStayInTheirAncestorAndHideOnTheBack) {
    PUPPET_REQUIRE_CANVAS(canvas, {kW, kH, 0});
    rig::Rig rig = testing::stickRig();
    for (auto& view : rig.views) {
        view.parts[1].keyRight[2][0] = 28;  // at 3 pi/2 the eye sticks out of the head
    }
    // Facing screen-right (front-facing side of the circle): eye visible and clipped.
    const Counts right = render(canvas, rig, 3 * kPi / 2 - 0.3, true);
    EXPECT_GT(right.head, 1000);
    EXPECT_GT(right.eye, 20);
    EXPECT_EQ(right.eyeOutsideHead, 0);
    // Without the stencil the same eye leaves the head: the test can see a failure.
    const Counts unclipped = render(canvas, rig, 3 * kPi / 2 - 0.3, false);
    EXPECT_GT(unclipped.eyeOutsideHead, 10);
    // Facing the camera: the eye is inside anyway; from the back it is hidden.
    const Counts front = render(canvas, rig, kPi, true);
    EXPECT_GT(front.eye, 50);
    EXPECT_EQ(front.eyeOutsideHead, 0);
    for (const double back : {0.2, kPi / 2 - 0.1, 3 * kPi / 2 + 0.1, 2 * kPi - 0.2}) {
        EXPECT_EQ(render(canvas, rig, back, true).eye, 0) << "theta " << back;
    }
}

TEST(EnclosureRender, ANestedEnclosedPartStaysInsideEveryAncestor) {
    // A pupil enclosed in the eye, the eye enclosed in the head; the eye pushed past the head's
    // edge carries the pupil with it. The pupil may show only where the eye is shown, so never
    // outside the head, although the eye's own quad reaches past it.
    PUPPET_REQUIRE_CANVAS(canvas, {kW, kH, 0});
    testing::StickOptions so;
    so.pupil = true;
    rig::Rig rig = testing::stickRig(so);
    for (auto& view : rig.views) {
        view.parts[1].keyRight[2][0] = 28;
    }
    HeadShot shot(rig, 3 * kPi / 2 - 0.3);
    ASSERT_TRUE(shot.character);
    const DrawList& list = shot.list;
    constexpr std::uint32_t kEyeQuadId = 3, kPupilId = 4;
    ASSERT_TRUE(canvas.draw(list, render::Shading::Ids));
    std::vector<std::uint32_t> ids(kW * kH);
    for (int y = 0; y < kH; ++y) {
        for (int x = 0; x < kW; ++x) {
            ids[static_cast<std::size_t>(y * kW + x)] = idAt(canvas, x, y);
        }
    }
    // The head (a masked group that is not drawn: its first reference, the one that writes 1)
    // and the eye's whole quad, each drawn alone and unclipped.
    const auto alone = [&](auto pick) {
        DrawList one = list;
        one.commands.clear();
        for (DrawCmd cmd : list.commands) {
            if (pick(cmd)) {
                cmd.stencilTest = cmd.stencilWrite = 0;
                cmd.clearStencil = false;
                cmd.id = kHeadId;
                one.commands.push_back(cmd);
                break;
            }
        }
        EXPECT_EQ(one.commands.size(), 1u);
        EXPECT_TRUE(canvas.draw(one, render::Shading::Ids));
        std::vector<bool> in(kW * kH);
        for (int y = 0; y < kH; ++y) {
            for (int x = 0; x < kW; ++x) {
                in[static_cast<std::size_t>(y * kW + x)] = idAt(canvas, x, y) == kHeadId;
            }
        }
        return in;
    };
    const auto head = alone([](const DrawCmd& cmd) { return cmd.stencilWrite == 1; });
    const auto eyeQuad = alone([](const DrawCmd& cmd) { return cmd.id == kEyeQuadId; });
    int pupil = 0, pupilOutsideHead = 0, eyeQuadOutsideHead = 0;
    for (std::size_t i = 0; i < ids.size(); ++i) {
        pupil += ids[i] == kPupilId;
        pupilOutsideHead += ids[i] == kPupilId && !head[i];
        eyeQuadOutsideHead += eyeQuad[i] && !head[i];
    }
    EXPECT_GT(eyeQuadOutsideHead, 10) << "the eye's quad reaches past the head";
    EXPECT_GT(pupil, 5);
    EXPECT_EQ(pupilOutsideHead, 0);
}

}  // namespace
}  // namespace puppet::scene
