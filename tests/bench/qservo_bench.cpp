// qservo benchmarks: the first four performance rows of TARGETS.md, each printed beside its
// baseline measured in the same run:  <row>: <value> (<baseline> <value>) target <target> PASS|FAIL
// A benchmark, not a test: nothing in the test suite asserts timings. Run it with
//   cmake --preset release -DQSERVO_BUILD_BENCHMARKS=ON && cmake --build --preset release --target qservo_bench
//   build/release/tests/qservo_bench
// Each figure is the median over repetitions of wall time per call (the machines are shared
// and noisy). Heap figures come from the counting operator new of support/heap_bytes.cpp (core allocates
// only through it: no Eigen dynamic matrices on the build paths), deterministic, measured once. "Sample with omega" is
// Trajectory::sample_velocity, the control loop's per-cycle path (q and ω); the full sample with α is printed for
// information.
#define GLM_FORCE_CTOR_INIT  // glm 0.9.9's exp of a zero vector is otherwise uninitialised
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtx/quaternion.hpp>
#include <map>
#include <random>
#include <string>

#include "qservo/interpolation/trajectory.hpp"
#include "support/heap_bytes.hpp"

namespace {
using qservo::Method;
using qservo::Program;
using qservo::Quat;

Program random_program(int keys, Method method, bool equal_spacing) {
  std::mt19937_64 rng(42);
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(0.3, 1.5);
  Program p;
  p.method = method;
  Quat q = Quat::Identity();
  double t = 0;
  for (int i = 0; i < keys; ++i) {
    p.keyframes.push_back({t, q, 0.0});
    t += equal_spacing ? 1.0 : u(rng);
    q = (q * qservo::quat_exp(0.4 * Eigen::Vector3d(n(rng), n(rng), n(rng)))).normalized();
  }
  return p;
}

std::vector<double> sample_times(double end, std::size_t count) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, end);
  std::vector<double> t(count);
  for (double& x : t) x = u(rng);
  return t;
}

constexpr std::size_t kSamples = 4096;

void BM_SquadSample(benchmark::State& state) {
  const auto traj = std::move(*qservo::build_trajectory(random_program(64, Method::kSquad, true)));
  const auto times = sample_times(traj->end_time(), kSamples);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(traj->sample_velocity(times[i++ & (kSamples - 1)]));
  }
}

// The full sample (q, ω and α), for information: the control loop uses sample_velocity.
void BM_SampleFull(benchmark::State& state, Method method) {
  const auto traj = std::move(*qservo::build_trajectory(random_program(64, method, method == Method::kSquad)));
  const auto times = sample_times(traj->end_time(), kSamples);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(traj->sample(times[i++ & (kSamples - 1)]));
  }
}

void BM_GlmSquad(benchmark::State& state) {
  const Program p = random_program(64, Method::kSquad, true);
  std::vector<glm::dquat> q, s;
  for (const auto& k : p.keyframes) q.emplace_back(k.q.w(), k.q.x(), k.q.y(), k.q.z());
  s.push_back(q.front());
  for (std::size_t k = 1; k + 1 < q.size(); ++k) s.push_back(glm::intermediate(q[k - 1], q[k], q[k + 1]));
  s.push_back(q.back());
  const auto times = sample_times(static_cast<double>(q.size() - 1), kSamples);
  std::size_t i = 0;
  for (auto _ : state) {
    const double t = times[i++ & (kSamples - 1)];
    const auto seg = std::min(static_cast<std::size_t>(t), q.size() - 2);  // unit spacing: the segment index
    benchmark::DoNotOptimize(glm::squad(q[seg], q[seg + 1], s[seg], s[seg + 1], t - static_cast<double>(seg)));
  }
}

void BM_C2Sample(benchmark::State& state) {
  const auto traj = std::move(*qservo::build_trajectory(random_program(64, Method::kC2, false)));
  const auto times = sample_times(traj->end_time(), kSamples);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(traj->sample_velocity(times[i++ & (kSamples - 1)]));
  }
}

