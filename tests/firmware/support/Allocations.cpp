#include "Allocations.hpp"

#include <atomic>
#include <cstdlib>
#include <new>
#include <thread>

namespace {

std::atomic<std::size_t> gCount{0};
std::atomic<bool> gOn{false};
std::atomic<std::thread::id> gThread{};

void* allocate(std::size_t n) {
    if (gOn.load(std::memory_order_relaxed) && gThread.load() == std::this_thread::get_id()) {
        gCount.fetch_add(1, std::memory_order_relaxed);
    }
    void* p = std::malloc(n == 0 ? 1 : n);
    if (p == nullptr) {
        throw std::bad_alloc();
    }
    return p;
}

}  // namespace

void* operator new(std::size_t n) {
    return allocate(n);
}
void* operator new[](std::size_t n) {
    return allocate(n);
}
void operator delete(void* p) noexcept {
    std::free(p);
}
void operator delete[](void* p) noexcept {
    std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
    std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
    std::free(p);
}

namespace puppet::testing {

void countThisThread() {
    gThread.store(std::this_thread::get_id());
    gCount.store(0);
    gOn.store(true);
}
void stopCounting() {
    gOn.store(false);
}
std::size_t countedAllocations() {
    return gCount.load();
}

}  // namespace puppet::testing
