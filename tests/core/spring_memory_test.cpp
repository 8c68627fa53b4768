// Spring's build memory (issue 9: no input may grow memory past 200 MB): a 10 000-key build,
// 1.1 million dense frames, measured as the high-water mark of live heap bytes while the
// trajectory is built and held (support/heap_bytes.hpp). Deterministic: bytes, not time or RSS.
// Before the windowed solve and the compact table (spring.cpp) this was ~540 MB.
#include <gtest/gtest.h>

#include <iostream>

#include "qservo/interpolation/trajectory.hpp"
#include "support/heap_bytes.hpp"
#include "support/programs.hpp"

namespace qservo {
namespace {

TEST(SpringMemory, TenThousandKeysBuildUnderTheCap) {
  auto rng = test::seeded_rng();
  SCOPED_TRACE(test::seed_note());
  const Program p = test::random_program(rng, Method::kSpring, 10'000, 1.0);
  const std::size_t peak = test::peak_heap_bytes_in([&] {
    const auto t = build_trajectory(p);
    EXPECT_TRUE(t) << (t ? "" : t.error().what());
  });
  std::cout << "[ memory   ] spring, 10 000 keys: peak heap " << static_cast<double>(peak) / 1e6 << " MB\n";
  EXPECT_LT(peak, std::size_t{200'000'000});  // the cap, for the whole process
}

}  // namespace
}  // namespace qservo
