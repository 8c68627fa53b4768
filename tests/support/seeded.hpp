#pragma once
// Seeded randomness for property tests.
//
// Every property test draws from seeded_rng(), whose seed is printed in the test's output and
// in any failure message. Set QSERVO_TEST_SEED to replay a run, QSERVO_TEST_ITERATIONS to scale
// how many random cases each property tries (default 200).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <random>
#include <string>

namespace qservo::test {

inline std::uint64_t env_u64(const char* name, std::uint64_t fallback) {
  const char* v = std::getenv(name);
  if (v == nullptr || *v == '\0') return fallback;
  return std::strtoull(v, nullptr, 10);
}

inline std::uint64_t base_seed() { return env_u64("QSERVO_TEST_SEED", 20261212); }
inline int iterations() { return static_cast<int>(env_u64("QSERVO_TEST_ITERATIONS", 200)); }

/// A generator seeded from the base seed and the current test's name, so tests stay independent
/// of each other's draws. Prints the seed; use with SCOPED_TRACE(seed_note()) for failures.
inline std::mt19937_64 seeded_rng() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "";
  std::uint64_t h = base_seed();
  for (char c : name) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  std::cout << "[ seed     ] QSERVO_TEST_SEED=" << base_seed() << " (" << name << ")\n";
  return std::mt19937_64(h);
}

inline std::string seed_note() { return "replay with QSERVO_TEST_SEED=" + std::to_string(base_seed()); }

/// Uniform random rotation: a normalised 4-D Gaussian is uniform on S³.
inline Eigen::Quaterniond random_quat(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized();
}

inline Eigen::Vector3d random_vec(std::mt19937_64& rng, double scale = 1.0) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return {u(rng), u(rng), u(rng)};
}

inline Eigen::Vector3d random_unit_vec(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
}

inline double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

/// Componentwise distance between two quaternions, ignoring the sign ambiguity q ~ -q.
inline double rotation_distance(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return std::min((a.coeffs() - b.coeffs()).norm(), (a.coeffs() + b.coeffs()).norm());
}

}  // namespace qservo::test
