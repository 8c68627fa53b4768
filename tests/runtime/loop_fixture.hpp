#pragma once
// The control loop on a simulated clock with the in-process simulated device: the clock is a
// variable the test advances, so a whole program runs in milliseconds and every run is the
// same. Checks read the records the loop emits, as the telemetry thread would.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "qservo/config/device_file.hpp"
#include "qservo/config/program_file.hpp"
#include "qservo/runtime/control_loop.hpp"
#include "qservo/runtime/play_plan.hpp"
#include "qservo/sim/sim_device.hpp"

namespace qservo::test {

class SimClock final : public runtime::MonotonicClock {
 public:
  /// t, plus (when jitter_ns > 0) a random delay up to jitter_ns on every read: the loop then
  /// measures exchanges that take a random time, as on a busy link.
  [[nodiscard]] DeviceTime now() const noexcept override {
    if (jitter_ns <= 0) return t;
    return t + DeviceTime{static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(jitter_ns))};
  }
  DeviceTime t{0};
  std::int64_t jitter_ns = 0;
  mutable std::mt19937_64 rng{1};
};

inline std::string config_path(const std::string& relative) { return std::string(QSERVO_CONFIG_DIR) + "/" + relative; }

struct LoopRig {
  host::DeviceConfig config;
  std::unique_ptr<sim::SimDevice> device;
  std::unique_ptr<KinematicChain> chain;
  SimClock clock;
  std::unique_ptr<runtime::ControlLoop> loop;
  std::vector<runtime::CycleRecord> records;
  std::vector<runtime::CommandAck> acks;
  std::vector<std::shared_ptr<const runtime::PlayPlan>> plans;
  std::int64_t period_ns = 0;
  std::uint32_t next_id = 1;
  bool keep_records = true;

  /// The device starts at `start_rad` (default: the program's first pose is 0, so start away
  /// from it and every run has an approach).
  explicit LoopRig(const std::string& device_file = "devices/gimbal3.yaml", sim::FaultPlan faults = {},
                   std::vector<double> start_rad = {0.2, -0.1, 0.15}) {
    auto c = host::load_device_file(config_path(device_file));
    if (!c) throw std::runtime_error(c.error().message);
    config = *c;
    start_rad.resize(config.model.axes.size(), 0.0);
    config.sim.start_rad = start_rad;
    auto d = sim::SimDevice::create(config.model, config.sim, faults, DeviceTime{0});
    if (!d) throw std::runtime_error(d.error().message);
    device = std::move(*d);
    auto ch = KinematicChain::build(config.model);
    if (!ch) throw std::runtime_error(ch.error().message);
    chain = std::make_unique<KinematicChain>(*ch);
    if (!device->configure(DeviceTime{0}, DeviceSettings{200})) throw std::runtime_error("configure");
    if (device->activate(DeviceTime{0}) != IoResult::kOk) throw std::runtime_error("activate");
    runtime::LoopConfig lc;
    lc.period_s = 1.0 / config.model.rate_hz;
    period_ns = static_cast<std::int64_t>(std::llround(lc.period_s * 1e9));
    loop = std::make_unique<runtime::ControlLoop>(*device, *chain, lc, clock);
  }

  [[nodiscard]] double period_s() const { return static_cast<double>(period_ns) * 1e-9; }
  [[nodiscard]] double now_s() const { return static_cast<double>(clock.t.count()) * 1e-9; }

  std::shared_ptr<const runtime::PlayPlan> plan(const std::string& program_file, bool retime = false) {
    auto p = host::load_program_file(config_path(program_file));
    if (!p) throw std::runtime_error(p.error().message);
    return plan(*p, retime);
  }
  std::shared_ptr<const runtime::PlayPlan> plan(const Program& p, bool retime = false) {
    auto r = runtime::prepare_plan(p, *chain, config.model, config.model.rate_hz, retime, "test");
    if (!r.ok()) throw std::runtime_error(r.refusal.message);
    plans.push_back(r.plan);
    return r.plan;
  }

