#include <cmath>
#include <set>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <puppet/scene/DrawList.hpp>

namespace puppet::scene {
namespace {

DrawList oneQuad(const std::vector<std::uint8_t>& px) {
    DrawList list;
    list.addTexture({newTextureKeys(), px.data(), 2, 2, 8});
    list.addTransform(glm::mat4(1.0f));
    list.vertices = {{0, 0, 0, 0}, {1, 0, 1, 0}, {1, 1, 1, 1}, {0, 1, 0, 1}};
    list.indices = {0, 1, 2, 0, 2, 3};
    DrawCmd cmd;
    cmd.indexCount = 6;
    list.commands.push_back(cmd);
    return list;
}

TEST(DrawList, ValidListPasses) {
    const std::vector<std::uint8_t> px(16, 255);
    EXPECT_TRUE(validate(oneQuad(px)));
    EXPECT_TRUE(validate(DrawList{})) << "an empty frame is valid";
}

TEST(DrawList, ValidateNamesEachBrokenField) {
    const std::vector<std::uint8_t> px(16, 255);
    struct Case {
        const char* what;
        void (*breakIt)(DrawList&);
        const char* message;
    };
    const Case cases[] = {
        {"texture index", [](DrawList& l) { l.commands[0].texture = 1; }, "texture 1 of 1"},
        {"transform index", [](DrawList& l) { l.commands[0].transform = 3; }, "transform 3"},
        {"index range", [](DrawList& l) { l.commands[0].firstIndex = 3; }, "beyond 6"},
        {"triangles", [](DrawList& l) { l.commands[0].indexCount = 4; }, "multiple of 3"},
        {"vertex index", [](DrawList& l) { l.indices[4] = 4; }, "vertex 4 of 4"},
        {"key", [](DrawList& l) { l.textures[0].key = 0; }, "key is 0"},
        {"pixels", [](DrawList& l) { l.textures[0].pixels = nullptr; }, "no pixels"},
        {"size", [](DrawList& l) { l.textures[0].width = 0; }, "outside 1..16384"},
        {"stride", [](DrawList& l) { l.textures[0].stride = 4; }, "stride 4"},
        {"opacity", [](DrawList& l) { l.commands[0].opacity = std::nanf(""); }, "opacity"},
        {"tint", [](DrawList& l) { l.commands[0].tint.g = INFINITY; }, "tint is not finite"},
        {"vertex", [](DrawList& l) { l.vertices[2].y = std::nanf(""); }, "vertex 2 is not"},
        {"uv", [](DrawList& l) { l.vertices[1].u = std::nanf(""); }, "vertex 1 is not"},
        {"matrix", [](DrawList& l) { l.transforms[0][3][0] = std::nanf(""); },
         "transform 0 is not"},
        {"clear", [](DrawList& l) { l.clearColor.a = std::nanf(""); }, "clear colour"},
    };
    for (const Case& c : cases) {
        DrawList list = oneQuad(px);
        c.breakIt(list);
        const auto st = validate(list);
        ASSERT_FALSE(st) << c.what;
        EXPECT_NE(st.error().message.find(c.message), std::string::npos)
            << c.what << ": " << st.error().message;
    }
}

TEST(DrawList, TextureKeysAreUniqueAcrossThreads) {
    std::vector<std::uint64_t> keys[4];
    std::vector<std::thread> threads;
    for (auto& k : keys) {
        threads.emplace_back([&k] {
            for (int i = 0; i < 1000; ++i) {
                k.push_back(newTextureKeys(3));
            }
        });
    }
    for (auto& t : threads) {
        t.join();
    }
    std::set<std::uint64_t> all;
    for (const auto& k : keys) {
        for (std::uint64_t base : k) {
            EXPECT_NE(base, 0u);
            for (std::uint64_t j = 0; j < 3; ++j) {
                EXPECT_TRUE(all.insert(base + j).second) << "key reused";
            }
        }
    }
}

TEST(DrawList, AddTextureSharesByKeyAndClearKeepsCapacity) {
    const std::vector<std::uint8_t> px(16, 255);
    DrawList list = oneQuad(px);
    const TextureRef again = list.textures[0];
    EXPECT_EQ(list.addTexture(again), 0u);
    TextureRef other = again;
    other.key = newTextureKeys();
    EXPECT_EQ(list.addTexture(other), 1u);
    const auto capacity = list.indices.capacity();
    list.clear();
    EXPECT_TRUE(list.commands.empty());
    EXPECT_EQ(list.indices.capacity(), capacity);
}

}  // namespace
}  // namespace puppet::scene