void BM_EigenSlerp(benchmark::State& state) {
  const Program p = random_program(64, Method::kSlerp, false);
  std::vector<Quat> q;
  for (const auto& k : p.keyframes) q.push_back(k.q);
  const auto times = sample_times(1.0, kSamples);
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i & 63;
    const double h = times[i++ & (kSamples - 1)];
    benchmark::DoNotOptimize(q[k % 63].slerp(h, q[k % 63 + 1]));
  }
}

void BM_Build(benchmark::State& state, Method method, int keys) {
  const Program p = random_program(keys, method, false);
  for (auto _ : state) {
    benchmark::DoNotOptimize(qservo::build_trajectory(p));
  }
}

// The heap high-water mark of one build (and its product) above what was live before it [bytes].
std::size_t build_peak_bytes(const Program& p) {
  return qservo::test::peak_heap_bytes_in([&] { const auto t = qservo::build_trajectory(p); });
}

// Collects each benchmark's median time per iteration [ns].
class Collector : public benchmark::ConsoleReporter {
 public:
  Collector() : benchmark::ConsoleReporter(OO_None) {}  // plain text: the rows are read by people and scripts
  std::map<std::string, double> median_ns;
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs)
      if (r.aggregate_name == "median")
        median_ns[r.run_name.function_name] = r.GetAdjustedRealTime() * multiplier(r.time_unit);
    ConsoleReporter::ReportRuns(runs);
  }

 private:
  static double multiplier(benchmark::TimeUnit u) {
    switch (u) {
      case benchmark::kNanosecond: return 1.0;
      case benchmark::kMicrosecond: return 1e3;
      case benchmark::kMillisecond: return 1e6;
      case benchmark::kSecond: return 1e9;
    }
    return 1.0;
  }
};

}  // namespace

