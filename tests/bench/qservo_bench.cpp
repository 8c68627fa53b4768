// qservo benchmarks: the first four performance rows of docs/reference/targets.md, each printed beside its
// baseline measured in the same run:  <row>: <value> (<baseline> <value>) target <target> PASS|FAIL
// A benchmark, not a test: nothing in the test suite asserts timings. Run it with
//   cmake --preset release -DQSERVO_BUILD_BENCHMARKS=ON && cmake --build --preset release --target qservo_bench
//   build/release/tests/qservo_bench
// Each sampling figure is the median over repetitions (interleaved with the other benchmarks') of wall time per
// call, each build figure the median of single-build samples of CPU time (time_builds; the machines are shared and
// noisy). Heap figures come from the counting operator
// new of support/heap_bytes.cpp (core allocates only through it: no Eigen dynamic matrices on the build paths),
// deterministic, measured once. "Sample with omega" is Trajectory::sample_velocity, the control loop's per-cycle path
// (q and ω); the full sample with α is printed for information.
#define GLM_FORCE_CTOR_INIT  // glm 0.9.9's exp of a zero vector is otherwise uninitialised
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtx/quaternion.hpp>
#include <map>
#include <random>
#include <string>
#include <vector>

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

// Builds are timed one call per sample, and the figure is the median of the samples: a
// stall of the machine (~120 ms every few seconds) or a neighbour's time slice lands in a
// few samples and leaves the median alone as long as it hits fewer than half of them. (Google
// Benchmark's repetitions each report a mean over ~0.5 s of calls, and a 0.5 s window often
// holds a stall, so with 9 of them the median itself moved by tens of percent under load.)
// The figure judged is the median of the thread's CPU time per build, with the median wall
// time beside it: these rows have no baseline in the run, and on a shared machine the wall
// time of a build measures the neighbours as well (here, with a load average of 3.5 on the 2
// cores: C2 1000 keys 7.9 ms wall, 3.9 ms CPU; Squad's 0.4 ms builds are rarely interrupted,
// so its two agree). The first, cold build of the run (fresh heap pages) is printed too.
struct BuildTiming {
  double wall_ms = 0, cpu_ms = 0, first_ms = 0;
  int samples = 0;
};

double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

BuildTiming time_builds(const Program& p, int samples) {
  using Clock = std::chrono::steady_clock;
  std::vector<double> wall, cpu;
  for (int i = 0; i < samples; ++i) {
    const auto t0 = Clock::now();
    const double c0 = thread_cpu_ms();
    auto t = qservo::build_trajectory(p);
    const double c1 = thread_cpu_ms();
    const auto t1 = Clock::now();
    benchmark::DoNotOptimize(t);
    if (!t) {
      std::printf("build failed: %s\n", t.error().what().c_str());
      std::exit(1);
    }
    wall.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    cpu.push_back(c1 - c0);
  }
  return {median(wall), median(cpu), wall.front(), samples};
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
  // The sampling rows are ratios of two benchmarks; run back to back, a change of the machine's
  // load between them moved a ratio by 50 % (0.61 then 0.91 for Squad in two runs). Their
  // repetitions are interleaved in random order, so both medians see the same load
  // (a flag given on the command line still wins).
  const int reps = 11;
  std::vector<char*> args(argv, argv + argc);
  char interleave[] = "--benchmark_enable_random_interleaving=true";
  args.insert(args.begin() + 1, interleave);
  argc = static_cast<int>(args.size());
  argv = args.data();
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
  benchmark::Initialize(&argc, argv);
  Collector c;
  benchmark::RunSpecifiedBenchmarks(&c);
  benchmark::Shutdown();

  auto& m = c.median_ns;
  for (const char* needed : {"squad_sample", "glm_squad", "c2_sample", "eigen_slerp"}) {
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
  // The builds, one sample per call (see time_builds); the sample counts keep each row to about a second.
  std::map<std::string, BuildTiming> b;
  const auto build = [&](const char* name, int keys, Method method, int samples) {
    b[name] = time_builds(random_program(keys, method, false), samples);
    const BuildTiming& t = b[name];
    std::printf("%s: median %.3f ms wall, %.3f ms CPU over %d builds (first build %.3f ms)\n", name, t.wall_ms,
                t.cpu_ms, t.samples, t.first_ms);
  };
  build("build_squad_1000", 1000, Method::kSquad, 1001);
  build("build_c2_1000", 1000, Method::kC2, 301);
  build("build_spring_6", 6, Method::kSpring, 201);
  build("build_spring_100", 100, Method::kSpring, 31);
  build("build_spring_1000", 1000, Method::kSpring, 11);
  const double bs = b["build_squad_1000"].cpu_ms, bc = b["build_c2_1000"].cpu_ms;
  std::snprintf(buf, sizeof buf, "C2 %.3f ms; CPU time; wall %.3f and %.3f ms", bc, b["build_squad_1000"].wall_ms,
                b["build_c2_1000"].wall_ms);
  row("Trajectory build, 1000 keys (Squad)", bs, buf, 1.0, bs <= 1.0 && bc <= 5.0, "ms", "<= 1 ms Squad, <= 5 ms C2");
  const double sp = b["build_spring_6"].cpu_ms;
  std::snprintf(buf, sizeof buf, "no baseline; CPU time; wall %.3f ms", b["build_spring_6"].wall_ms);
  row("Spring build, 6 keys, 550 frames", sp, buf, 100.0, sp <= 100.0, "ms", "<= 100 ms");
  // Time per key at 1000 keys against 100 keys; heap high-water mark per key likewise (memory
  // linear: deterministic, so held to 1.25x, within which per-run constants still fit).
  const double per_key_100 = b["build_spring_100"].cpu_ms / 100, per_key_1000 = b["build_spring_1000"].cpu_ms / 1000;
  const double heap_100 = static_cast<double>(build_peak_bytes(random_program(100, Method::kSpring, false))) / 100;
  const double heap_1000 = static_cast<double>(build_peak_bytes(random_program(1000, Method::kSpring, false))) / 1000;
  const double time_ratio = per_key_1000 / per_key_100, heap_ratio = heap_1000 / heap_100;
  std::snprintf(buf, sizeof buf,
                "CPU time per key: 100 keys %.3f ms, 1000 keys %.3f ms (wall ratio %.2f); peak heap per key %.1f kB "
                "and %.1f kB, ratio %.2f",
                per_key_100, per_key_1000,
                (b["build_spring_1000"].wall_ms / 1000) / (b["build_spring_100"].wall_ms / 100), heap_100 / 1024,
                heap_1000 / 1024, heap_ratio);
  row("Spring build scaling, time per key 1000/100 keys", time_ratio, buf, 2.0, time_ratio <= 2.0 && heap_ratio <= 1.25,
      "x", "<= 2 x time per key, <= 1.25 x heap per key");
  if (m.count("squad_sample_full") && m.count("c2_sample_full"))
    std::printf("(for information: full samples with alpha: Squad %.1f ns, C2 %.1f ns)\n", m["squad_sample_full"],
                m["c2_sample_full"]);
  return all ? 0 : 1;
}
