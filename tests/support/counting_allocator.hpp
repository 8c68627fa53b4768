#pragma once
// Heap-allocation counting for tests of the cyclic paths. The executable links
// counting_allocator.cpp, which replaces the global operator new and receives Eigen's
// allocation checks (eigen_no_malloc.hpp): allocations_in(body) counts both kinds while body
// runs. Use it through qservo_allocation_test() in tests/CMakeLists.txt.
#include <Eigen/Core>

namespace qservo::test {

struct AllocationCount {
  int operator_new = 0;  ///< calls of the global operator new
  int eigen = 0;         ///< heap allocations Eigen attempted (or other failed Eigen assertions)
  [[nodiscard]] int total() const noexcept { return operator_new + eigen; }
};

void start_counting() noexcept;
[[nodiscard]] AllocationCount stop_counting() noexcept;

/// Makes the memory at `p` visible outside the compiler's sight, so an allocation whose memory
/// nothing else reads is not removed (clang does at -O3, as C++14 allows for new-expressions).
inline void keep(const void* p) { __asm__ volatile("" : : "g"(p) : "memory"); }

/// Counts the heap allocations `body` makes.
template <typename F>
AllocationCount allocations_in(F&& body) {
  start_counting();
  body();
  return stop_counting();
}

}  // namespace qservo::test
