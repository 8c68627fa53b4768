#pragma once
// A real qservod process on a temporary control socket, with the in-process simulated device
// (`transport: {kind: sim}`) or a device file of the test's choosing; its trace read back and
// checked against the device's limits.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "daemon/daemon_client.hpp"
#include "qservo/base/units.hpp"
#include "qservo/config/device_file.hpp"
#include "support/child_process.hpp"
#include "support/temp_file.hpp"

namespace qservo::test {

inline std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A device file's text with its transport replaced by `transport` (a YAML flow mapping).
inline std::string with_transport(const std::string& device_file, const std::string& transport) {
  std::string text = read_text(std::string(QSERVO_CONFIG_DIR) + "/" + device_file);
  const auto at = text.find("\ntransport:");
  std::string head = text.substr(0, at + 1);
  return head + "transport: " + transport + "\nregisters: generic\n";
}

/// A device file's text at another control rate.
inline std::string with_rate(std::string device_text, int rate_hz) {
  const auto at = device_text.find("\nrate_hz:");
  if (at == std::string::npos) return device_text;
  const auto end = device_text.find('\n', at + 1);
  return device_text.replace(at + 1, end - at - 1, "rate_hz: " + std::to_string(rate_hz));
}

/// The trace of docs/reference/trace-and-summary.md as columns, found by their header names.
struct Trace {
  std::vector<double> t;
  std::vector<std::string> state, io;
  std::vector<std::vector<double>> cmd, fb;  ///< [row][axis], device angles [deg]
  std::vector<double> pointing_error_deg;
  std::vector<double> program_t;  ///< [s] into the program (0 outside playing and paused)
  std::vector<int> keyframe;      ///< the last keyframe at or before program_t (-1 outside a play)
  std::vector<double> late_us;    ///< the cycle's wake-up lateness [µs]
  [[nodiscard]] std::size_t size() const { return t.size(); }
  /// The first row at or after `from` in `s`, or size().
  [[nodiscard]] std::size_t first(const std::string& s, std::size_t from = 0) const {
    for (std::size_t k = from; k < state.size(); ++k)
      if (state[k] == s) return k;
    return state.size();
  }
};

inline Trace read_trace(const std::string& path) {
  Trace tr;
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> names;
  if (std::getline(in, line)) {
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) names.push_back(cell);
  }
  std::vector<std::size_t> cmd_col, fb_col;
  std::size_t pointing = 0, io = 0, program_t = 0, keyframe = 0, late = 0;
  for (std::size_t c = 0; c < names.size(); ++c) {
    const std::string& n = names[c];
    auto ends = [&](const std::string& suffix) {
      return n.size() > suffix.size() && n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0;
    };
    if (ends("_cmd_deg")) cmd_col.push_back(c);
    if (ends("_fb_deg")) fb_col.push_back(c);
    if (n == "pointing_error_deg") pointing = c;
    if (n == "io") io = c;
    if (n == "program_t") program_t = c;
    if (n == "keyframe") keyframe = c;
    if (n == "late_us") late = c;
  }
  EXPECT_TRUE(names.size() > 2 && names[0] == "t" && names[1] == "state" && !cmd_col.empty() &&
              cmd_col.size() == fb_col.size() && pointing > 0 && io > 0)
      << path << ": not a trace header: " << line;
  while (std::getline(in, line)) {
    std::vector<std::string> c;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) c.push_back(cell);
    if (c.size() < names.size()) continue;
    tr.t.push_back(std::stod(c[0]));
    tr.state.push_back(c[1]);
    tr.io.push_back(c[io]);
    tr.program_t.push_back(program_t > 0 && !c[program_t].empty() ? std::stod(c[program_t]) : 0.0);
    tr.keyframe.push_back(keyframe > 0 && !c[keyframe].empty() ? std::stoi(c[keyframe]) : -1);
    tr.late_us.push_back(late > 0 && !c[late].empty() ? std::stod(c[late]) : 0.0);
    // Empty outside the playing phase.
    tr.pointing_error_deg.push_back(c[pointing].empty() ? std::nan("") : std::stod(c[pointing]));
    std::vector<double> cmd, fb;
    for (std::size_t i = 0; i < cmd_col.size(); ++i) {
      cmd.push_back(std::stod(c[cmd_col[i]]));
      fb.push_back(std::stod(c[fb_col[i]]));
    }
    tr.cmd.push_back(std::move(cmd));
    tr.fb.push_back(std::move(fb));
  }
  return tr;
}

/// Whether the drive follows the setpoints in this state (enabled and commanded). In idle it is
/// disabled, in fault it holds on its own or is gone: the setpoint may be reset there to the
/// measured pose, which the next approach starts from.
inline bool following(const std::string& state) {
  return state == "approaching" || state == "playing" || state == "paused" || state == "stopping" || state == "holding";
}

