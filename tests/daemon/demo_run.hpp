#pragma once
// `qservo run config/programs/demo.yaml` end to end on a qservo-sim process (any wire, any
// protocol), judged from the run's own trace and summary: completed, within the device's
// limits, and tracking as docs/reference/targets.md measures it (outside host stalls), against a bound the
// caller gives (the targets plus the protocol's own resolution). A run a stall of this shared
// machine cut short, or a real-time figure from a busy machine, is tried again, five times at
// most (docs/reference/targets.md, "best of several trials").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "daemon/daemon_fixture.hpp"
#include "support/process.hpp"
#include "support/sim_peer.hpp"

namespace qservo::test {

inline const std::string kDemoProgram = std::string(QSERVO_CONFIG_DIR) + "/programs/demo.yaml";

/// The tracking figures of docs/reference/targets.md from a trace: RMS and p99 over the playing cycles not
/// within 100 ms after a wake-up later than 5 ms (a host stall is the machine's), with the RMS
/// over all of them, the max and the stall count beside.
struct Tracking {
  double rms_all = 0.0;         ///< over every playing cycle
  double rms = 0.0, p99 = 0.0;  ///< over the cycles outside stalls
  double max = 0.0;
  std::size_t samples = 0, stalls = 0;
};

inline Tracking tracking(const Trace& tr) {
  Tracking out;
  std::vector<double> clean;
  double sum_sq = 0.0, clean_sq = 0.0, stall_until = -1.0;
  for (std::size_t k = 0; k < tr.size(); ++k) {
    if (tr.late_us[k] > 5000.0) {
      ++out.stalls;
      stall_until = tr.t[k] + 0.1;
    }
    if (tr.state[k] != "playing" || std::isnan(tr.pointing_error_deg[k])) continue;
    const double e = tr.pointing_error_deg[k];
    sum_sq += e * e;
    ++out.samples;
    out.max = std::max(out.max, e);
    if (tr.t[k] > stall_until) {
      clean.push_back(e);
      clean_sq += e * e;
    }
  }
  if (out.samples > 0) out.rms_all = std::sqrt(sum_sq / static_cast<double>(out.samples));
  if (!clean.empty()) out.rms = std::sqrt(clean_sq / static_cast<double>(clean.size()));
  std::sort(clean.begin(), clean.end());
  if (!clean.empty())
    out.p99 = clean[std::min(clean.size() - 1, static_cast<std::size_t>(0.99 * static_cast<double>(clean.size())))];
  return out;
}

/// A run that a stall of this shared machine cut short ("no reply": three cycles without a
/// reply; "link lost") is the machine's, not the product's.
inline bool machine_stall(const std::string& output) {
  return output.find("fault: no reply") != std::string::npos || output.find("fault: link lost") != std::string::npos;
}

struct DemoRun {
  SimWire wire = SimWire::kTcp;
  std::string shipped;                                 ///< the shipped device file qservo-sim serves
  std::function<std::string(const SimPeer&)> pointed;  ///< that file with its transport at the simulator
  std::vector<std::string> sim_args;                   ///< more of qservo-sim's command line
  double rms_bound_deg = 0.05;                         ///< RMS outside stalls (docs/reference/targets.md + resolution)
  /// Checks of qservo-sim's log after a completed run (the protocol's own sequence).
  std::function<void(const std::string& sim_log)> check_sim_log;
  /// More checks of the trace of a completed run.
  std::function<void(const Trace& trace)> check_trace;
};

/// How far an axis's measured position trails its setpoints: the shift (in rows, 0..max_rows)
/// that brings the feedback closest to the setpoint column over the playing rows, and the RMS
/// difference left at that shift [deg].
struct AxisLag {
  int rows = 0;
  double residual_rms_deg = 0.0;
};
inline AxisLag axis_lag(const Trace& tr, std::size_t axis, int max_rows) {
  std::vector<std::size_t> playing;
  for (std::size_t k = 0; k < tr.size(); ++k)
    if (tr.state[k] == "playing") playing.push_back(k);
  AxisLag best{0, std::numeric_limits<double>::infinity()};
  const auto m = static_cast<std::size_t>(max_rows);
  if (playing.size() <= 2 * m) return best;
  for (int shift = 0; shift <= max_rows; ++shift) {
    double sq = 0.0;
    std::size_t n = 0;
    for (std::size_t j = 0; j + m < playing.size(); ++j) {
      const double d = tr.fb[playing[j + static_cast<std::size_t>(shift)]][axis] - tr.cmd[playing[j]][axis];
      sq += d * d;
      ++n;
    }
    const double rms = std::sqrt(sq / static_cast<double>(n));
    if (rms < best.residual_rms_deg) best = {shift, rms};
  }
  return best;
}

/// Plays the demo and judges it; the best of up to five trials against host stalls.
inline Tracking run_demo(const DemoRun& d) {
  Tracking t;
  for (int attempt = 1;; ++attempt) {
    SimPeer sim(d.wire, d.shipped, d.sim_args);
    TempFile device(d.pointed(sim), "device.yaml");
    const std::string trace = device.dir() + "/trace.csv";
    const std::string summary = device.dir() + "/summary.json";
    const auto r = run_process(std::string(QSERVO_CLI) + " run " + kDemoProgram + " --retime --device " +
                               device.path() + " --trace " + trace + " --summary-json " + summary);
    if (r.exit_code != 0 && machine_stall(r.output) && attempt < 5) {
      std::printf("attempt %d ended by a host stall, tried again:\n%s\n", attempt, r.output.c_str());
      continue;
    }
    EXPECT_EQ(r.exit_code, 0) << r.output << "\nqservo-sim's log:\n" << read_text(sim.log_path());
    if (r.exit_code != 0) return t;
    const nlohmann::json s = nlohmann::json::parse(read_text(summary));
    EXPECT_EQ(s["result"], "completed") << s.dump();
    const Trace tr = read_trace(trace);
    expect_within_limits(tr, device.path());
    t = tracking(tr);
    std::printf(
        "tracking outside stalls: RMS %.4f deg, p99 %.4f deg; all cycles: RMS %.4f deg, max %.4f deg; %zu samples, "
        "%zu stalls > 5 ms; summary: RMS %.4f deg\n",
        t.rms, t.p99, t.rms_all, t.max, t.samples, t.stalls, s["pointing_error_deg"].value("rms", -1.0));
    EXPECT_GT(t.samples, 100u);
    if (d.check_sim_log) d.check_sim_log(read_text(sim.log_path()));
    if (d.check_trace) d.check_trace(tr);
    // A real-time figure from a busy machine (a pty's two ends are scheduled by a loaded
    // kernel) is tried again like a stall, and the best of the trials is judged.
    if (t.rms > d.rms_bound_deg && attempt < 5) {
      std::printf("attempt %d: RMS %.4f deg on a busy machine, tried again\n", attempt, t.rms);
      continue;
    }
    EXPECT_LE(t.rms, d.rms_bound_deg) << "RMS pointing error outside stalls";
    return t;
  }
}

}  // namespace qservo::test
