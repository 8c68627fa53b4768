// Refitting a live recording (core/interpolation/include/qservo/interpolation/refit.hpp): synthetic recordings of a
// known program, sampled at 100 Hz with seeded sensor noise, come back as a few keyframes whose interpolation stays
// within the tolerance at every sample, with the rest as a hold.
#include "qservo/interpolation/refit.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <random>

#include "qservo/base/units.hpp"
#include "qservo/interpolation/program_rounding.hpp"
#include "qservo/interpolation/trajectory.hpp"
#include "qservo/rotation/conversions.hpp"
#include "support/seeded.hpp"

namespace qservo {
namespace {

using test::seed_note;
using test::seeded_rng;

Quat ypr_deg(double yaw, double pitch, double roll) {
  const auto seq = parse_euler_sequence("ZYX");
  return *quat_from_euler(*seq, Vec3(yaw, pitch, roll) * kRadPerDeg);
}

// A hand-made move: a sweep, a rest of 2 s from t = 4 s, and a return, 10 s in all.
Program move_with_rest() {
  Program p;
  p.method = Method::kSquad;
  p.keyframes = {{0.0, ypr_deg(0, 0, 0)},
                 {1.7, ypr_deg(25, -8, 2)},
                 {4.0, ypr_deg(60, -15, 0), 2.0},
                 {7.5, ypr_deg(20, 5, -3)},
                 {10.0, ypr_deg(-10, 0, 0)}};
  return p;
}

// The program sampled at rate_hz from an arbitrary clock origin, each pose turned by a
// noise rotation of random axis and normal magnitude (sigma noise_deg).
std::vector<PoseSample> record(const Program& p, double rate_hz, double duration_s, double noise_deg,
                               std::mt19937_64& rng) {
  auto trajectory = build_trajectory(p);
  EXPECT_TRUE(trajectory) << trajectory.error().what();
  std::normal_distribution<double> magnitude(0.0, noise_deg * kRadPerDeg);
  std::vector<PoseSample> out;
  const auto count = static_cast<long long>(std::llround(duration_s * rate_hz));
  for (long long k = 0; k <= count; ++k) {
    const double t = static_cast<double>(k) / rate_hz;
    const Quat noise = quat_exp(0.5 * magnitude(rng) * test::random_unit_vec(rng));
    out.push_back({1234.5 + t, noise * (*trajectory)->sample(t).q});
  }
  return out;
}

// The largest error of a program against a recording, evaluated independently of the refit.
double max_error(const Program& p, const std::vector<PoseSample>& samples) {
  auto trajectory = build_trajectory(p);
  EXPECT_TRUE(trajectory) << trajectory.error().what();
  double worst = 0.0;
  for (const PoseSample& s : samples)
    worst = std::max(worst, angle_between(s.q, (*trajectory)->sample(s.t_s - samples.front().t_s).q));
  return worst;
}

class RefitMethods : public ::testing::TestWithParam<Method> {};

TEST_P(RefitMethods, ReachesTheToleranceWithFewKeysAndKeepsTheRestAsAHold) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  const auto samples = record(move_with_rest(), 100.0, 10.0, 0.005, rng);
  RefitOptions options;
  options.method = GetParam();
  const auto start = std::chrono::steady_clock::now();
  const auto r = refit_recording(samples, options);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(r) << r.error().what();
  std::cout << "[ refit    ] " << to_string(GetParam()) << ": " << samples.size() << " samples -> "
            << r->program.keyframes.size() << " keys, max error " << r->max_error_rad * kDegPerRad << " deg, " << ms
            << " ms\n";
  EXPECT_EQ(r->samples, samples.size());
  EXPECT_EQ(r->program.method, GetParam());
  EXPECT_DOUBLE_EQ(r->program.keyframes.front().t_s, 0.0);
  EXPECT_TRUE(validate(r->program));
  // Within the tolerance at every sample, by an independent evaluation of the program returned.
  const double achieved = max_error(r->program, samples);
  EXPECT_LE(achieved, options.tolerance_rad);
  EXPECT_NEAR(achieved, r->max_error_rad, 1e-12);
  // Far fewer keys than samples. Shoemake's control points assume equal key spacing, which
  // greedy insertion never gives: its timing errors need many more keys (265 for this move).
  EXPECT_LT(r->program.keyframes.size() * (GetParam() == Method::kSquadShoemake ? 3 : 10), samples.size());
  // The rest (4 s to 6 s) became one hold; no other key holds.
  int holds = 0;
  for (const Keyframe& k : r->program.keyframes) {
    if (k.hold_s == 0.0) continue;
    ++holds;
    EXPECT_NEAR(k.t_s, 4.0, 0.1);
    EXPECT_NEAR(k.t_s + k.hold_s, 6.0, 0.1);
    EXPECT_LT(angle_between(k.q, ypr_deg(60, -15, 0)), 0.01 * kRadPerDeg);
  }
  EXPECT_EQ(holds, 1);
  // Times as the saved file will have them: rounding again changes nothing.
  const auto again = round_key_times(r->program);
  ASSERT_TRUE(again);
  for (std::size_t i = 0; i < r->program.keyframes.size(); ++i) {
    EXPECT_EQ(again->program.keyframes[i].t_s, r->program.keyframes[i].t_s) << i;
    EXPECT_EQ(again->program.keyframes[i].hold_s, r->program.keyframes[i].hold_s) << i;
  }
  EXPECT_EQ(r->time_decimals, 2);
}

INSTANTIATE_TEST_SUITE_P(Refit, RefitMethods, ::testing::ValuesIn(kAllMethods), [](const auto& param_info) {
  std::string name(to_string(param_info.param));
  std::replace(name.begin(), name.end(), '-', '_');
  return name;
});

// The cost figure of the brief: 30 s recorded at 100 Hz (printed, not asserted).
TEST(Refit, ThirtySecondsAtOneHundredHertz) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  Program p;
  p.method = Method::kSquad;
  for (int i = 0; i <= 12; ++i)
    p.keyframes.push_back(
        {2.5 * i, ypr_deg(40.0 * std::sin(0.7 * i), 15.0 * std::cos(1.3 * i), 5.0 * std::sin(i)), i == 6 ? 1.5 : 0.0});
  p.keyframes.back().t_s = 28.5;
  const auto samples = record(p, 100.0, 30.0, 0.005, rng);
  for (Method m : {Method::kSquad, Method::kSlerp}) {
    RefitOptions options;
    options.method = m;
    const auto start = std::chrono::steady_clock::now();
    const auto r = refit_recording(samples, options);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    ASSERT_TRUE(r) << r.error().what();
    std::cout << "[ refit    ] 30 s at 100 Hz, " << to_string(m) << ": " << samples.size() << " samples -> "
              << r->program.keyframes.size() << " keys, max error " << r->max_error_rad * kDegPerRad << " deg, " << ms
              << " ms\n";
    EXPECT_LE(max_error(r->program, samples), options.tolerance_rad);
  }
}