int main(int argc, char** argv) {
  const int reps = 9;
  benchmark::RegisterBenchmark("squad_sample", BM_SquadSample)->Repetitions(reps)->ReportAggregatesOnly(true);
  benchmark::RegisterBenchmark("squad_sample_full", BM_SampleFull, Method::kSquad)
      ->Repetitions(reps)
      ->ReportAggregatesOnly(true);
  benchmark::RegisterBenchmark("c2_sample_full", BM_SampleFull, Method::kC2)
      ->Repetitions(reps)
      ->ReportAggregatesOnly(true);
  benchmark::RegisterBenchmark("glm_squad", BM_GlmSquad)->Repetitions(reps)->ReportAggregatesOnly(true);
  benchmark::RegisterBenchmark("c2_sample", BM_C2Sample)->Repetitions(reps)->ReportAggregatesOnly(true);
  benchmark::RegisterBenchmark("eigen_slerp", BM_EigenSlerp)->Repetitions(reps)->ReportAggregatesOnly(true);
  benchmark::RegisterBenchmark("build_squad_1000", BM_Build, Method::kSquad, 1000)
      ->Repetitions(reps)
      ->ReportAggregatesOnly(true)
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("build_c2_1000", BM_Build, Method::kC2, 1000)
      ->Repetitions(reps)
      ->ReportAggregatesOnly(true)
      ->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("build_spring_6", BM_Build, Method::kSpring, 6)
      ->Repetitions(5)
      ->ReportAggregatesOnly(true)
      ->Unit(benchmark::kMillisecond)
      ->Iterations(3);
  // Spring scaling: the 100-key build is the baseline of the 1000-key one (TARGETS.md).
  benchmark::RegisterBenchmark("build_spring_100", BM_Build, Method::kSpring, 100)
      ->Repetitions(5)
      ->ReportAggregatesOnly(true)
      ->Unit(benchmark::kMillisecond)
      ->Iterations(2);
  benchmark::RegisterBenchmark("build_spring_1000", BM_Build, Method::kSpring, 1000)
      ->Repetitions(5)
      ->ReportAggregatesOnly(true)
      ->Unit(benchmark::kMillisecond)
      ->Iterations(1);
  benchmark::Initialize(&argc, argv);
  Collector c;
  benchmark::RunSpecifiedBenchmarks(&c);
  benchmark::Shutdown();

  auto& m = c.median_ns;
  for (const char* needed : {"squad_sample", "glm_squad", "c2_sample", "eigen_slerp", "build_squad_1000",
                             "build_c2_1000", "build_spring_6", "build_spring_100", "build_spring_1000"}) {
    if (!m.count(needed)) {
      std::printf("(a filter left out %s: no rows printed)\n", needed);
      return 0;
    }
  }
  bool all = true;
  auto row = [&](const char* name, double value, const std::string& baseline, double target, bool pass,
                 const char* unit, const char* target_text) {
    all = all && pass;
    std::printf("%s: %.3g %s (%s) target %s %s\n", name, value, unit, baseline.c_str(), target_text,
                pass ? "PASS" : "FAIL");
    (void)target;
  };
  char buf[256];
  const double squad = m["squad_sample"], glm = m["glm_squad"];
  std::snprintf(buf, sizeof buf, "glm::squad %.1f ns, ratio %.2f", glm, squad / glm);
  row("Squad sample with omega", squad, buf, 0.75, squad <= 0.75 * glm, "ns", "<= 0.75 x glm::squad");
  const double c2 = m["c2_sample"], slerp = m["eigen_slerp"];
  std::snprintf(buf, sizeof buf, "Eigen slerp %.1f ns, ratio %.2f", slerp, c2 / slerp);
  row("C2 spline sample with omega", c2, buf, 1.5, c2 <= 1.5 * slerp, "ns", "<= 1.5 x Eigen slerp");
  const double bs = m["build_squad_1000"] / 1e6, bc = m["build_c2_1000"] / 1e6;
  std::snprintf(buf, sizeof buf, "C2 %.3f ms", bc);
  row("Trajectory build, 1000 keys (Squad)", bs, buf, 1.0, bs <= 1.0 && bc <= 5.0, "ms", "<= 1 ms Squad, <= 5 ms C2");
  const double sp = m["build_spring_6"] / 1e6;
  row("Spring build, 6 keys, 550 frames", sp, "no baseline", 100.0, sp <= 100.0, "ms", "<= 100 ms");
  // Time per key at 1000 keys against 100 keys; heap high-water mark per key likewise (memory
  // linear: deterministic, so held to 1.25x, within which per-run constants still fit).
  const double per_key_100 = m["build_spring_100"] / 1e6 / 100, per_key_1000 = m["build_spring_1000"] / 1e6 / 1000;
  const double heap_100 = static_cast<double>(build_peak_bytes(random_program(100, Method::kSpring, false))) / 100;
  const double heap_1000 = static_cast<double>(build_peak_bytes(random_program(1000, Method::kSpring, false))) / 1000;
  const double time_ratio = per_key_1000 / per_key_100, heap_ratio = heap_1000 / heap_100;
  std::snprintf(buf, sizeof buf,
                "per key: 100 keys %.3f ms, 1000 keys %.3f ms; peak heap per key %.1f kB and %.1f kB, ratio %.2f",
                per_key_100, per_key_1000, heap_100 / 1024, heap_1000 / 1024, heap_ratio);
  row("Spring build scaling, time per key 1000/100 keys", time_ratio, buf, 2.0, time_ratio <= 2.0 && heap_ratio <= 1.25,
      "x", "<= 2 x time per key, <= 1.25 x heap per key");
  if (m.count("squad_sample_full") && m.count("c2_sample_full"))
    std::printf("(for information: full samples with alpha: Squad %.1f ns, C2 %.1f ns)\n", m["squad_sample_full"],
                m["c2_sample_full"]);
  return all ? 0 : 1;
}
