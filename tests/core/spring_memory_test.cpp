// Spring's build memory (issue 9: no input may grow memory past 200 MB): a 10 000-key build,
// 1.1 million dense frames, measured as the high-water mark of live heap bytes while the
// trajectory is built and held (support/heap_bytes.hpp). Deterministic: bytes, not time or RSS.
// Before the windowed solve and the compact table (spring.cpp) this was ~540 MB.
#include <gtest/gtest.h>

#include <cmath>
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

// Frames go to intervals by their share of the rotation, so a run that turns in a few of its
// intervals gives those thousands of frames each, and a window (a fixed number of keys) as many
// frames as the whole run: 10 000 keys that turn 1 rad in 100 consecutive intervals and 1e-6 rad
// in the others peaked at 477 MB (hundreds of thousands of frames in one window) before the
// frames per interval were capped (spring.cpp).
TEST(SpringMemory, RotationInAFewIntervalsStaysUnderTheCap) {
  Program p;
  p.method = Method::kSpring;
  Quat q = Quat::Identity();
  for (int i = 0; i < 10'000; ++i) {
    p.keyframes.push_back({static_cast<double>(i), q, 0.0});
    const double angle = i >= 5000 && i < 5100 ? 1.0 : 1e-6;
    q = (q * quat_exp(0.5 * angle * Vec3(std::cos(i), std::sin(i), 0.5).normalized())).normalized();
  }
  const std::size_t peak = test::peak_heap_bytes_in([&] {
    const auto t = build_trajectory(p);
    EXPECT_TRUE(t) << (t ? "" : t.error().what());
  });
  std::cout << "[ memory   ] spring, 10 000 keys turning in 100: peak heap " << static_cast<double>(peak) / 1e6
            << " MB\n";
  EXPECT_LT(peak, std::size_t{200'000'000});
}

}  // namespace
}  // namespace qservo