TEST(Refit, AStillRecordingIsOneHold) {
  std::vector<PoseSample> samples;
  for (int k = 0; k <= 100; ++k) samples.push_back({0.01 * k, ypr_deg(10, 20, 30)});
  const auto r = refit_recording(samples, {});
  ASSERT_TRUE(r) << r.error().what();
  ASSERT_EQ(r->program.keyframes.size(), 1u);
  EXPECT_DOUBLE_EQ(r->program.keyframes[0].hold_s, 1.0);
}

TEST(Refit, RefusesBadInput) {
  const Quat q = Quat::Identity();
  const auto error_of = [](const std::vector<PoseSample>& s, const RefitOptions& o = {}) {
    const auto r = refit_recording(s, o);
    EXPECT_FALSE(r);
    return r ? Error{} : r.error();
  };
  auto e = error_of({});
  EXPECT_EQ(e.kind, ErrorKind::kInvalid);
  EXPECT_EQ(e.what(), "samples: a recording needs at least two samples, got 0");
  e = error_of({{0.0, q}});
  EXPECT_NE(e.message.find("at least two samples, got 1"), std::string::npos) << e.what();
  e = error_of({{0.0, q}, {0.1, q}, {0.1, q}});
  EXPECT_EQ(e.field, "samples[2].t");
  EXPECT_NE(e.message.find("increase strictly"), std::string::npos) << e.what();
  e = error_of({{0.0, q}, {0.2, q}, {0.1, q}});
  EXPECT_EQ(e.field, "samples[2].t");
  e = error_of({{0.0, q}, {std::nan(""), q}});
  EXPECT_EQ(e.field, "samples[1].t");
  e = error_of({{0.0, q}, {0.1, Quat(0, 0, 0, 0)}});
  EXPECT_EQ(e.field, "samples[1].q");
  EXPECT_NE(e.message.find("zero or not finite"), std::string::npos);
  e = error_of({{0.0, q}, {0.1, Quat(std::nan(""), 0, 0, 0)}});
  EXPECT_EQ(e.field, "samples[1].q");
  e = error_of({{0.0, q}, {0.0005, q}});
  EXPECT_NE(e.message.find("shorter than 1 ms"), std::string::npos) << e.what();
  RefitOptions bad;
  bad.tolerance_rad = 0.0;
  e = error_of({{0.0, q}, {0.1, q}}, bad);
  EXPECT_EQ(e.field, "tolerance_rad");
}

TEST(Refit, SaysWhyTheToleranceCannotBeMet) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  const auto samples = record(move_with_rest(), 100.0, 10.0, 0.005, rng);
  RefitOptions options;
  options.max_keys = 4;
  auto r = refit_recording(samples, options);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, ErrorKind::kFailed);
  EXPECT_NE(r.error().message.find("max_keys (4)"), std::string::npos) << r.error().what();
  // Noise larger than the tolerance at 1 kHz: the samples next to a key, 1 ms from it, are off
  // by more than the tolerance but may not become keys.
  const auto noisy = record(move_with_rest(), 1000.0, 1.0, 0.5, rng);
  options = {};
  options.tolerance_rad = 0.01 * kRadPerDeg;
  r = refit_recording(noisy, options);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, ErrorKind::kFailed);
  EXPECT_NE(r.error().message.find("pointing tolerance of 0.01 deg"), std::string::npos) << r.error().what();
  EXPECT_NE(r.error().message.find("cannot become keyframes"), std::string::npos) << r.error().what();
  std::cout << "[ message  ] " << r.error().what() << "\n";
}

}  // namespace
}  // namespace qservo
