#pragma once

// Counts global operator new calls while a scope is active, to test "no allocation per frame".

#include <cstddef>

namespace puppet::testing {

std::size_t allocationCount();  // since process start (counted only while counting)

class CountAllocations {
public:
    CountAllocations();
    ~CountAllocations();
    CountAllocations(const CountAllocations&) = delete;
    CountAllocations& operator=(const CountAllocations&) = delete;
    std::size_t count() const;  // allocations since this scope began

private:
    std::size_t start_;
};

}  // namespace puppet::testing
