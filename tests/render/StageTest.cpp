#include <cmath>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <puppet/scene/Stage.hpp>
#include <puppet/testing/Allocations.hpp>

namespace puppet::scene {
namespace {

// A flat card standing at `root`, facing the camera, drawn as one quad with DrawCmd::id = id.
class CardActor : public Actor {
public:
    CardActor(glm::dvec3 root, std::uint32_t id) : root_(root), id_(id) {
        pixels_.assign(16, 255);
        ref_ = {newTextureKeys(), pixels_.data(), 2, 2, 8};
    }
    Result<ActorPose> advance(double seconds) override {
        if (failAt_ >= 0 && seconds >= failAt_) {
            return fail(Errc::InvalidArgument, "card broke");
        }
        ActorPose p;
        p.root = root_ + velocity_ * seconds;
        p.lift = lift_;
        return p;
    }
    Status append(const FrameContext& frame, DrawList& out) override {
        seen_ = frame;
        ++appends_;
        const auto t = out.addTexture(ref_);
        if (breakAppend_) {  // part way through: a texture and two vertices are in
            out.vertices.insert(out.vertices.end(), {{0, 0, 0, 0}, {1, 1, 1, 1}});
            return fail(Errc::Internal, "card could not draw");
        }
        glm::mat4 model(1.0f);
        model[3] = glm::vec4(glm::vec3(root_), 1.0f);
        const auto xf = out.addTransform(frame.viewProjection * model);
        const auto base = static_cast<std::uint32_t>(out.vertices.size());
        out.vertices.insert(out.vertices.end(),
                            {{-0.3f, 0, 0, 1}, {0.3f, 0, 1, 1}, {0.3f, 1, 1, 0}, {-0.3f, 1, 0, 0}});
        DrawCmd cmd;
        cmd.texture = t;
        cmd.transform = xf;
        cmd.firstIndex = static_cast<std::uint32_t>(out.indices.size());
        cmd.indexCount = 6;
        cmd.id = id_;
        for (std::uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) {
            out.indices.push_back(base + i);
        }
        out.commands.push_back(cmd);
        return {};
    }
    const StoryPage* storyPage() const override { return page_ ? &*page_ : nullptr; }

