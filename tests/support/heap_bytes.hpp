#pragma once
// Live and peak heap bytes, for memory figures of builds (not of cyclic paths: for those, see
// counting_allocator.hpp). An executable that links heap_bytes.cpp gets a global operator new
// that tracks the usable size of every block (so new and delete agree without sized delete);
// core allocates only through it (no Eigen dynamic matrices on the build paths).
#include <cstddef>

namespace qservo::test {

[[nodiscard]] std::size_t live_heap_bytes() noexcept;
/// Sets the high-water mark to what is live now.
void reset_peak_heap_bytes() noexcept;
[[nodiscard]] std::size_t peak_heap_bytes() noexcept;

/// The heap high-water mark while `body` runs, above what was live before it [bytes].
template <typename F>
std::size_t peak_heap_bytes_in(F&& body) {
  const std::size_t before = live_heap_bytes();
  reset_peak_heap_bytes();
  body();
  return peak_heap_bytes() - before;
}

}  // namespace qservo::test
