#pragma once

// Counts global operator new calls made by one thread while counting is on (tests of "no
// allocation in the frame loop"). Linking this file replaces operator new for the program.

#include <cstddef>

namespace puppet::testing {

// Starts counting the calling thread's allocations (and resets the count).
void countThisThread();
void stopCounting();
std::size_t countedAllocations();

}  // namespace puppet::testing
