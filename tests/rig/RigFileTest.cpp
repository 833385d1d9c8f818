// The rig file (issue 5): the whole rig round-trips; truncated, damaged, hostile and
// future-version files are refused with an error, never a crash.

#include <cstring>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>

#include <puppet/base/BinaryIO.hpp>
#include <puppet/rig/Build.hpp>
#include <puppet/rig/RigFile.hpp>
#include <puppet/testing/ScratchDir.hpp>

#include "SyntheticFigure.hpp"

namespace puppet::rig {
namespace {

const Rig& synthetic() {
    static const Rig rig = [] {
        auto r = build(testing::figure());
        EXPECT_TRUE(r) << r.error().message;
        return r ? std::move(*r) : Rig{};
    }();
    return rig;
}

const std::vector<std::uint8_t>& syntheticFile() {
    static const std::vector<std::uint8_t> bytes = [] {
        auto b = encode(synthetic());
        EXPECT_TRUE(b);
        return b ? *b : std::vector<std::uint8_t>{};
    }();
    return bytes;
}

void expectSameView(const View& a, const View& b) {
    EXPECT_EQ(a.side, b.side);
    EXPECT_EQ(a.rootPx, b.rootPx);
    EXPECT_EQ(a.joints, b.joints);
    EXPECT_EQ(a.limbs, b.limbs);
    ASSERT_EQ(a.variants.size(), b.variants.size());
    for (std::size_t k = 0; k < a.variants.size(); ++k) {
        const auto &x = a.variants[k], &y = b.variants[k];
        EXPECT_EQ(x.feet, y.feet);
        EXPECT_EQ(x.textureFront, y.textureFront);
        EXPECT_EQ(x.textureBack, y.textureBack);
        EXPECT_EQ(x.mesh.rest, y.mesh.rest);
        EXPECT_EQ(x.mesh.uv, y.mesh.uv);
        EXPECT_EQ(x.mesh.triangles, y.mesh.triangles);
        EXPECT_EQ(x.mesh.handle, y.mesh.handle);
        EXPECT_EQ(x.mesh.triBone, y.mesh.triBone);
        EXPECT_EQ(x.mesh.triBoneDist, y.mesh.triBoneDist);
        EXPECT_EQ(x.mesh.triSeg, y.mesh.triSeg);
        EXPECT_EQ(x.handleVertices, y.handleVertices);
        EXPECT_EQ(x.handleJoint, y.handleJoint);
        EXPECT_TRUE(y.arap.valid());
        EXPECT_EQ(y.arap.vertexCount(), y.mesh.rest.size());
    }
    ASSERT_EQ(a.parts.size(), b.parts.size());
    for (std::size_t i = 0; i < a.parts.size(); ++i) {
        const auto &p = a.parts[i], &q = b.parts[i];
        EXPECT_EQ(p.partId, q.partId);
        EXPECT_EQ(p.parentLayer, q.parentLayer);
        EXPECT_EQ(p.maskedAncestor, q.maskedAncestor);
        EXPECT_EQ(p.enclosingSegment, q.enclosingSegment);
        EXPECT_EQ(p.texture, q.texture);
        EXPECT_EQ(p.box, q.box);
        EXPECT_EQ(p.anchor, q.anchor);
        EXPECT_EQ(p.effDir, q.effDir);
        EXPECT_EQ(p.mirrored, q.mirrored);
        EXPECT_EQ(p.translate, q.translate);
        EXPECT_EQ(p.enclosed, q.enclosed);
        EXPECT_EQ(p.hideOnBack, q.hideOnBack);
        EXPECT_EQ(p.drawn, q.drawn);
        EXPECT_EQ(p.depth, q.depth);
        EXPECT_EQ(p.keyLeft, q.keyLeft);
        EXPECT_EQ(p.keyRight, q.keyRight);
        EXPECT_EQ(p.attachSegment, q.attachSegment);
    }
}

TEST(RigFile, TheWholeRigRoundTrips) {
    const Rig& rig = synthetic();
    auto loaded = decode(syntheticFile());
    ASSERT_TRUE(loaded) << loaded.error().message;
    EXPECT_EQ(loaded->name, rig.name);
    ASSERT_EQ(loaded->segments.size(), 2u);
    EXPECT_EQ(loaded->segments[0].id, testing::kHeadId);
    EXPECT_TRUE(loaded->segmentWithin(testing::kHeadId, testing::kHeadId));
    EXPECT_FALSE(loaded->segmentWithin(testing::kHeadId, testing::kBodyId));
    EXPECT_EQ(loaded->imageSize, rig.imageSize);
    EXPECT_EQ(loaded->rootPx, rig.rootPx);
    EXPECT_EQ(loaded->heightPx, rig.heightPx);
    EXPECT_EQ(loaded->legLengthPx, rig.legLengthPx);
    EXPECT_EQ(loaded->background, rig.background);
    EXPECT_EQ(loaded->viewsShared, rig.viewsShared);
    ASSERT_EQ(loaded->textures.size(), rig.textures.size());
    for (std::size_t t = 0; t < rig.textures.size(); ++t) {
        EXPECT_EQ(loaded->textures[t].origin, rig.textures[t].origin);
        ASSERT_EQ(loaded->textures[t].rgba.size(), rig.textures[t].rgba.size());
        EXPECT_EQ(cv::norm(loaded->textures[t].rgba, rig.textures[t].rgba, cv::NORM_INF), 0);
    }
    for (std::size_t v = 0; v < 2; ++v) {
        expectSameView(rig.views[v], loaded->views[v]);
    }
    // The recomputed factorization deforms exactly as the built one.
    const auto& a = rig.views[1].variants[1];
    const auto& b = loaded->views[1].variants[1];
    std::vector<glm::dvec2> targets;
    for (auto h : a.handleVertices) {
        targets.push_back(a.mesh.rest[h] * 1.1 + glm::dvec2(3, -2));
    }
    deform::ArapScratch s;
    s.reserveFor(a.arap);
    std::vector<glm::dvec2> outA(a.mesh.rest.size()), outB(outA.size());
    ASSERT_TRUE(deform::solve(a.arap, targets, s, outA));
    ASSERT_TRUE(deform::solve(b.arap, targets, s, outB));
    EXPECT_EQ(outA, outB);
}

TEST(RigFile, SharedViewsStayShared) {
    testing::Options o;
    o.headCue = false;
    o.parts = false;
    auto rig = build(testing::figure(o));
    ASSERT_TRUE(rig);
    auto bytes = encode(*rig);
    ASSERT_TRUE(bytes);
    auto loaded = decode(*bytes);
    ASSERT_TRUE(loaded) << loaded.error().message;
    EXPECT_TRUE(loaded->viewsShared);
    EXPECT_EQ(loaded->views[1].side, Dir::Right);
    EXPECT_EQ(&loaded->views[0].variants[0].arap.factors(),
              &loaded->views[1].variants[0].arap.factors());
    expectSameView(rig->views[0], loaded->views[0]);
}

TEST(RigFile, SavesAndLoadsFilesAndNamesMissingOnes) {
    const puppet::testing::ScratchDir dir("puppet-rig-file-test");
    ASSERT_TRUE(save(synthetic(), dir / "a.rig"));
    auto loaded = load(dir / "a.rig");
    ASSERT_TRUE(loaded) << loaded.error().message;
    EXPECT_EQ(loaded->views[0].variants.size(), 2u);
    auto missing = load(dir / "missing.rig");
    ASSERT_FALSE(missing);
    EXPECT_EQ(missing.error().code, Errc::NotFound);
}

TEST(RigFile, AMeshLargerThanTheReaderTakesIsNotWritten) {
    // The reader takes 50000 vertices a mesh (where the triangulator stops); a writer that
    // wrote more would leave a file that no kiosk loads.
    Rig big = synthetic();
    auto& rest = big.views[1].variants[0].mesh.rest;
    rest.resize(50000, rest.back());
    big.views[1].variants[0].mesh.uv.resize(rest.size());
    EXPECT_TRUE(encode(big));
    rest.push_back(rest.back());
    big.views[1].variants[0].mesh.uv.resize(rest.size());
    const auto refused = encode(big);
    ASSERT_FALSE(refused);
    EXPECT_EQ(refused.error().code, Errc::TooLarge);
    EXPECT_NE(refused.error().message.find("50001 vertices"), std::string::npos)
        << refused.error().message;
}

TEST(RigFile, TexturesLargerThanTheReaderTakesAreNotWritten) {
    // The reader takes 64 Mpx of textures in all; a rig of a drawing larger than that (char1
    // scaled 12 times) was written, then refused on loading: the gallery lost it.
    Rig big = synthetic();
    Texture page;
    page.rgba = cv::Mat4b(8192, 8192, cv::Vec4b(255, 255, 255, 255));  // exactly 64 Mpx
    const auto room = std::uint64_t{64} << 20;
    std::uint64_t have = 0;
    for (const auto& t : big.textures) {
        have += static_cast<std::uint64_t>(t.rgba.total());
    }
    ASSERT_LT(have, room);
    big.textures.push_back(page);
    const auto refused = encode(big);
    ASSERT_FALSE(refused);
    EXPECT_EQ(refused.error().code, Errc::TooLarge);
    EXPECT_NE(refused.error().message.find("64"), std::string::npos) << refused.error().message;
    // One side over the reader's 16384 px, few pixels: refused too.
    big.textures.back().rgba = cv::Mat4b(2, 16385, cv::Vec4b(255, 255, 255, 255));
    const auto wide = encode(big);
    ASSERT_FALSE(wide);
    EXPECT_EQ(wide.error().code, Errc::TooLarge);
    // A small texture placed farther off the drawing than the reader takes: not written.
    big.textures.back().rgba = cv::Mat4b(2, 2, cv::Vec4b(255, 255, 255, 255));
    big.textures.back().origin = {-20000, 0};
    const auto far = encode(big);
    ASSERT_FALSE(far);
    EXPECT_NE(far.error().message.find("-20000"), std::string::npos) << far.error().message;
}

TEST(RigFile, EveryTruncationIsRefused) {
    const auto& file = syntheticFile();
    ASSERT_GT(file.size(), 1000u);
    for (std::size_t n = 0; n < file.size(); n += (n < 600 ? 1 : 997)) {
        auto r = decode(std::span(file).first(n));
        EXPECT_FALSE(r) << "a file cut to " << n << " bytes was accepted";
    }
}

TEST(RigFile, DamageFutureVersionsAndOtherFilesAreRefusedClearly) {
    auto file = syntheticFile();
    auto flipped = file;
    flipped[file.size() / 2] ^= 0x10;
    auto r = decode(flipped);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, Errc::Corrupt);
    EXPECT_NE(r.error().message.find("checksum"), std::string::npos);
    // A future version, correctly sealed.
    const std::span<const std::uint8_t> payload(file.data() + bin::kHeaderSize,
                                                file.size() - bin::kHeaderSize);
    auto future = decode(bin::seal(kRigMagic, kRigFileVersion + 1, payload));
    ASSERT_FALSE(future);
    EXPECT_EQ(future.error().code, Errc::Unsupported);
    auto other = decode(bin::seal("PUPCLIP", 1, payload));
    ASSERT_FALSE(other);
    EXPECT_EQ(other.error().code, Errc::ParseError);
}

TEST(RigFile, DamagedPayloadsWithValidChecksumsNeverCrashTheLoader) {
    const auto& file = syntheticFile();
    const std::vector<std::uint8_t> payload(file.begin() + bin::kHeaderSize, file.end());
    std::mt19937 rng(11);
    int refused = 0;
    // The first bytes are counts, sizes and indices: damage them, then anywhere.
    for (int k = 0; k < 160; ++k) {
        auto p = payload;
        const std::size_t at =
            k < 100 ? static_cast<std::size_t>(k)
                    : std::uniform_int_distribution<std::size_t>(0, p.size() - 1)(rng);
        p[at] = static_cast<std::uint8_t>(std::uniform_int_distribution<int>(0, 255)(rng));
        auto r = decode(bin::seal(kRigMagic, kRigFileVersion, p));
        refused += !r;
        if (!r) {
            EXPECT_FALSE(r.error().message.empty());
        }
    }
    EXPECT_GT(refused, 40);
    // A hostile count: 2^60 textures.
    auto p = payload;
    const std::size_t countAt =
        8 + synthetic().name.size() + 8 + 8 * synthetic().segments.size() + 4 + 4 + 8 * 4 + 4 + 1;
    const std::uint64_t huge = 1ull << 60;
    std::memcpy(p.data() + countAt, &huge, sizeof(huge));
    auto r = decode(bin::seal(kRigMagic, kRigFileVersion, p));
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("textures"), std::string::npos) << r.error().message;
    // A first texture said to be 16384 x 16384 (1 GiB decoded): refused before decoding.
    p = payload;
    const std::int32_t side = 16384;
    std::memcpy(p.data() + countAt + 8 + 8, &side, sizeof(side));
    std::memcpy(p.data() + countAt + 8 + 12, &side, sizeof(side));
    r = decode(bin::seal(kRigMagic, kRigFileVersion, p));
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("Mpx"), std::string::npos) << r.error().message;
    // A first texture at x = INT_MIN (std::abs of it overflowed to INT_MIN, which passed the
    // bound, and its quads were drawn 2^31 px away) or at y = 16385: refused.
    for (const auto& [at, value] : {std::pair<std::size_t, std::int32_t>{8, INT32_MIN},
                                    std::pair<std::size_t, std::int32_t>{12, 16385}}) {
        p = payload;
        std::memcpy(p.data() + countAt + 8 + at - 8, &value, sizeof(value));
        r = decode(bin::seal(kRigMagic, kRigFileVersion, p));
        ASSERT_FALSE(r) << value;
        EXPECT_NE(r.error().message.find(std::to_string(value)), std::string::npos)
            << r.error().message;
    }
}

