#include "AllocationCounter.hpp"

#include <atomic>
#include <cstdlib>
#include <new>

namespace {

std::atomic<std::size_t> allocations{0};
std::atomic<int> counting{0};

void* allocate(std::size_t n) {
    if (counting.load(std::memory_order_relaxed) > 0) {
        allocations.fetch_add(1, std::memory_order_relaxed);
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

std::size_t allocationCount() {
    return allocations.load();
}

CountAllocations::CountAllocations() : start_(allocations.load()) {
    counting.fetch_add(1);
}
CountAllocations::~CountAllocations() {
    counting.fetch_sub(1);
}
std::size_t CountAllocations::count() const {
    return allocations.load() - start_;
}

}  // namespace puppet::testing
