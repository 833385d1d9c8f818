#pragma once

// Counts global operator new calls made by one thread (tests of "no allocation per frame").
// Linking puppet::testalloc replaces operator new for the whole test program; only the thread
// that is counting is counted (a renderer's or a decoder's own threads are not its frame loop).
// PUPPET_ALLOC_TRACE=1 prints each counted allocation's call stack to stderr (resolve it with
// `addr2line -f -C -e THE_TEST`): where a frame allocates, not only that it does.

#include <cstddef>

namespace puppet::testing {

// Starts counting the calling thread's allocations (and resets the count).
void countThisThread();
void stopCounting();
std::size_t countedAllocations();

// The calling thread's allocations while this object lives.
class CountAllocations {
public:
    CountAllocations() { countThisThread(); }
    ~CountAllocations() { stopCounting(); }
    CountAllocations(const CountAllocations&) = delete;
    CountAllocations& operator=(const CountAllocations&) = delete;
    std::size_t count() const { return countedAllocations(); }
};

}  // namespace puppet::testing
