// The simulated drive on its simulated clock: step responses within the limits, the state
// machine, the watchdog, travel limits, following error, quantisation and noise.
#include "qservo/sim/drive.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "qservo/base/units.hpp"
#include "qservo/protocol/register_codec.hpp"
#include "sim/sim_fixtures.hpp"
#include "support/seeded.hpp"

namespace qservo::sim {
namespace {
using namespace qservo::test;

SimParams params_for(const DeviceModel& m, SimParams p = {}) {
  auto v = validate(std::move(p), m);
  EXPECT_TRUE(v) << v.error().what();
  return *v;
}

/// A host that writes a command every `period` with a fresh heartbeat, and looks at the drive
/// after each step of the drive through `observe`.
struct Host {
  Drive& drive;
  DeviceTime period = 1ms;
  std::uint16_t heartbeat = 0;
  DeviceTime t{0};

  void run_for(DeviceTime duration, DeviceCommand c, bool fresh_heartbeats = true,
               const std::function<void(const Drive&)>& observe = {}) {
    const DeviceTime end = t + duration;
    while (t < end) {
      t += period;
      if (fresh_heartbeats) ++heartbeat;
      c.heartbeat = heartbeat;
      drive.command(t, c);
      if (observe) observe(drive);
    }
  }
};

struct StepStats {
  double max_vel = 0.0;
  double max_demand_acc = 0.0;
  double overshoot = 0.0;
  DeviceTime arrived{-1};
};

StepStats step_response(const DeviceModel& model, std::size_t axis, double from_deg, double to_deg, SimParams p = {}) {
  p.start_rad.assign(model.axes.size(), 0.0);
  p.start_rad[axis] = from_deg * kRadPerDeg;
  Drive d(model, params_for(model, p));
  Host host{d};
  DeviceCommand c;
  c.control = kEnable;
  for (std::size_t i = 0; i < model.axes.size(); ++i) c.position_rad[i] = p.start_rad[i];
  host.run_for(10ms, c);
  c.position_rad[axis] = to_deg * kRadPerDeg;
  StepStats s;
  double last_vd = d.axis(axis).demand_vel_rad_s();
  const DeviceTime t0 = host.t;
  const double dir = to_deg > from_deg ? 1.0 : -1.0;
  host.run_for(3s, c, true, [&](const Drive& dr) {
    const AxisDynamics& a = dr.axis(axis);
    s.max_vel = std::max(s.max_vel, std::abs(a.velocity_rad_s()));
    s.max_demand_acc = std::max(s.max_demand_acc, std::abs(a.demand_vel_rad_s() - last_vd) / 1e-3);
    last_vd = a.demand_vel_rad_s();
    s.overshoot = std::max(s.overshoot, dir * (a.position_rad() - to_deg * kRadPerDeg));
    if (s.arrived.count() < 0 &&
        std::abs(dr.feedback().position_rad[axis] - to_deg * kRadPerDeg) <= 0.0015 * kRadPerDeg)
      s.arrived = dr.now() - t0;
  });
  EXPECT_EQ(d.fault(), FaultCode::kNone);
  EXPECT_NEAR(d.feedback().position_rad[axis], to_deg * kRadPerDeg, 0.0015 * kRadPerDeg);
  return s;
}

// Time-optimal rest-to-rest move over `dist` with speed v and acceleration a [s].
double optimal_time(double dist, double v, double a) {
  if (dist * a <= v * v) return 2.0 * std::sqrt(dist / a);
  return dist / v + v / a;
}

TEST(DriveDynamics, StepResponseStaysWithinTheDriveLimits) {
  const DeviceModel m = pan_tilt_model();
  const SimParams p;
  const double v_max = 120 * kRadPerDeg * p.limit_margin;
  const double a_max = 400 * kRadPerDeg * p.limit_margin;
  const StepStats s = step_response(m, 0, 0.0, 100.0);
  EXPECT_LE(s.max_vel, v_max * 1.01);
  EXPECT_GT(s.max_vel, v_max * 0.95) << "a 100° move reaches the velocity limit";
  EXPECT_LE(s.max_demand_acc, a_max * 1.0001);
  EXPECT_LE(s.overshoot, 0.01 * kRadPerDeg);
  const double t_opt = optimal_time(100 * kRadPerDeg, v_max, a_max);
  EXPECT_GE(std::chrono::duration<double>(s.arrived).count(), t_opt - 0.002);
  EXPECT_LE(std::chrono::duration<double>(s.arrived).count(), t_opt + 0.1);
}

TEST(DriveDynamics, RandomStepsRespectLimitsAndSettle) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  const DeviceModel m = pan_tilt_model();
  const SimParams p;
  for (int k = 0; k < std::max(4, iterations() / 25); ++k) {
    const std::size_t axis = static_cast<std::size_t>(k % 2);
    const double lo = m.axes[axis].min_rad / kRadPerDeg;
    const double hi = m.axes[axis].max_rad / kRadPerDeg;
    const double from = uniform(rng, lo, hi);
    const double to = uniform(rng, lo, hi);
    SCOPED_TRACE("axis " + std::to_string(axis) + " from " + std::to_string(from) + " to " + std::to_string(to));
    const StepStats s = step_response(m, axis, from, to);
    EXPECT_LE(s.max_vel, m.axes[axis].max_vel_rad_s * p.limit_margin * 1.01);
    EXPECT_LE(s.max_demand_acc, m.axes[axis].max_acc_rad_s2 * p.limit_margin * 1.0001);
    EXPECT_LE(s.overshoot, 0.01 * kRadPerDeg);
  }
}

TEST(DriveDynamics, TracksAStreamedTrajectoryWithFeedforward) {
  // A host streaming a 0.5 Hz, 20° sine at 100 Hz with velocity feedforward, well inside the
  // limits: the drive extrapolates between setpoints and tracks within 0.025° (one 0.25 ms
  // integration step at 63 °/s is 0.016°; extrapolating 10 ms at 197 °/s² misses by 0.01°).
  const DeviceModel m = pan_tilt_model();
  Drive d(m, params_for(m));
  double max_err = 0.0;
  std::uint16_t hb = 0;
  const double w = 2 * std::numbers::pi * 0.5;
  for (int k = 0; k <= 400; ++k) {
    const double t = k * 0.01;
    DeviceCommand c = command(kEnable, ++hb);
    c.position_rad[0] = 20 * kRadPerDeg * std::sin(w * t);
    c.velocity_rad_s[0] = 20 * kRadPerDeg * w * std::cos(w * t);
    d.command(DeviceTime(10ms * k), c);
    if (t > 0.5) max_err = std::max(max_err, std::abs(d.axis(0).position_rad() - c.position_rad[0]));
  }
  EXPECT_EQ(d.fault(), FaultCode::kNone);
  EXPECT_LT(max_err, 0.025 * kRadPerDeg);
}

TEST(DriveDynamics, FeedbackIsQuantisedToOneMillidegree) {
  const DeviceModel m = pan_tilt_model();
  Drive d(m, params_for(m));
  d.command(1ms, command(kEnable, 1, 12.3456789, -3.21));
  d.command(1s, command(kEnable, 2, 12.3456789, -3.21));
  for (std::size_t i = 0; i < 2; ++i) {
    const double mdeg = d.feedback().position_rad[i] * codec::kMdegPerRad;
    EXPECT_NEAR(mdeg, std::round(mdeg), 1e-6);
  }
  EXPECT_NEAR(d.feedback().position_rad[0] / kRadPerDeg, 12.346, 1e-9);
}

TEST(DriveDynamics, NoiseIsSeededAndHasTheConfiguredSpread) {
  const DeviceModel m = pan_tilt_model();
  SimParams p;
  p.noise_mdeg = 5.0;
  p.seed = 42;
  auto sample = [&](std::uint64_t seed) {
    SimParams q = p;
    q.seed = seed;
    Drive d(m, params_for(m, q));
    std::vector<double> v;
    for (int k = 1; k <= 4000; ++k) {
      d.advance_to(DeviceTime(std::chrono::microseconds(250 * k)));
      v.push_back(d.feedback().position_rad[0] * codec::kMdegPerRad);
    }
    return v;
  };
  const auto a = sample(42);
  const auto b = sample(42);
  const auto c = sample(43);
  EXPECT_EQ(a, b) << "the same seed replays the same noise";
  EXPECT_NE(a, c);
  double sum2 = 0;
  for (double x : a) sum2 += x * x;  // the axis is at rest at 0
  const double rms = std::sqrt(sum2 / static_cast<double>(a.size()));
  EXPECT_NEAR(rms, 5.0, 0.5);  // 4000 samples: the spread of the estimate is ~1 %, plus rounding
}

TEST(DriveDynamics, WeakMotorTripsFollowingError) {
  // 0.004 N·m on 0.001 kg·m² is 229 °/s²: below the 480 °/s² the profile asks for.
  const DeviceModel m = pan_tilt_model();
  SimParams p;
  p.torque_limit_nm = 0.004;
  Drive d(m, params_for(m, p));
  Host host{d};
  double max_torque = 0.0;
  host.run_for(2s, command(kEnable, 0, 90.0), true,
               [&](const Drive& dr) { max_torque = std::max(max_torque, std::abs(dr.axis(0).last_torque_nm())); });
  EXPECT_EQ(d.fault(), FaultCode::kFollowingError);
  EXPECT_TRUE(d.feedback().has(StatusBit::kFault));
  EXPECT_LE(max_torque, 0.004 + 1e-12) << "the torque limit holds";
  // With the window off, the same motor gets there late but without a fault.
  p.following_error_deg = 0.0;
  Drive slow(m, params_for(m, p));
  Host h2{slow};
  h2.run_for(4s, command(kEnable, 0, 90.0));
  EXPECT_EQ(slow.fault(), FaultCode::kNone);
  EXPECT_NEAR(slow.axis(0).position_rad(), 90 * kRadPerDeg, 0.01 * kRadPerDeg);
}

TEST(DriveStateMachine, EnableNeedsARisingEdgeAndDisableCoasts) {
  const DeviceModel m = pan_tilt_model();
  Drive d(m, params_for(m));
  EXPECT_EQ(d.state(), DriveState::kDisabled);
  EXPECT_EQ(d.feedback().status, 0);
  EXPECT_EQ(d.feedback().axis_count, 2);
  Host host{d};
  host.run_for(10ms, command(kEnable, 0));
  EXPECT_EQ(d.state(), DriveState::kEnabled);
  EXPECT_TRUE(d.feedback().has(StatusBit::kEnabled));
  host.run_for(200ms, command(kEnable, 0, 20.0));
  EXPECT_TRUE(d.feedback().has(StatusBit::kMoving));
  host.run_for(1ms, command(0, 0, 20.0));
  EXPECT_EQ(d.state(), DriveState::kDisabled);
  EXPECT_FALSE(d.feedback().has(StatusBit::kEnabled));
  host.run_for(1ms, command(0, 0, 20.0));
  EXPECT_EQ(d.axis(0).last_torque_nm(), 0.0) << "power stage off";
  EXPECT_TRUE(d.feedback().has(StatusBit::kMoving)) << "coasting";
  host.run_for(3s, command(0, 0, 20.0));
  EXPECT_FALSE(d.feedback().has(StatusBit::kMoving)) << "friction stops a coasting axis";
  // A new enable edge powers up again, from wherever the axis coasted to.
  host.run_for(10ms, command(kEnable, 0, 20.0));
  EXPECT_EQ(d.state(), DriveState::kEnabled);
}

TEST(DriveStateMachine, QuickStopDeceleratesHoldsAndResumes) {
  const DeviceModel m = pan_tilt_model();
  const SimParams p;
  Drive d(m, params_for(m));
  Host host{d};
  host.run_for(10ms, command(kEnable, 0));
  host.run_for(400ms, command(kEnable, 0, 150.0));
  const double v0 = d.axis(0).velocity_rad_s();
  ASSERT_GT(v0, 100 * kRadPerDeg);
  double last_vd = d.axis(0).demand_vel_rad_s();
  double max_dec = 0.0;
  host.run_for(1s, command(kEnable | kQuickStop, 0, 150.0), true, [&](const Drive& dr) {
    max_dec = std::max(max_dec, std::abs(dr.axis(0).demand_vel_rad_s() - last_vd) / 1e-3);
    last_vd = dr.axis(0).demand_vel_rad_s();
  });
  EXPECT_EQ(d.state(), DriveState::kQuickStop);
  EXPECT_TRUE(d.feedback().has(StatusBit::kQuickStop));
  EXPECT_TRUE(d.feedback().has(StatusBit::kEnabled));
  EXPECT_FALSE(d.feedback().has(StatusBit::kMoving));
  EXPECT_LE(max_dec, 400 * kRadPerDeg * p.limit_margin * 1.0001);
  const double held = d.axis(0).position_rad();
  EXPECT_LT(held, 150 * kRadPerDeg);
  host.run_for(500ms, command(kEnable | kQuickStop, 0, 150.0));
  EXPECT_NEAR(d.axis(0).position_rad(), held, 0.001 * kRadPerDeg) << "holds";
  host.run_for(2s, command(kEnable, 0, 150.0));
  EXPECT_EQ(d.state(), DriveState::kEnabled);
  EXPECT_NEAR(d.feedback().position_rad[0], 150 * kRadPerDeg, 0.0015 * kRadPerDeg) << "resumes towards the target";
}

TEST(DriveWatchdog, TripsWithinWatchdogPlusTwentyMillisecondsOnTheSimulatedClock) {
  const DeviceModel m = pan_tilt_model();
  for (const int wd : {50, 200, 1000}) {
    SCOPED_TRACE("watchdog_ms " + std::to_string(wd));
    Drive d(m, params_for(m));
    d.set_watchdog_ms(DeviceTime{0}, static_cast<std::uint16_t>(wd));
    Host host{d};
    host.run_for(100ms, command(kEnable, 0, 30.0));  // fresh heartbeats: healthy
    ASSERT_EQ(d.fault(), FaultCode::kNone);
    const DeviceTime last_change = host.t;
    DeviceTime tripped{-1};
    host.run_for(std::chrono::milliseconds(wd + 100), command(kEnable, 0, 30.0), false, [&](const Drive& dr) {
      if (tripped.count() < 0 && dr.feedback().has(StatusBit::kWatchdog)) tripped = dr.now();
    });
    ASSERT_GE(tripped.count(), 0) << "the watchdog never tripped";
    EXPECT_GE(tripped - last_change, std::chrono::milliseconds(wd)) << "not before watchdog_ms";
    EXPECT_LE(tripped - last_change, std::chrono::milliseconds(wd + 20));
    EXPECT_EQ(d.feedback().fault, FaultCode::kWatchdog);
    EXPECT_TRUE(d.feedback().has(StatusBit::kFault));
    EXPECT_FALSE(d.feedback().has(StatusBit::kEnabled));
  }
}

TEST(DriveWatchdog, DeceleratesHoldsAndClearsAfterResetAndFreshHeartbeats) {
  const DeviceModel m = pan_tilt_model();
  Drive d(m, params_for(m));
  Host host{d};
  host.run_for(10ms, command(kEnable, 0));
  host.run_for(300ms, command(kEnable, 0, 160.0));  // moving fast when the host goes quiet
  host.run_for(1500ms, command(kEnable, 0, 160.0), false);
  ASSERT_EQ(d.fault(), FaultCode::kWatchdog);
  const double held = d.axis(0).position_rad();
  EXPECT_LT(held, 160 * kRadPerDeg) << "it stopped instead of finishing the move";
  host.run_for(300ms, command(kEnable, 0, 160.0), false);
  EXPECT_NEAR(d.axis(0).position_rad(), held, 0.001 * kRadPerDeg) << "and holds";
  EXPECT_FALSE(d.feedback().has(StatusBit::kMoving));

  // Reset with the enable bit still set: fault cleared, but the drive waits for a new enable.
  host.run_for(5ms, command(kEnable | kReset, 0, held / kRadPerDeg));
  EXPECT_EQ(d.fault(), FaultCode::kNone);
  EXPECT_FALSE(d.feedback().has(StatusBit::kWatchdog));
  EXPECT_EQ(d.state(), DriveState::kDisabled);
  host.run_for(5ms, command(0, 0, held / kRadPerDeg));
  host.run_for(1s, command(kEnable, 0, held / kRadPerDeg));
  EXPECT_EQ(d.state(), DriveState::kEnabled) << "fresh heartbeats keep it enabled";
  EXPECT_EQ(d.fault(), FaultCode::kNone);
}

TEST(DriveWatchdog, ArmingOrChangingTheWindowStartsAFreshOne) {
  // Commissioning by hand: watchdog off, enable, no heartbeat for a second, then arm 200 ms.
  const DeviceModel m = pan_tilt_model();
  Drive d(m, params_for(m));
  d.set_watchdog_ms(DeviceTime{0}, 0);
  Host host{d};
  host.run_for(10ms, command(kEnable, 0));
  host.run_for(1s, command(kEnable, 0), false);
  ASSERT_EQ(d.state(), DriveState::kEnabled);
  d.set_watchdog_ms(host.t, 200);
  const DeviceTime armed = host.t;
  DeviceTime tripped{-1};
  const auto watch = [&](const Drive& dr) {
    if (tripped.count() < 0 && dr.fault() == FaultCode::kWatchdog) tripped = dr.now();
  };
  host.run_for(150ms, command(kEnable, 0), false, watch);
  EXPECT_EQ(d.fault(), FaultCode::kNone) << "the window starts at the arming write, not at the last heartbeat";
  host.run_for(100ms, command(kEnable, 0), false, watch);
  ASSERT_GE(tripped.count(), 0) << "and it still trips once the window has passed";
  EXPECT_GE(tripped - armed, 200ms);
  EXPECT_LE(tripped - armed, 201ms);

  // Changing a running window (here 300 -> 100 after 250 ms of silence) starts a fresh one too.
  Drive e(m, params_for(m));
  e.set_watchdog_ms(DeviceTime{0}, 300);
  Host h2{e};
  h2.run_for(10ms, command(kEnable, 0));
  h2.run_for(250ms, command(kEnable, 0), false);
  e.set_watchdog_ms(h2.t, 100);
  h2.run_for(90ms, command(kEnable, 0), false);
  EXPECT_EQ(e.fault(), FaultCode::kNone) << "a shorter window does not trip on silence from before it";
  h2.run_for(20ms, command(kEnable, 0), false);
  EXPECT_EQ(e.fault(), FaultCode::kWatchdog);

  // Writing the value it already has is no change: it does not extend the window.
  Drive g(m, params_for(m));
  g.set_watchdog_ms(DeviceTime{0}, 200);
  Host h3{g};
  h3.run_for(10ms, command(kEnable, 0));
  h3.run_for(150ms, command(kEnable, 0), false);
  g.set_watchdog_ms(h3.t, 200);
  h3.run_for(70ms, command(kEnable, 0), false);
  EXPECT_EQ(g.fault(), FaultCode::kWatchdog) << "rewriting the same window is not a heartbeat";
}

TEST(DriveWatchdog, ZeroTurnsItOffAndDisabledDrivesDoNotTrip) {
  const DeviceModel m = pan_tilt_model();
  Drive d(m, params_for(m));
  Host host{d};
  host.run_for(2s, command(0, 0), false);
  EXPECT_EQ(d.fault(), FaultCode::kNone) << "disabled: nothing to protect";
  d.set_watchdog_ms(host.t, 0);
  host.run_for(10ms, command(kEnable, 0));
  host.run_for(2s, command(kEnable, 0), false);
  EXPECT_EQ(d.fault(), FaultCode::kNone);
  EXPECT_EQ(d.state(), DriveState::kEnabled);
}

TEST(DriveLimits, TargetBeyondATravelLimitStopsInsideAndReportsFault3) {
  const DeviceModel m = pan_tilt_model();
  Drive d(m, params_for(m));
  Host host{d};
  host.run_for(10ms, command(kEnable, 0));
  host.run_for(200ms, command(kEnable, 0, 0.0, -60.0));  // tilt heading for -60°
  double min_tilt = 0.0;
  host.run_for(2s, command(kEnable, 0, 0.0, -95.0), true,
               [&](const Drive& dr) { min_tilt = std::min(min_tilt, dr.axis(1).position_rad()); });
  EXPECT_EQ(d.fault(), FaultCode::kLimit);
  EXPECT_TRUE(d.feedback().has(StatusBit::kAtLimit));
  EXPECT_TRUE(d.feedback().has(StatusBit::kFault));
  EXPECT_GE(min_tilt, -90 * kRadPerDeg) << "never beyond the limit";
  EXPECT_FALSE(d.feedback().has(StatusBit::kMoving));
  // A reset with the target still outside trips again once enabled; inside, it recovers.
  host.run_for(5ms, command(kReset, 0, 0.0, -95.0));
  EXPECT_EQ(d.fault(), FaultCode::kNone);
  host.run_for(5ms, command(kEnable, 0, 0.0, -95.0));
  EXPECT_EQ(d.fault(), FaultCode::kLimit);
  host.run_for(5ms, command(kReset, 0, 0.0, -80.0));
  host.run_for(1s, command(kEnable, 0, 0.0, -80.0));
  EXPECT_EQ(d.fault(), FaultCode::kNone);
  EXPECT_NEAR(d.feedback().position_rad[1], -80 * kRadPerDeg, 0.0015 * kRadPerDeg);
  EXPECT_FALSE(d.feedback().has(StatusBit::kAtLimit));
}

// A host that clamps at a limit sends exactly the limit, which reaches the drive rounded to the
// register's millidegree and may decode a hair outside it: that must not trip fault 3.
TEST(DriveLimits, ATargetExactlyAtALimitAfterTheRegisterRoundTripIsAccepted) {
  for (const double limit_deg : {39.0, 78.0, 87.0, 156.0, 165.0, 12.3456}) {
    DeviceModel m = pan_tilt_model();
    m.axes[0].max_rad = limit_deg * kRadPerDeg;
    Drive d(m, params_for(m));
    Host host{d};
    host.run_for(10ms, command(kEnable, 0));
    DeviceCommand at_limit = command(kEnable, 0);
    at_limit.position_rad[0] = codec::mdeg_to_rad(codec::rad_to_mdeg(m.axes[0].max_rad));  // as it crosses the wire
    host.run_for(3s, at_limit);
    EXPECT_EQ(d.fault(), FaultCode::kNone) << limit_deg;
    EXPECT_NEAR(d.feedback().position_rad[0], m.axes[0].max_rad, 0.0015 * kRadPerDeg) << limit_deg;
  }
}

TEST(DriveLimits, ContinuousAxesHaveNone) {
  const DeviceModel m = continuous_pan_model();
  Drive d(m, params_for(m));
  Host host{d};
  host.run_for(10ms, command(kEnable, 0));
  host.run_for(8s, command(kEnable, 0, 720.0));
  EXPECT_EQ(d.fault(), FaultCode::kNone);
  EXPECT_NEAR(d.feedback().position_rad[0], 720 * kRadPerDeg, 0.0015 * kRadPerDeg);
}

TEST(DriveFaults, DriveFaultLatchesUntilReset) {
  const DeviceModel m = pan_tilt_model();
  Drive d(m, params_for(m));
  Host host{d};
  host.run_for(10ms, command(kEnable, 0));
  d.raise_drive_fault();
  EXPECT_EQ(d.feedback().fault, FaultCode::kDriveFault);
  d.raise_drive_fault();  // a second fault does not overwrite the first report
  host.run_for(10ms, command(kEnable, 0));
  EXPECT_EQ(d.state(), DriveState::kFault);
  host.run_for(10ms, command(kEnable | kReset, 0));
  EXPECT_EQ(d.fault(), FaultCode::kNone);
}

TEST(DriveFaults, FrozenFeedbackKeepsStatusLive) {
  const DeviceModel m = pan_tilt_model();
  Drive d(m, params_for(m));
  Host host{d};
  host.run_for(10ms, command(kEnable, 0));
  d.freeze_feedback(true);
  host.run_for(1s, command(kEnable, 0, 10.0));
  EXPECT_NEAR(d.axis(0).position_rad(), 10 * kRadPerDeg, 0.001 * kRadPerDeg) << "the axis moved";
  EXPECT_EQ(d.feedback().position_rad[0], 0.0) << "the feedback did not";
  EXPECT_EQ(d.feedback().heartbeat_echo, host.heartbeat) << "the echo is live";
  d.freeze_feedback(false);
  host.run_for(1ms, command(kEnable, 0, 10.0));
  EXPECT_NEAR(d.feedback().position_rad[0], 10 * kRadPerDeg, 0.0015 * kRadPerDeg);
}

TEST(DriveParams, ValidationNamesTheField) {
  const DeviceModel m = pan_tilt_model();
  auto err = [&](auto change) {
    SimParams p;
    change(p);
    auto v = validate(p, m);
    return v ? std::string("(ok)") : v.error().what();
  };
  EXPECT_EQ(err([](SimParams&) {}), "(ok)");
  EXPECT_EQ(err([](SimParams& p) { p.inertia_kg_m2 = 0; }), "inertia_kg_m2: must be positive");
  EXPECT_EQ(err([](SimParams& p) { p.limit_margin = 0.5; }), "limit_margin: must be in [1, 10]");
  EXPECT_EQ(err([](SimParams& p) { p.position_gain_per_s = 300; }),
            "position_gain_per_s: must be at most half of velocity_gain_per_s, or the loops fight");
  EXPECT_EQ(err([](SimParams& p) { p.start_rad = {0.0}; }), "start_deg: needs one angle per axis (2)");
  EXPECT_EQ(err([](SimParams& p) {
              p.start_rad = {0.0, 1.0};
            }),
            "start_deg: axis tilt starts outside its travel limits");
  EXPECT_EQ(err([](SimParams& p) {
              p.velocity_gain_per_s = 2000;
            }).rfind("velocity_gain_per_s: must be at most 0.25 / step", 0),
            0u);
}

}  // namespace
}  // namespace qservo::sim
