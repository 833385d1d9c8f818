// solve() must not allocate once the scratch is reserved (spec 3.11: no allocation per frame).
// This program replaces malloc to count calls; it is built without sanitizers only.

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include <gtest/gtest.h>

#include <puppet/deform/Arap.hpp>

#include "GridMesh.hpp"

extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);

namespace {
std::atomic<bool> gCounting{false};
std::atomic<long> gAllocations{0};
}  // namespace

extern "C" void* malloc(std::size_t n) {
    if (gCounting.load(std::memory_order_relaxed)) {
        gAllocations.fetch_add(1, std::memory_order_relaxed);
    }
    return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t s) {
    if (gCounting.load(std::memory_order_relaxed)) {
        gAllocations.fetch_add(1, std::memory_order_relaxed);
    }
    return __libc_calloc(n, s);
}
extern "C" void* realloc(void* p, std::size_t n) {
    if (gCounting.load(std::memory_order_relaxed)) {
        gAllocations.fetch_add(1, std::memory_order_relaxed);
    }
    return __libc_realloc(p, n);
}

namespace puppet::deform {
namespace {

TEST(ArapAlloc, SolveAllocatesNothingAfterReserve) {
    const auto f = testing::stickFigure();
    auto data = precompute(f.mesh.rest, f.mesh.triangles, f.mesh.handles);
    ASSERT_TRUE(data);
    ArapScratch scratch;
    scratch.reserveFor(*data);
    std::vector<glm::dvec2> out(data->vertexCount());
    const auto t = testing::pose(f, 1.0, 0.5, 0.3, 0.2);
    // The counter itself works.
    gCounting = true;
    std::vector<int>* probe = new std::vector<int>(100);
    gCounting = false;
    delete probe;
    ASSERT_GT(gAllocations.load(), 0);
    gAllocations = 0;
    gCounting = true;
    bool ok = true;
    for (int k = 0; k < 10; ++k) {
        for (auto step : {ArapStep::Full, ArapStep::Similarity, ArapStep::Laplacian}) {
            ok = ok && solve(*data, t, scratch, out, step).has_value();
        }
    }
    gCounting = false;
    EXPECT_TRUE(ok);
    EXPECT_EQ(gAllocations.load(), 0);
}

}  // namespace
}  // namespace puppet::deform
