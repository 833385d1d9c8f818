#include <atomic>
#include <cstdlib>
#include <execinfo.h>
#include <new>
#include <thread>
#include <unistd.h>

#include <puppet/testing/Allocations.hpp>

namespace {

std::atomic<std::size_t> gCount{0};
std::atomic<bool> gOn{false};
std::atomic<std::thread::id> gThread{};
const bool gTrace = std::getenv("PUPPET_ALLOC_TRACE") != nullptr;
thread_local bool tTracing = false;

void* allocate(std::size_t n) {
    if (gOn.load(std::memory_order_relaxed) && gThread.load() == std::this_thread::get_id()) {
        gCount.fetch_add(1, std::memory_order_relaxed);
        if (gTrace && !tTracing) {
            tTracing = true;
            void* frames[24];
            const int depth = backtrace(frames, 24);
            static constexpr char kHead[] = "-- counted allocation:\n";
            (void)!write(STDERR_FILENO, kHead, sizeof kHead - 1);
            backtrace_symbols_fd(frames, depth, STDERR_FILENO);
            tTracing = false;
        }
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