    glm::dvec3 root_;
    glm::dvec3 velocity_{0.0};
    double lift_ = 0;
    double failAt_ = -1;
    bool breakAppend_ = false;
    std::uint32_t id_;
    std::vector<std::uint8_t> pixels_;
    TextureRef ref_;
    std::optional<StoryPage> page_;
    FrameContext seen_;
    int appends_ = 0;
};

std::vector<std::uint32_t> actorIds(const DrawList& list) {
    std::vector<std::uint32_t> ids;
    for (const DrawCmd& c : list.commands) {
        if (c.id != 0) {
            ids.push_back(c.id);
        }
    }
    return ids;
}

StageOptions stageWith(const char* camera) {
    StageOptions o;
    o.camera = *parseCameraSpec(camera);
    return o;
}

TEST(Stage, DrawsCharactersFarToNearForTheCamera) {
    CardActor near({0.2, 0, 1.0}, 1), far({-0.2, 0, -1.0}, 2);
    Stage front(stageWith("yaw=0"));
    front.add(near);
    front.add(far);
    DrawList list;
    ASSERT_TRUE(front.frame(0, 640, 480, list));
    EXPECT_EQ(actorIds(list), (std::vector<std::uint32_t>{2, 1}));
    EXPECT_TRUE(validate(list));
    Stage back(stageWith("yaw=180"));
    back.add(near);
    back.add(far);
    ASSERT_TRUE(back.frame(0, 640, 480, list));
    EXPECT_EQ(actorIds(list), (std::vector<std::uint32_t>{1, 2})) << "seen from behind";
}

TEST(Stage, GivesActorsTheCameraAndItsViewProjection) {
    CardActor a({0, 0, 0}, 1);
    Stage stage(stageWith("yaw=30,pitch=10"));
    stage.add(a);
    DrawList list;
    ASSERT_TRUE(stage.frame(1.5, 800, 400, list));
    EXPECT_DOUBLE_EQ(a.seen_.seconds, 1.5);
    EXPECT_EQ(a.seen_.width, 800);
    EXPECT_EQ(a.seen_.mode, StageMode::Stage);
    const glm::mat4 expected(stage.camera().viewProjection(2.0));
    for (int c = 0; c < 4; ++c) {
        for (int r = 0; r < 4; ++r) {
            EXPECT_FLOAT_EQ(a.seen_.viewProjection[c][r], expected[c][r]);
        }
    }
    EXPECT_NEAR(glm::length(a.seen_.camera.position - a.seen_.camera.target),
                stage.options().camera.base.distance, 1e-9);
}

TEST(Stage, StageModeDrawsBackdropFloorAndOneShadowPerCharacterBeneathThem) {
    CardActor a({-0.5, 0, 0}, 1), b({0.5, 0, 0}, 2);
    Stage stage(stageWith("yaw=0"));
    stage.add(a);
    stage.add(b);
    DrawList list;
    ASSERT_TRUE(stage.frame(0, 640, 480, list));
    ASSERT_EQ(list.commands.size(), 2u + 2u + 2u);
    for (std::size_t i = 0; i < 4; ++i) {
        EXPECT_EQ(list.commands[i].id, 0u) << "stage layers come before every character";
    }
    EXPECT_TRUE(list.textures[list.commands[1].texture].repeat) << "the floor tiles";
    EXPECT_EQ(list.commands[2].tint, glm::vec4(0, 0, 0, 1)) << "shadows are black";
    EXPECT_GT(list.commands[2].opacity, 0.2f);
    EXPECT_EQ(list.clearColor.a, 1.0f);
}

TEST(Stage, ShadowFadesAsTheCharacterLeavesTheFloor) {
    CardActor a({0, 0, 0}, 1);
    Stage stage(stageWith("yaw=0"));
    stage.add(a);
    DrawList list;
    ASSERT_TRUE(stage.frame(0, 640, 480, list));
    const float grounded = list.commands[2].opacity;
    a.lift_ = 0.3;
    ASSERT_TRUE(stage.frame(0, 640, 480, list));
    EXPECT_LT(list.commands[2].opacity, grounded);
    EXPECT_GT(list.commands[2].opacity, 0.0f);
    a.lift_ = 2.0;
    ASSERT_TRUE(stage.frame(0, 640, 480, list));
    EXPECT_EQ(list.commands.size(), 3u) << "no shadow when high in the air";
}

TEST(Stage, TransparentModeDrawsOnlyTheCharacters) {
    CardActor a({0, 0, 0}, 1);
    StageOptions o = stageWith("yaw=0");
    o.transparent = true;
    Stage stage(o);
    stage.add(a);
    DrawList list;
    ASSERT_TRUE(stage.frame(0, 320, 240, list));
    EXPECT_EQ(list.commands.size(), 1u);
    EXPECT_EQ(list.clearColor.a, 0.0f);
}

TEST(Stage, StoryModeFramesThePageWithAFixedOrthographicCamera) {
    CardActor a({0, 0, 0}, 1);
    Stage stage([] {
        StageOptions o;
        o.mode = StageMode::Story;
        return o;
    }());
    stage.add(a);
    DrawList list;
    const auto st = stage.frame(0, 640, 480, list);
    ASSERT_FALSE(st) << "no page";
    EXPECT_NE(st.error().message.find("page"), std::string::npos);

    std::vector<std::uint8_t> page(4 * 4 * 4, 200);
    a.page_ = StoryPage{{newTextureKeys(), page.data(), 4, 4, 16}, {-1.0, -0.2}, {1.0, 1.3}};
    ASSERT_TRUE(stage.frame(0, 640, 480, list));
    ASSERT_EQ(list.commands.size(), 2u);
    EXPECT_EQ(list.commands[0].id, 0u) << "the page first";
    EXPECT_EQ(list.commands[1].id, 1u);
    const Camera& cam = stage.camera();
    EXPECT_GT(cam.orthoHeight, 0);
    // Page 2 m x 1.5 m in a 4:3 viewport: exactly fills it.
    const glm::dmat4 vp = cam.viewProjection(640.0 / 480.0);
    const glm::dvec4 corner = vp * glm::dvec4(1.0, 1.3, 0.0, 1.0);
    EXPECT_NEAR(corner.x / corner.w, 1.0, 1e-9);
    EXPECT_NEAR(corner.y / corner.w, 1.0, 1e-9);
    const Camera before = cam;
    a.velocity_ = {1, 0, 0};
    ASSERT_TRUE(stage.frame(3.0, 640, 480, list));
    EXPECT_EQ(stage.camera().position, before.position) << "the story camera never moves";
}

TEST(Stage, FollowCameraEasesTowardTheCharacters) {
    CardActor a({0, 0, 0}, 1);
    a.velocity_ = {1.0, 0, 0};
    StageOptions o = stageWith("follow=1");
    Stage stage(o);
    stage.add(a);
    DrawList list;
    ASSERT_TRUE(stage.frame(0, 320, 240, list));
    EXPECT_NEAR(stage.camera().target.x, 0.0, 1e-12);
    double prev = 0;
    for (int i = 1; i <= 60; ++i) {
        ASSERT_TRUE(stage.frame(i / 30.0, 320, 240, list));
        const double x = stage.camera().target.x;
        EXPECT_GT(x, prev) << "moves along";
        EXPECT_LT(x, i / 30.0) << "behind the character: smoothed";
        prev = x;
    }
    EXPECT_GT(prev, 1.0);
}

TEST(Stage, ActorFailuresStopTheFrameWithTheirMessage) {
    CardActor a({0, 0, 0}, 1);
    a.failAt_ = 1.0;
    Stage stage(stageWith(""));
    stage.add(a);
    DrawList list;
    EXPECT_TRUE(stage.frame(0.5, 320, 240, list));
    const auto st = stage.frame(1.0, 320, 240, list);
    ASSERT_FALSE(st);
    EXPECT_EQ(st.error().message, "card broke");
    EXPECT_FALSE(stage.frame(1.0, 0, 240, list));
}

TEST(Stage, AKioskStageLeavesFailingActorsOutAndSaysWhy) {
    CardActor a({0, 0, 0}, 1), b({1, 0, 0}, 2), c({-1, 0, 0}, 3);
    StageOptions o = stageWith("");
    o.skipFailingActors = true;
    Stage stage(o);
    stage.add(a);
    stage.add(b);
    stage.add(c);
    DrawList list;
    ASSERT_TRUE(stage.frame(0.5, 320, 240, list));
    EXPECT_TRUE(stage.failures().empty());
    EXPECT_EQ(list.commands.size(), 2u + 3u + 3u) << "backdrop, floor, 3 shadows, 3 cards";

    a.failAt_ = 1.0;        // advance() fails
    c.breakAppend_ = true;  // append() fails after adding some of its data
    ASSERT_TRUE(stage.frame(1.0, 320, 240, list)) << "the stage itself is fine";
    EXPECT_EQ(actorIds(list), std::vector<std::uint32_t>{2});
    ASSERT_EQ(stage.failures().size(), 2u);
    EXPECT_EQ(stage.failures()[0].actor, &a);
    EXPECT_EQ(stage.failures()[0].error.message, "card broke");
    EXPECT_EQ(stage.failures()[1].actor, &c);
    EXPECT_EQ(stage.failures()[1].error.message, "card could not draw");
    EXPECT_TRUE(validate(list)) << "c's partial vertices and texture were undone";
    EXPECT_EQ(list.textures.size(), 4u) << "backdrop, floor, shadow and b's card";
    EXPECT_EQ(list.vertices.size() % 4, 0u) << "only whole quads";
    std::size_t visible = 0;
    for (const DrawCmd& cmd : list.commands) {
        visible += cmd.visible ? 1u : 0u;
    }
    EXPECT_EQ(visible, 2u + 1u + 1u)
        << "backdrop, floor, b's shadow (a has no pose, c's is hidden with it) and b's card";

    a.failAt_ = -1;
    c.breakAppend_ = false;
    ASSERT_TRUE(stage.frame(1.5, 320, 240, list));
    EXPECT_TRUE(stage.failures().empty()) << "failures are the last frame's";
    EXPECT_EQ(actorIds(list).size(), 3u);
}

TEST(Stage, ANewCameraKeepsTheStageTexturesAndItsActors) {
    CardActor a({0, 0, 0}, 1);
    Stage stage(stageWith("yaw=0"));
    stage.add(a);
    DrawList list;
    ASSERT_TRUE(stage.frame(0, 320, 240, list));
    std::vector<std::uint64_t> keys;
    for (const TextureRef& t : list.textures) {
        keys.push_back(t.key);
    }
    const glm::dvec3 before = stage.camera().position - stage.camera().target;
    stage.setCamera(*parseCameraSpec("yaw=90"));
    ASSERT_TRUE(stage.frame(1.0 / 60, 320, 240, list));
    std::vector<std::uint64_t> after;
    for (const TextureRef& t : list.textures) {
        after.push_back(t.key);
    }
    EXPECT_EQ(after, keys) << "the same backdrop, floor and shadow textures: nothing re-uploaded";
    const glm::dvec3 now = stage.camera().position - stage.camera().target;
    EXPECT_NEAR(now.y, before.y, 1e-9) << "the same height";
    EXPECT_NEAR(now.x * before.x + now.z * before.z, 0.0, 1e-9) << "a quarter turn";
    EXPECT_NEAR(std::hypot(now.x, now.z), std::hypot(before.x, before.z), 1e-9);
    EXPECT_EQ(actorIds(list), std::vector<std::uint32_t>{1});
}

TEST(Stage, RemovedActorsAreNotDrawn) {
    CardActor a({0, 0, 0}, 1), b({1, 0, 0}, 2);
    Stage stage(stageWith(""));
    stage.add(a);
    stage.add(b);
    stage.remove(a);
    DrawList list;
    ASSERT_TRUE(stage.frame(0, 320, 240, list));
    EXPECT_EQ(actorIds(list), std::vector<std::uint32_t>{2});
    EXPECT_EQ(a.appends_, 0);
}

TEST(Stage, SpotsSpreadCharactersAcrossTheFloor) {
    EXPECT_EQ(Stage::spot(0, 1), glm::dvec3(0.0));
    for (std::size_t n = 2; n <= 8; ++n) {
        for (std::size_t i = 1; i < n; ++i) {
            EXPECT_GT(glm::distance(Stage::spot(i, n), Stage::spot(i - 1, n)), 1.0);
            EXPECT_EQ(Stage::spot(i, n).y, 0.0);
        }
    }
}

TEST(Stage, FrameAllocatesNothingOnceWarm) {
    std::vector<std::unique_ptr<CardActor>> actors;
    Stage stage(stageWith("orbit=6,follow=1"));
    for (std::size_t i = 0; i < 8; ++i) {
        actors.push_back(
            std::make_unique<CardActor>(Stage::spot(i, 8), static_cast<std::uint32_t>(i + 1)));
        stage.add(*actors.back());
    }
    DrawList list;
    ASSERT_TRUE(stage.frame(0, 1920, 1080, list));
    std::size_t allocations = 0;
    {
        testing::CountAllocations count;
        for (int f = 1; f < 30; ++f) {
            ASSERT_TRUE(stage.frame(f / 30.0, 1920, 1080, list));
        }
        allocations = count.count();
    }
    EXPECT_EQ(allocations, 0u);
}

}  // namespace
}  // namespace puppet::scene
