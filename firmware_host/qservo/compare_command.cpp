#include "compare_command.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <random>

#include "output_file.hpp"
#include "qservo/cli/exit_codes.hpp"
#include "qservo/config/program_file.hpp"
#include "qservo/interpolation/trajectory_metrics.hpp"
#include "qservo/reports/svg_chart.hpp"

namespace qservo::app {
namespace {

using Clock = std::chrono::steady_clock;

struct MethodReport {
  Method method;
  std::unique_ptr<const Trajectory> trajectory;
  TrajectoryMetrics metrics;
  double build_ms = 0;
  double sample_ns = 0;
  double velocity_ns = 0;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Build time: median of several builds (the machine is shared and noisy). Each build is
// dropped before the next one starts, and the last one is kept for the report: one table
// alive at a time (a 10 000-key spring table alone is ~60 MB).
Expected<std::unique_ptr<const Trajectory>> timed_build(const Program& p, Method m, bool quick, double& build_ms) {
  std::vector<double> ms;
  const int runs = quick ? 1 : m == Method::kSpring ? 3 : 15;
  std::unique_ptr<const Trajectory> kept;
  for (int i = 0; i < runs; ++i) {
    kept.reset();
    const auto t0 = Clock::now();
    auto t = build_trajectory(p, m);
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    if (!t) return t.error();
    kept = std::move(*t);
  }
  build_ms = median(ms);
  return kept;
}

// Mean time per call over random times, median of 5 batches; `velocity` times sample_velocity.
double time_sample(const Trajectory& traj, bool velocity, bool quick) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(traj.start_time(), traj.end_time());
  std::vector<double> times(quick ? 1000 : 20000);
  for (double& t : times) t = u(rng);
  std::vector<double> batches;
  double sink = 0;
  for (int b = 0; b < (quick ? 1 : 5); ++b) {
    const auto t0 = Clock::now();
    if (velocity) {
      for (double t : times) sink += traj.sample_velocity(t).omega.x();
    } else {
      for (double t : times) sink += traj.sample(t).omega.x();
    }
    batches.push_back(std::chrono::duration<double, std::nano>(Clock::now() - t0).count() /
                      static_cast<double>(times.size()));
  }
  if (sink == 1.2345) std::cerr << "";  // keep the loop observable
  return median(batches);
}

std::string render_compare_svg(const std::string& name, const std::vector<MethodReport>& reports) {
  host::Chart chart;
  chart.title = "qservo compare: " + name;
  host::ChartPanel w{"angular speed |ω|", "|ω| [rad/s]", {}, {}, {}};
  host::ChartPanel a{"angular acceleration |α|", "|α| [rad/s²]", {}, {}, {}};
  const auto& ref = *reports.front().trajectory;
  for (std::size_t k = 0; k < ref.knot_times().size(); ++k)
    chart.vertical.push_back({ref.knot_times()[k], "key", "#999"});
  const double t0 = ref.start_time(), t1 = ref.end_time();
  for (std::size_t i = 0; i < reports.size(); ++i) {
    host::ChartSeries sw{std::string(to_string(reports[i].method)), host::palette(i), {}, {}, i >= 7};
    host::ChartSeries sa = sw;
    for (int k = 0; k <= 2000; ++k) {
      const double t = t0 + (t1 - t0) * k / 2000.0;
      const auto s = reports[i].trajectory->sample(t);
      sw.x.push_back(t), sw.y.push_back(s.omega.norm());
      sa.x.push_back(t), sa.y.push_back(s.alpha.norm());
    }
    w.series.push_back(std::move(sw));
    a.series.push_back(std::move(sa));
  }
  chart.panels = {w, a};
  return host::render_svg(chart);
}

}  // namespace

void CompareCommand::add_to(CLI::App& app) {
  command =
      app.add_subcommand("compare", "Compare every interpolation method on a program: smoothness, peaks, jumps, cost");
  command->add_option("PROGRAM", program, "program file (YAML)")->required();
  command->add_option("--svg", svg, "also draw |ω|(t) and |α|(t) of every method to this SVG file");
  command->add_flag("--quick", quick, "time one build and a short sample batch instead of medians of repeats");
}

int CompareCommand::run() const {
  const auto p = host::load_program_file(program);
  if (!p) {
    std::cerr << "qservo compare: " << p.error().what() << "\n";
    return kExitBadInput;
  }
  std::vector<MethodReport> reports;
  const bool progress = isatty(STDERR_FILENO) != 0;
  for (Method m : kAllMethods) {
    if (progress) std::cerr << "  building " << to_string(m) << "...\r" << std::flush;  // spring takes a moment
    double build_ms = 0;
    auto traj = timed_build(*p, m, quick, build_ms);
    if (!traj) {
      std::cerr << "qservo compare: " << program << ": " << traj.error().what() << "\n";
      return exit_code_for(traj.error().kind);
    }
    MethodReport r{m, std::move(*traj), {}, build_ms, 0, 0};
    r.metrics = measure_trajectory(*r.trajectory);
    r.sample_ns = time_sample(*r.trajectory, false, quick);
    r.velocity_ns = time_sample(*r.trajectory, true, quick);
    reports.push_back(std::move(r));
  }
  if (progress) std::cerr << "                                \r";
  std::printf("%-15s %12s %10s %11s %10s %11s %10s %9s %9s\n", "method", "int|a|^2 dt", "peak|w|", "peak|a|", "w jump",
              "a jump", "build", "sample", "q+w only");
  std::printf("%-15s %12s %10s %11s %10s %11s %10s %9s %9s\n", "", "[rad2/s3]", "[rad/s]", "[rad/s2]", "[rad/s]",
              "[rad/s2]", "[ms]", "[ns]", "[ns]");
  for (const auto& r : reports) {
    const auto& m = r.metrics;
    std::printf("%-15s %12.4g %10.4g %11.4g %10.3g %11.3g %10.3f %9.1f %9.1f\n",
                std::string(to_string(r.method)).c_str(), m.energy, m.peak_omega, m.peak_alpha, m.omega_jump,
                m.alpha_jump, r.build_ms, r.sample_ns, r.velocity_ns);
  }
  std::printf(
      "(integral over segment interiors; jumps: the largest at an interior key or hold end; build: median;\n"
      " sample: mean per call with alpha; q+w only: the control loop's sample_velocity)\n");
  if (!svg.empty()) {
    const auto failure =
        write_output_file("--svg", svg, render_compare_svg(p->name.empty() ? program : p->name, reports),
                          {{"the program file", program}});
    if (failure) {
      if (!stdout_written("compare")) return kExitRefused;
      std::cerr << "qservo compare: " << failure->message << "\n";
      return failure->exit_code;
    }
    std::printf("wrote %s\n", svg.c_str());
  }
  return stdout_written("compare") ? kExitOk : kExitRefused;
}

}  // namespace qservo::app