  /// Queues a command; its ack arrives after the next cycle.
  std::uint32_t send(runtime::LoopCommand c) {
    c.id = next_id++;
    EXPECT_TRUE(loop->commands().push(c));
    return c.id;
  }
  std::uint32_t send(runtime::CommandKind kind) {
    runtime::LoopCommand c;
    c.kind = kind;
    return send(c);
  }
  std::uint32_t load(const std::shared_ptr<const runtime::PlayPlan>& p) {
    runtime::LoopCommand c;
    c.kind = runtime::CommandKind::kLoad;
    c.plan = p.get();
    return send(c);
  }
  /// The outcome of command `id` (runs one cycle when it has not been acknowledged yet).
  runtime::CommandOutcome outcome(std::uint32_t id) {
    for (int tries = 0; tries < 2; ++tries) {
      for (const auto& a : acks)
        if (a.id == id) return a.outcome;
      step();
    }
    ADD_FAILURE() << "command " << id << " not acknowledged";
    return runtime::CommandOutcome::kShuttingDown;
  }

  /// One cycle at the current time, then the clock moves one period on.
  const runtime::CycleRecord& step() {
    loop->cycle(clock.t);
    clock.t += DeviceTime{period_ns};
    runtime::CycleRecord r;
    runtime::CycleRecord last{};
    while (loop->records().pop(r)) {
      last = r;
      if (keep_records) records.push_back(r);
    }
    runtime::CommandAck a;
    while (loop->acks().pop(a)) acks.push_back(a);
    last_ = last;
    return last_;
  }
  void run_for(double seconds) {
    const auto n = static_cast<long>(std::ceil(seconds / period_s()));
    for (long i = 0; i < n; ++i) step();
  }
  /// Steps until `pred(record)` or the time limit; true when the predicate held.
  template <typename P>
  bool run_until(P pred, double limit_s) {
    const double end = now_s() + limit_s;
    while (now_s() < end) {
      if (pred(step())) return true;
    }
    return false;
  }
  bool run_until_state(runtime::LoopState s, double limit_s) {
    return run_until([s](const runtime::CycleRecord& r) { return r.state == s; }, limit_s);
  }
  [[nodiscard]] const runtime::CycleRecord& last() const { return last_; }

 private:
  runtime::CycleRecord last_{};
};

/// Worst step velocity and acceleration of the commanded setpoints, as fractions of each
/// axis's limits, over records [from, to); and whether every setpoint was within travel.
struct StepBounds {
  double velocity = 0.0;      ///< max over axes and steps of |v_k| / v_max
  double acceleration = 0.0;  ///< max of |v_k - v_{k-1}| / (a_max dt)
  bool within_travel = true;
};

inline StepBounds step_bounds(const std::vector<runtime::CycleRecord>& r, std::size_t from, std::size_t to,
                              const JointLimits& limits, double dt) {
  StepBounds b;
  for (std::size_t k = from; k < to && k < r.size(); ++k) {
    // Only setpoints the drive follows count (idle sends the measured position, disabled).
    for (Eigen::Index i = 0; i < limits.size(); ++i) {
      const auto a = static_cast<std::size_t>(i);
      const AxisLimits& L = limits[i];
      if (!L.within_travel(r[k].command_rad[a])) b.within_travel = false;
      if (k < from + 1) continue;
      const double v = (r[k].command_rad[a] - r[k - 1].command_rad[a]) / dt;
      b.velocity = std::max(b.velocity, std::abs(v) / L.max_vel_rad_s);
      if (k < from + 2) continue;
      const double v_prev = (r[k - 1].command_rad[a] - r[k - 2].command_rad[a]) / dt;
      b.acceleration = std::max(b.acceleration, std::abs(v - v_prev) / (L.max_acc_rad_s2 * dt));
    }
  }
  return b;
}

/// Index of the first record in `state` at or after `from` (records.size() when none).
inline std::size_t first_in(const std::vector<runtime::CycleRecord>& r, runtime::LoopState s, std::size_t from = 0) {
  for (std::size_t k = from; k < r.size(); ++k)
    if (r[k].state == s) return k;
  return r.size();
}

}  // namespace qservo::test