TEST(RigFile, GeometryFarOffOrNotPlanarIsNeitherWrittenNorRead) {
    // Each of these loaded before (finite numbers all) and then hung the loader for minutes or
    // drew non-finite vertices every frame; the writer refuses what the reader would.
    const auto refusedWith = [](const Rig& rig, const std::string& why) {
        const auto r = encode(rig);
        ASSERT_FALSE(r) << why;
        EXPECT_NE(r.error().message.find(why), std::string::npos) << r.error().message;
    };
    ASSERT_TRUE(encode(synthetic()));
    {
        Rig r = synthetic();
        r.views[0].joints[static_cast<std::size_t>(Joint::LeftHand)] = {1e200, 1e200};
        refusedWith(r, "joint left_hand is far off the drawing");
    }
    {
        Rig r = synthetic();
        r.heightPx = 1e-300;
        refusedWith(r, "height");
    }
    {
        Rig r = synthetic();
        ASSERT_FALSE(r.views[1].parts.empty());
        r.views[1].parts[0].keyLeft[0][0] = 1e300;
        refusedWith(r, "keyview is not an affine transform near its drawing");
    }
    {
        Rig r = synthetic();
        r.views[0].variants[0].mesh.triSeg[0] = 12345;
        refusedWith(r, "names segment 12345");
    }
    {
        Rig r = synthetic();
        ASSERT_GE(r.segments.size(), 2u);
        r.segments[1].id = r.segments[0].id;
        refusedWith(r, "same id");
    }
    {
        // Triangles joining arbitrary vertices of the mesh: every one has an area, but the mesh
        // is no planar region (factorizing 4000 such vertices took 66 s).
        Rig r = synthetic();
        Mesh& m = r.views[0].variants[0].mesh;
        std::mt19937 rng(3);
        std::uniform_int_distribution<std::uint32_t> pick(
            0, static_cast<std::uint32_t>(m.rest.size() - 1));
        for (auto& t : m.triangles) {
            t = {pick(rng), pick(rng), pick(rng)};
        }
        refusedWith(r, "not planar");
    }
    {
        // One triangle turned over: a fold.
        Rig r = synthetic();
        auto& t = r.views[0].variants[0].mesh.triangles[5];
        std::swap(t[1], t[2]);
        refusedWith(r, "do not all turn the same way");
    }
    // The reader runs the same checks: a height of 1e-300 px patched into a sound file (the
    // checksum made anew) is refused, not loaded.
    auto payload = std::vector<std::uint8_t>(syntheticFile().begin() + bin::kHeaderSize,
                                             syntheticFile().end());
    const std::size_t heightAt =
        8 + synthetic().name.size() + 8 + 8 * synthetic().segments.size() + 4 + 4 + 16;
    double height = 0;
    std::memcpy(&height, payload.data() + heightAt, sizeof height);
    ASSERT_EQ(height, synthetic().heightPx) << "the offset is the height's";
    const double tiny = 1e-300;
    std::memcpy(payload.data() + heightAt, &tiny, sizeof tiny);
    const auto loaded = decode(bin::seal(kRigMagic, kRigFileVersion, payload));
    ASSERT_FALSE(loaded);
    EXPECT_EQ(loaded.error().code, Errc::Corrupt);
    EXPECT_NE(loaded.error().message.find("height"), std::string::npos) << loaded.error().message;
}

}  // namespace
}  // namespace puppet::rig
