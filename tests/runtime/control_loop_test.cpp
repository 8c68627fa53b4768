// The control loop's lifecycle and safety rules, on a simulated clock with the in-process
// simulated gimbal (tests/runtime/loop_fixture.hpp).
#include <gtest/gtest.h>

#include "qservo/base/units.hpp"
#include "runtime/loop_fixture.hpp"
#include "support/seeded.hpp"

namespace qservo {
namespace {
using runtime::CommandKind;
using runtime::CommandOutcome;
using runtime::LoopState;
using runtime::PlayResult;
using test::LoopRig;

// Rounding of the limits' own arithmetic (and the 1 mdeg feedback quantisation a start from
// the measured pose inherits).
constexpr double kSlack = 1.0 + 1e-6;

double rms_deg(const std::vector<runtime::CycleRecord>& r) {
  double s = 0;
  int n = 0;
  for (const auto& x : r)
    if (x.playing_sample) {
      s += x.pointing_error_rad * x.pointing_error_rad;
      ++n;
    }
  return n ? std::sqrt(s / n) * kDegPerRad : -1.0;
}
double max_deg(const std::vector<runtime::CycleRecord>& r) {
  double m = 0;
  for (const auto& x : r)
    if (x.playing_sample) m = std::max(m, x.pointing_error_rad * kDegPerRad);
  return m;
}

TEST(ControlLoop, IdleUntilToldThenApproachesPlaysAndHolds) {
  LoopRig rig;
  rig.run_for(0.1);
  EXPECT_EQ(rig.last().state, LoopState::kIdle);
  EXPECT_EQ(rig.outcome(rig.send(CommandKind::kStart)), CommandOutcome::kNoProgram);
  const auto demo = rig.plan("programs/demo.yaml", true);
  EXPECT_EQ(rig.outcome(rig.load(demo)), CommandOutcome::kAccepted);
  EXPECT_EQ(rig.last().state, LoopState::kIdle) << "loading plays nothing";
  const std::size_t started = rig.records.size();
  EXPECT_EQ(rig.outcome(rig.send(CommandKind::kStart)), CommandOutcome::kAccepted);
  const std::size_t moving = rig.records.size() - 1;  // the record whose exchange sent the first setpoint
  ASSERT_TRUE(rig.run_until_state(LoopState::kPlaying, 10.0));
  ASSERT_TRUE(rig.run_until_state(LoopState::kHolding, demo->duration_s + 1.0));
  EXPECT_EQ(rig.last().last_result, PlayResult::kCompleted);
  // Every state in order, none skipped, none revisited.
  std::vector<LoopState> seen;
  for (std::size_t k = started; k < rig.records.size(); ++k)
    if (seen.empty() || seen.back() != rig.records[k].state) seen.push_back(rig.records[k].state);
  EXPECT_EQ(seen, (std::vector<LoopState>{LoopState::kApproaching, LoopState::kPlaying, LoopState::kHolding}));
  EXPECT_EQ(rig.records[started - 1].state, LoopState::kIdle);
  const auto b = test::step_bounds(rig.records, moving, rig.records.size(), rig.chain->limits(), rig.period_s());
  EXPECT_TRUE(b.within_travel);
  EXPECT_LE(b.velocity, kSlack);
  EXPECT_LE(b.acceleration, kSlack);
  // Tracking on the simulated drive (docs/reference/targets.md: RMS <= 0.05 deg, max <= 0.2 deg).
  EXPECT_LE(rms_deg(rig.records), 0.05);
  EXPECT_LE(max_deg(rig.records), 0.2);
  EXPECT_GT(rms_deg(rig.records), 0.0);
}

TEST(ControlLoop, FirstSetpointAfterStartIsTheMeasuredPose) {
  LoopRig rig("devices/gimbal3.yaml", {}, {0.3, -0.1, 0.2});
  rig.run_for(0.05);
  rig.load(rig.plan("programs/demo.yaml", true));
  rig.send(CommandKind::kStart);
  ASSERT_TRUE(rig.run_until_state(LoopState::kApproaching, 1.0));
  const std::size_t started = rig.records.size();
  const runtime::CycleRecord before = rig.last();
  const runtime::CycleRecord& first = rig.step();  // carries the first setpoint of the approach
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(first.command_rad[i], before.feedback_rad[i], 1e-12) << i;
  EXPECT_NEAR(before.feedback_rad[0], 0.3, 1e-4);
  ASSERT_TRUE(rig.run_until_state(LoopState::kPlaying, 10.0));
  const auto b = test::step_bounds(rig.records, started, rig.records.size(), rig.chain->limits(), rig.period_s());
  EXPECT_LE(b.velocity, kSlack);
  EXPECT_LE(b.acceleration, kSlack);
}

TEST(ControlLoop, StopMidSegmentDeceleratesWithinTheLimitsThenHolds) {
  LoopRig rig;
  const auto demo = rig.plan("programs/demo.yaml", true);
  rig.load(demo);
  rig.send(CommandKind::kStart);
  ASSERT_TRUE(rig.run_until_state(LoopState::kPlaying, 10.0));
  // The whip pan (between keys 2 and 3) is the fastest stretch.
  ASSERT_TRUE(rig.run_until([](const runtime::CycleRecord& r) { return r.program_t_s >= 3.2; }, 10.0));
  const std::size_t from = rig.records.size();
  EXPECT_EQ(rig.outcome(rig.send(CommandKind::kStop)), CommandOutcome::kAccepted);
  EXPECT_EQ(rig.last().state, LoopState::kStopping);
  ASSERT_TRUE(rig.run_until_state(LoopState::kHolding, 5.0));
  rig.run_for(0.2);
  EXPECT_EQ(rig.last().last_result, PlayResult::kStopped);
  const auto b = test::step_bounds(rig.records, from - 2, rig.records.size(), rig.chain->limits(), rig.period_s());
  EXPECT_LE(b.acceleration, kSlack);
  EXPECT_LE(b.velocity, kSlack);
  // At rest: the last setpoints do not move.
  const auto& r = rig.records;
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(r[r.size() - 1].command_rad[i], r[r.size() - 2].command_rad[i]);
}

TEST(ControlLoop, LoadAndGotoWhileMovingSpliceWithoutAStep) {
  LoopRig rig;
  const auto demo = rig.plan("programs/demo.yaml", true);
  const auto zenith = rig.plan("programs/zenith_pass.yaml", true);
  rig.load(demo);
  rig.send(CommandKind::kStart);
  ASSERT_TRUE(rig.run_until_state(LoopState::kPlaying, 10.0));
  ASSERT_TRUE(rig.run_until([](const runtime::CycleRecord& r) { return r.program_t_s >= 3.3; }, 10.0));
  const std::size_t splice = rig.records.size();
  EXPECT_EQ(rig.outcome(rig.load(zenith)), CommandOutcome::kAccepted);
  EXPECT_EQ(rig.last().state, LoopState::kApproaching) << "spliced into the new program's approach";
  ASSERT_TRUE(rig.run_until_state(LoopState::kPlaying, 10.0));
  EXPECT_EQ(rig.last().plan_id, zenith->id);
  rig.run_for(1.0);
  // A goto in the middle of the new program.
  runtime::LoopCommand g;
  g.kind = CommandKind::kGoto;
  g.target_rad = {0.5, 0.1, -0.3};
  EXPECT_EQ(rig.outcome(rig.send(g)), CommandOutcome::kAccepted);
  ASSERT_TRUE(rig.run_until_state(LoopState::kHolding, 10.0));
  rig.run_for(0.5);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(rig.last().feedback_rad[i], g.target_rad[i], 2e-4) << i;
  const auto b = test::step_bounds(rig.records, splice - 3, rig.records.size(), rig.chain->limits(), rig.period_s());
  EXPECT_TRUE(b.within_travel);
  EXPECT_LE(b.velocity, kSlack);
  EXPECT_LE(b.acceleration, kSlack);
}

TEST(ControlLoop, AnApproachLandsOnItsTargetWhenTheExchangeTimeJitters) {
  // Exchanges of 0 to 2 ms at random (a busy TCP link) move the loop's latency estimate every
  // cycle; the approach, a move at the acceleration limit, must still end at rest on the
  // program's first pose, not past it.
  LoopRig rig("devices/gimbal3.yaml", {}, {-0.27, 0.07, 0.6});
  rig.clock.jitter_ns = 2'000'000;
  rig.clock.rng = test::seeded_rng();
  const auto demo = rig.plan("programs/demo.yaml", true);
  rig.run_for(0.1);
  rig.load(demo);
  rig.send(CommandKind::kStart);
  ASSERT_TRUE(rig.run_until_state(LoopState::kApproaching, 1.0));
  const std::size_t from = rig.records.size();
  ASSERT_TRUE(rig.run_until_state(LoopState::kPlaying, 10.0));
  const auto s0 = demo->trajectory->sample_velocity(0.0);
  JointVector start = JointVector::Zero(3);
  for (Eigen::Index i = 0; i < 3; ++i) start[i] = rig.records[from].command_rad[static_cast<std::size_t>(i)];
  const IkSolution first = rig.chain->solve(s0.q, start);
  // Every approach setpoint lies between where it began and the target, axis by axis.
  for (std::size_t k = from; k < rig.records.size(); ++k)
    for (std::size_t i = 0; i < 3; ++i) {
      const double a = start[static_cast<Eigen::Index>(i)], b = first.joints_rad[static_cast<Eigen::Index>(i)];
      EXPECT_LE(rig.records[k].command_rad[i], std::max(a, b) + 1e-9)
          << "row " << k << " axis " << i << " " << test::seed_note();
      EXPECT_GE(rig.records[k].command_rad[i], std::min(a, b) - 1e-9) << "row " << k << " axis " << i;
    }
  const auto b = test::step_bounds(rig.records, from, rig.records.size(), rig.chain->limits(), rig.period_s());
  EXPECT_LE(b.velocity, kSlack);
  EXPECT_LE(b.acceleration, kSlack);
}

TEST(ControlLoop, GotoTakesTheRequestedDurationAndRefusesTargetsOutsideTravel) {
  LoopRig rig;
  runtime::LoopCommand g;
  g.kind = CommandKind::kGoto;
  g.target_rad = {0.2, 0.0, 0.0};
  g.duration_s = 3.0;
  const double t0 = rig.now_s();
  EXPECT_EQ(rig.outcome(rig.send(g)), CommandOutcome::kAccepted);
  ASSERT_TRUE(rig.run_until_state(LoopState::kHolding, 10.0));
  EXPECT_NEAR(rig.now_s() - t0, 3.0, 0.2);
  g.target_rad = {0.0, 1.5, 0.0};  // roll travel is ±45°
  EXPECT_EQ(rig.outcome(rig.send(g)), CommandOutcome::kBadTarget);
}

TEST(ControlLoop, PauseRestsOnThePathAndResumeCompletes) {
  LoopRig rig;
  const auto demo = rig.plan("programs/demo.yaml", true);
  rig.run_for(0.05);  // idle first: the first exchange ever has no measured pose to send
  rig.load(demo);
  const std::size_t started = rig.records.size();
  rig.send(CommandKind::kStart);
  EXPECT_EQ(rig.outcome(rig.send(CommandKind::kPause)), CommandOutcome::kNotPlaying);
  ASSERT_TRUE(rig.run_until([](const runtime::CycleRecord& r) { return r.program_t_s >= 1.0; }, 10.0));
  EXPECT_EQ(rig.outcome(rig.send(CommandKind::kPause)), CommandOutcome::kAccepted);
  rig.run_for(1.5);
  EXPECT_EQ(rig.last().state, LoopState::kPaused);
  const double tau = rig.last().program_t_s;
  rig.run_for(0.5);
  EXPECT_EQ(rig.last().program_t_s, tau) << "paused: program time stands still";
  const auto& r = rig.records;
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(r[r.size() - 1].command_rad[i], r[r.size() - 2].command_rad[i]);
  EXPECT_EQ(rig.outcome(rig.send(CommandKind::kResume)), CommandOutcome::kAccepted);
  ASSERT_TRUE(rig.run_until_state(LoopState::kHolding, demo->duration_s + 2.0));
  EXPECT_EQ(rig.last().last_result, PlayResult::kCompleted);
  const auto b = test::step_bounds(rig.records, started, rig.records.size(), rig.chain->limits(), rig.period_s());
  EXPECT_LE(b.velocity, kSlack);
  EXPECT_LE(b.acceleration, kSlack);
}

TEST(ControlLoop, StartAtBeginsWithinOnePeriodOfIt) {
  for (double at_s : {3.0, 3.0011, 7.3333}) {
    SCOPED_TRACE(at_s);
    LoopRig rig;
    rig.load(rig.plan("programs/demo.yaml", true));
    runtime::LoopCommand c;
    c.kind = CommandKind::kStart;
    c.has_start_at = true;
    c.start_at_ns = static_cast<std::int64_t>(at_s * 1e9);
    rig.send(c);
    ASSERT_TRUE(rig.run_until([](const runtime::CycleRecord& r) { return r.waiting_for_start; }, 5.0));
    EXPECT_EQ(rig.last().state, LoopState::kApproaching);
    ASSERT_TRUE(rig.run_until_state(LoopState::kPlaying, 10.0));
    ASSERT_TRUE(rig.last().has_start_error);
    EXPECT_GE(rig.last().start_error_s, 0.0);
    EXPECT_LT(rig.last().start_error_s, rig.period_s());
  }
}

TEST(ControlLoop, DriveFaultHoldsUntilResetThenApproachesAgainFromTheMeasuredPose) {
  sim::FaultPlan faults;
  faults.drive_fault_at = DeviceTime{static_cast<std::int64_t>(4.0e9)};
  LoopRig rig("devices/gimbal3.yaml", faults);
  const auto demo = rig.plan("programs/demo.yaml", true);
  rig.load(demo);
  rig.send(CommandKind::kStart);
  ASSERT_TRUE(rig.run_until_state(LoopState::kFault, 6.0));
  EXPECT_EQ(rig.last().cause, runtime::FaultCause::kDeviceFault);
  EXPECT_EQ(rig.last().device_fault, FaultCode::kDriveFault);
  EXPECT_EQ(rig.last().last_result, PlayResult::kFault);
  EXPECT_EQ(rig.outcome(rig.send(CommandKind::kStart)), CommandOutcome::kFaulted);
  rig.run_for(1.0);
  EXPECT_EQ(rig.last().state, LoopState::kFault) << "no recovery without a reset";
  EXPECT_EQ(rig.outcome(rig.send(CommandKind::kReset)), CommandOutcome::kAccepted);
  ASSERT_TRUE(rig.run_until_state(LoopState::kIdle, 1.0));
  const std::size_t again = rig.records.size();
  rig.send(CommandKind::kStart);
  ASSERT_TRUE(rig.run_until_state(LoopState::kApproaching, 1.0));
  const runtime::CycleRecord before = rig.last();
  const runtime::CycleRecord& first = rig.step();
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(first.command_rad[i], before.feedback_rad[i], 1e-12);
  ASSERT_TRUE(rig.run_until_state(LoopState::kHolding, demo->duration_s + 10.0));
  EXPECT_EQ(rig.last().last_result, PlayResult::kCompleted);
  const auto b = test::step_bounds(rig.records, again, rig.records.size(), rig.chain->limits(), rig.period_s());
  EXPECT_LE(b.velocity, kSlack);
  EXPECT_LE(b.acceleration, kSlack);
}

TEST(ControlLoop, SilentDeviceIsAFaultAndItsWatchdogTrips) {
  sim::FaultPlan faults;
  faults.stop_answering_at = DeviceTime{static_cast<std::int64_t>(3.0e9)};
  LoopRig rig("devices/gimbal3.yaml", faults);
  rig.load(rig.plan("programs/demo.yaml", true));
  rig.send(CommandKind::kStart);
  ASSERT_TRUE(rig.run_until_state(LoopState::kFault, 5.0));
  EXPECT_EQ(rig.last().cause, runtime::FaultCause::kNoReply);
  EXPECT_EQ(rig.last().link_state, runtime::LinkState::kLost);
  // Held once the silence reaches link_timeout_s (100 ms by default), not before.
  const double timeout = rig.loop->config().link_timeout_s;
  EXPECT_GE(rig.now_s(), 3.0 + timeout - rig.period_s());
  EXPECT_LE(rig.now_s(), 3.0 + timeout + 2 * rig.period_s() + 1e-9);
  rig.run_for(1.0);
  EXPECT_EQ(rig.device->drive().fault(), FaultCode::kWatchdog) << "the drive's own watchdog holds it";
}

/// A device that stops answering at `from_s` and answers again from `to_s` [s].
sim::FaultPlan silent_between(double from_s, double to_s) {
  sim::FaultPlan faults;
  faults.stop_answering_at = DeviceTime{static_cast<std::int64_t>(from_s * 1e9)};
  faults.resume_answering_at = DeviceTime{static_cast<std::int64_t>(to_s * 1e9)};
  return faults;
}

/// Loads the demo (retimed), starts it and runs until it plays, which must be before `by_s`.
std::shared_ptr<const runtime::PlayPlan> play_demo(LoopRig& rig, double by_s) {
  auto demo = rig.plan("programs/demo.yaml", true);
  rig.load(demo);
  rig.send(CommandKind::kStart);
  EXPECT_TRUE(rig.run_until_state(LoopState::kPlaying, 5.0));
  EXPECT_LT(rig.now_s(), by_s) << "the silence falls within the play";
  return demo;
}

// Link health on the simulated clock: a silence mid-play shorter than link_timeout_ms (40 ms
// of 100, ten periods at 250 Hz) is counted and reported, the plan goes on, and the play
// completes without a step beyond the limits; a longer one (150 ms) holds.
TEST(ControlLoop, ASilenceShorterThanTheLinkTimeoutMidPlayIsCountedAndThePlayGoesOn) {
  LoopRig rig("devices/gimbal3.yaml", silent_between(4.0, 4.04));
  const auto demo = play_demo(rig, 4.0);
  const std::size_t play = rig.records.size();
  ASSERT_TRUE(rig.run_until_state(LoopState::kHolding, demo->duration_s + 10.0));
  EXPECT_EQ(rig.last().last_result, PlayResult::kCompleted);
  std::size_t missed = 0;
  bool degraded = false;
  for (std::size_t k = play; k < rig.records.size(); ++k) {
    const auto& r = rig.records[k];
    EXPECT_NE(r.state, LoopState::kFault) << "at t = " << r.t_s;
    EXPECT_NE(r.link_state, runtime::LinkState::kLost) << "at t = " << r.t_s;
    if (r.io == IoResult::kMissed) ++missed;
    degraded = degraded || r.link_state == runtime::LinkState::kDegraded;
  }
  EXPECT_GE(missed, 9u) << "the silence's cycles are counted";
  EXPECT_LE(missed, 11u);
  EXPECT_TRUE(degraded) << "status.link_state says degraded after misses";
  EXPECT_EQ(rig.last().link_state, runtime::LinkState::kOk) << "a second after the last miss";
  const auto b = test::step_bounds(rig.records, play, rig.records.size(), rig.chain->limits(), rig.period_s());
  EXPECT_LE(b.velocity, kSlack);
  EXPECT_LE(b.acceleration, kSlack) << "no step where the replies came back";
}

TEST(ControlLoop, ASilenceLongerThanTheLinkTimeoutMidPlayHoldsWithinTheLimits) {
  LoopRig rig("devices/gimbal3.yaml", silent_between(4.0, 4.15));
  (void)play_demo(rig, 4.0);
  const std::size_t play = rig.records.size();
  ASSERT_TRUE(rig.run_until_state(LoopState::kFault, 6.0));
  EXPECT_EQ(rig.last().cause, runtime::FaultCause::kNoReply);
  EXPECT_EQ(rig.last().last_result, PlayResult::kFault);
  EXPECT_NEAR(rig.now_s(), 4.0 + rig.loop->config().link_timeout_s, 2 * rig.period_s());
  rig.run_for(1.0);
  EXPECT_EQ(rig.last().state, LoopState::kFault) << "replies coming back do not resume a play";
  EXPECT_EQ(rig.last().link_state, runtime::LinkState::kDegraded);
  const auto b = test::step_bounds(rig.records, play, rig.records.size(), rig.chain->limits(), rig.period_s());
  EXPECT_LE(b.velocity, kSlack);
  EXPECT_LE(b.acceleration, kSlack) << "the hold decelerates within the limits";
}

// The silence is counted in exchanges tried: a stall of the host (no request went out for 148
// ms) followed by a few missed replies is not a silent device.
TEST(ControlLoop, AStallOfTheHostIsNotASilenceOfTheDevice) {
  LoopRig rig("devices/gimbal3.yaml", silent_between(4.0, 4.16));
  const auto demo = play_demo(rig, 4.0);
  ASSERT_TRUE(rig.run_until([](const runtime::CycleRecord& r) { return r.t_s >= 4.0; }, 5.0));
  // The loop sleeps through 37 slots (148 ms), wakes into the device's silence and misses the
  // replies until 4.16 s.
  constexpr std::uint64_t kStall = 37;
  rig.clock.t += DeviceTime{static_cast<std::int64_t>(kStall) * rig.period_ns};
  rig.loop->cycle(rig.clock.t, rig.clock.t, kStall);
  rig.clock.t += DeviceTime{rig.period_ns};
  ASSERT_TRUE(rig.run_until_state(LoopState::kHolding, demo->duration_s + 10.0));
  EXPECT_EQ(rig.last().last_result, PlayResult::kCompleted);
  for (const auto& r : rig.records) EXPECT_NE(r.state, LoopState::kFault) << "at t = " << r.t_s;
  EXPECT_GE(rig.last().missed_replies, 2u) << "the misses after the stall are counted";
}

TEST(ControlLoop, ASilenceAtRestIsReportedNotAFaultAndAMotionWaitsForReplies) {
  LoopRig rig("devices/gimbal3.yaml", silent_between(0.5, 1.0));
  rig.load(rig.plan("programs/demo.yaml", true));
  rig.run_for(0.8);
  EXPECT_EQ(rig.last().state, LoopState::kIdle) << "nothing moves: no fault";
  EXPECT_EQ(rig.last().link_state, runtime::LinkState::kLost);
  EXPECT_EQ(rig.outcome(rig.send(CommandKind::kStart)), CommandOutcome::kNoReply)
      << "a motion starts from the measured pose, which a silent device does not give";
  runtime::LoopCommand go;
  go.kind = CommandKind::kGoto;
  go.target_rad = {0.1, 0.0, 0.0};
  EXPECT_EQ(rig.outcome(rig.send(go)), CommandOutcome::kNoReply);
  EXPECT_EQ(rig.last().state, LoopState::kIdle);
  rig.run_for(0.3);
  EXPECT_EQ(rig.last().state, LoopState::kIdle);
  EXPECT_EQ(rig.last().link_state, runtime::LinkState::kDegraded);
  EXPECT_EQ(rig.outcome(rig.send(CommandKind::kStart)), CommandOutcome::kAccepted);
  ASSERT_TRUE(rig.run_until_state(LoopState::kPlaying, 5.0));
}

TEST(ControlLoop, LostLinkHoldsReconnectsAndResumesOnlyOnCommand) {
  sim::FaultPlan faults;
  faults.close_at = DeviceTime{static_cast<std::int64_t>(4.0e9)};
  LoopRig rig("devices/gimbal3.yaml", faults);
  const auto demo = rig.plan("programs/demo.yaml", true);
  rig.load(demo);
  rig.send(CommandKind::kStart);
  ASSERT_TRUE(rig.run_until_state(LoopState::kFault, 6.0));
  EXPECT_EQ(rig.last().cause, runtime::FaultCause::kLinkLost);
  EXPECT_TRUE(rig.loop->link_down());
  rig.run_for(0.5);
  // The supervisor's part: reconnect while the loop keeps off the device.
  ASSERT_TRUE(rig.device->configure(rig.clock.t, DeviceSettings{200}));
  ASSERT_EQ(rig.device->activate(rig.clock.t), IoResult::kOk);
  rig.loop->link_restored();
  rig.run_for(0.5);
  EXPECT_EQ(rig.last().state, LoopState::kFault) << "resume only on command";
  rig.send(CommandKind::kReset);
  ASSERT_TRUE(rig.run_until_state(LoopState::kIdle, 1.0));
  rig.send(CommandKind::kStart);
  ASSERT_TRUE(rig.run_until_state(LoopState::kHolding, demo->duration_s + 10.0));
  EXPECT_EQ(rig.last().last_result, PlayResult::kCompleted);
}

TEST(ControlLoop, ShutdownStopsAtRestThenDisables) {
  LoopRig rig;
  rig.load(rig.plan("programs/demo.yaml", true));
  rig.send(CommandKind::kStart);
  ASSERT_TRUE(rig.run_until([](const runtime::CycleRecord& r) { return r.program_t_s >= 3.3; }, 10.0));
  const std::size_t from = rig.records.size();
  rig.send(CommandKind::kShutdown);
  ASSERT_TRUE(rig.run_until([&](const runtime::CycleRecord&) { return rig.loop->finished(); }, 5.0));
  EXPECT_EQ(rig.device->drive().state(), DriveState::kDisabled);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_LT(std::abs(rig.device->drive().axis(i).velocity_rad_s()), 0.01);
  const auto b = test::step_bounds(rig.records, from - 2, rig.records.size() - 1, rig.chain->limits(), rig.period_s());
  EXPECT_LE(b.acceleration, kSlack);
  EXPECT_EQ(rig.outcome(rig.send(CommandKind::kStart)), CommandOutcome::kShuttingDown);
}

// What a telemetry consumer stamps and publishes (the DDS JointState): the measured velocity
// the device returned, and when it measured (the exchange's midpoint on the loop's clock).
TEST(ControlLoop, RecordsCarryTheMeasuredVelocityAndTheMeasurementTime) {
  LoopRig rig;
  rig.clock.t = DeviceTime{5'000'000'000};  // an epoch of its own: measured_ns is the clock, not the slot
  runtime::LoopCommand g;
  g.kind = CommandKind::kGoto;
  g.target_rad = {0.6, 0.1, -0.3};
  EXPECT_EQ(rig.outcome(rig.send(g)), CommandOutcome::kAccepted);
  std::size_t moving = 0;
  for (int i = 0; i < 200; ++i) {
    const DeviceTime at = rig.clock.t;
    const runtime::CycleRecord& r = rig.step();
    ASSERT_TRUE(r.feedback_valid);
    EXPECT_EQ(r.measured_ns, at.count()) << "a simulated exchange takes no time on the simulated clock";
    const std::size_t n = rig.records.size();
    if (n < 3) continue;
    // The measured velocity agrees with the measured positions' central difference, within
    // what the acceleration changes over a step (the two sample the motion at different times).
    const auto& before = rig.records[n - 3];
    const auto& after = rig.records[n - 1];
    const double v = rig.records[n - 2].feedback_rad_s[0];
    const double dx = (after.feedback_rad[0] - before.feedback_rad[0]) / (2.0 * rig.period_s());
    if (std::abs(v) > 0.05) {
      ++moving;
      EXPECT_NEAR(v, dx, 1.5 * rig.chain->limits()[0].max_acc_rad_s2 * rig.period_s() + 2e-3) << "cycle " << r.cycle;
    }
  }
  EXPECT_GT(moving, 20u) << "the goto moved axis 0";
}

// A goto ends on its target, not where its last sample on the slot grid fell (up to a period
// before the move's end, a few millidegrees short while it still decelerates): the held
// setpoint is the target itself, for any target and duration, without a step beyond the limits.
TEST(ControlLoop, AGotoHoldsExactlyOnItsTarget) {
  auto rng = test::seeded_rng();
  SCOPED_TRACE(test::seed_note());
  LoopRig rig;
  std::uniform_real_distribution<double> angle(-0.6, 0.6), duration(0.0, 2.0);
  const int n = std::max(5, test::iterations() / 20);
  for (int k = 0; k < n; ++k) {
    runtime::LoopCommand g;
    g.kind = CommandKind::kGoto;
    g.target_rad = {angle(rng), angle(rng), 0.5 * angle(rng)};  // roll within its ±45°
    g.duration_s = duration(rng);
    const std::size_t from = rig.records.size();
    ASSERT_EQ(rig.outcome(rig.send(g)), CommandOutcome::kAccepted) << "goto " << k;
    ASSERT_TRUE(rig.run_until_state(LoopState::kHolding, 10.0)) << "goto " << k;
    rig.run_for(0.05);
    for (std::size_t i = 0; i < 3; ++i)
      EXPECT_NEAR(rig.last().command_rad[i], g.target_rad[i], 1e-12) << "goto " << k << ", axis " << i;
    if (k == 0) continue;  // from idle: the records before the enable carry the measured pose, not setpoints
    const auto b = test::step_bounds(rig.records, from, rig.records.size(), rig.chain->limits(), rig.period_s());
    EXPECT_LE(b.velocity, kSlack) << "goto " << k;
    EXPECT_LE(b.acceleration, kSlack) << "goto " << k;
  }
}

}  // namespace
}  // namespace qservo