/// Every commanded setpoint from row `from` on within the device's travel, and every step the
/// drive follows within its velocity and acceleration limits, over the rows' own times (a
/// skipped slot makes a longer step). The trace prints 1e-5 deg, so each difference carries up
/// to 2e-5 deg of rounding.
inline void expect_within_limits(const Trace& tr, const std::string& device_path, std::size_t from = 0) {
  const auto cfg = host::load_device_file(device_path);
  ASSERT_TRUE(cfg) << cfg.error().what();
  const double round = 2e-5;
  int reported = 0;
  auto report = [&](std::size_t k, const AxisSpec& a, const std::string& what, double value, double limit) {
    if (++reported > 10) return;
    ADD_FAILURE() << "row " << k << " (t " << tr.t[k] << " s, " << tr.state[k] << "): axis " << a.name << " " << what
                  << " " << value << " beyond its limit " << limit;
  };
  // Each row's setpoint was planned one cycle earlier for the slot after it. Across a skipped
  // slot (a late wake-up) the rows' times no longer say when each setpoint takes effect, so
  // steps are judged where the slots before and after are consecutive (the limiter's own
  // tests cover skipped slots on a simulated clock).
  const double period = 1.0 / cfg->model.rate_hz;
  auto consecutive = [&](std::size_t k) { return k >= 1 && k < tr.size() && tr.t[k] - tr.t[k - 1] < 1.5 * period; };
  for (std::size_t k = from; k < tr.size(); ++k) {
    for (std::size_t i = 0; i < cfg->model.axes.size(); ++i) {
      const AxisSpec& a = cfg->model.axes[i];
      const double q = tr.cmd[k][i];
      if (!a.continuous && (q < a.min_rad * kDegPerRad - round || q > a.max_rad * kDegPerRad + round))
        report(k, a, "position [deg]", q, q < 0 ? a.min_rad * kDegPerRad : a.max_rad * kDegPerRad);
      // The first row of a following run is the measured pose of a drive that was not
      // following (it may have been coasting): the step into it is the drive's, not commanded.
      if (k == 0 || k + 1 >= tr.size() || !following(tr.state[k - 1]) || !following(tr.state[k]) ||
          !following(tr.state[k + 1]) || !consecutive(k) || !consecutive(k + 1))
        continue;
      const double v1 = (tr.cmd[k + 1][i] - q) / period;
      if (std::abs(v1) > a.max_vel_rad_s * kDegPerRad + round / period)
        report(k, a, "velocity [deg/s]", v1, a.max_vel_rad_s * kDegPerRad);
      if (k + 2 >= tr.size() || !following(tr.state[k + 2]) || !consecutive(k + 2)) continue;
      const double acc = (tr.cmd[k + 2][i] - 2 * tr.cmd[k + 1][i] + q) / (period * period);
      if (std::abs(acc) > a.max_acc_rad_s2 * kDegPerRad + 2 * round / (period * period))
        report(k, a, "acceleration [deg/s^2]", acc, a.max_acc_rad_s2 * kDegPerRad);
    }
  }
}

/// A stop (stop, SIGTERM) seen in the trace: it reached `stopping`, decelerated within the
/// limits, and ended disabled (idle).
inline void expect_stopped_within_limits(const Trace& tr, const std::string& device_path) {
  ASSERT_GT(tr.size(), 100u);
  const std::size_t stop = tr.first("stopping");
  ASSERT_LT(stop, tr.size()) << "never stopping";
  EXPECT_EQ(tr.state.back(), "idle") << "disabled at the end";
  expect_within_limits(tr, device_path, stop);
}

struct Daemon {
  TempFile device;
  std::string socket;
  std::string trace;
  std::string summary;  ///< written at exit
  std::unique_ptr<ChildProcess> process;

  explicit Daemon(const std::string& device_text, std::vector<std::string> extra = {})
      : device(device_text, "device.yaml"),
        socket(device.dir() + "/qservod.sock"),
        trace(device.dir() + "/trace.csv"),
        summary(device.dir() + "/summary.json") {
    std::vector<std::string> argv = {QSERVOD,   "--device", device.path(),    "--socket", socket,
                                     "--trace", trace,      "--summary-json", summary};
    argv.insert(argv.end(), extra.begin(), extra.end());
    process = std::make_unique<ChildProcess>(argv);
  }
  static std::string sim_gimbal() { return with_transport("devices/gimbal3.yaml", "{kind: sim}"); }

  [[nodiscard]] nlohmann::json ask(const nlohmann::json& r) {
    SocketClient c(socket);
    EXPECT_TRUE(c.connected()) << socket;
    return c.request(r);
  }
  /// Polls status until `state` (or the timeout); returns the last status.
  nlohmann::json wait_state(const std::string& state, double timeout_s) {
    SocketClient c(socket);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    nlohmann::json s;
    while (std::chrono::steady_clock::now() < deadline) {
      s = c.request({{"cmd", "status"}});
      if (s.is_object() && s.value("state", "") == state) return s;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return s;
  }
};

}  // namespace qservo::test
