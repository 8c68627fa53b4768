// The control loop's jog (teach-in), on a simulated clock with the in-process simulated gimbal
// (tests/runtime/loop_fixture.hpp): from the measured pose, within every limit, stopped by its
// dead-man time or a zero jog, against travel at rest, and a world jog turning about the world
// axis it names.
#include <gtest/gtest.h>

#include "qservo/base/units.hpp"
#include "runtime/loop_fixture.hpp"

namespace qservo::runtime {
namespace {
using test::LoopRig;

// Rounding of the limits' own arithmetic.
constexpr double kSlack = 1.0 + 1e-6;

LoopCommand joint_jog(std::array<double, kMaxJoints> rates_rad_s, double timeout_s = 0.25) {
  LoopCommand c;
  c.kind = CommandKind::kJog;
  c.jog = rates_rad_s;
  c.jog_timeout_s = timeout_s;
  return c;
}

LoopCommand world_jog(double wx, double wy, double wz, double timeout_s = 0.25) {
  LoopCommand c = joint_jog({wx, wy, wz}, timeout_s);
  c.jog_world = true;
  return c;
}

// Keeps a jog alive as an operator's stick would: the same jog every `every_s` for `for_s`.
void hold_jog(LoopRig& rig, const LoopCommand& c, double for_s, double every_s = 0.1) {
  const double end = rig.now_s() + for_s;
  while (rig.now_s() < end) {
    EXPECT_EQ(rig.outcome(rig.send(c)), CommandOutcome::kAccepted);
    rig.run_for(every_s);
  }
}

void expect_within_limits(const LoopRig& rig, std::size_t from) {
  const auto b = test::step_bounds(rig.records, from, rig.records.size(), rig.chain->limits(), rig.period_s());
  EXPECT_TRUE(b.within_travel);
  EXPECT_LE(b.velocity, kSlack);
  EXPECT_LE(b.acceleration, kSlack);
}

TEST(LoopJog, FromIdleStartsAtTheMeasuredPoseRampsWithinTheLimitsAndTheDeadManStopsIt) {
  LoopRig rig;
  rig.run_for(0.1);
  const CycleRecord before = rig.last();
  const std::size_t from = rig.records.size();
  const double rate = 60.0 * kRadPerDeg;  // the pitch axis: 150 deg/s, 600 deg/s²
  EXPECT_EQ(rig.outcome(rig.send(joint_jog({0.0, 0.0, rate}))), CommandOutcome::kAccepted);
  EXPECT_EQ(rig.last().state, LoopState::kJogging);
  // The jog's first setpoint is the measured pose plus one step of acceleration at most.
  const CycleRecord& first = rig.step();
  const double dt = rig.period_s();
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_LE(std::abs(first.command_rad[i] - before.feedback_rad[i]),
              rig.chain->limits()[static_cast<Eigen::Index>(i)].max_acc_rad_s2 * dt * dt * kSlack)
        << i;
  EXPECT_GT(first.command_rad[2], before.feedback_rad[2]) << "on its way";
  hold_jog(rig, joint_jog({0.0, 0.0, rate}), 1.0);
  // At speed: the commanded pitch moves at the jog's rate, the others stay.
  const auto& r = rig.records;
  const std::size_t k = r.size() - 1;
  EXPECT_NEAR((r[k].command_rad[2] - r[k - 1].command_rad[2]) / rig.period_s(), rate, 1e-9);
  EXPECT_EQ(r[k].command_rad[0], before.feedback_rad[0]);
  EXPECT_EQ(r[k].command_rad[1], before.feedback_rad[1]);
  // Let go: no fresh jog. Within the dead-man time plus the braking time it rests, holding.
  const double let_go = rig.now_s();
  ASSERT_TRUE(rig.run_until_state(LoopState::kStopping, 0.3));
  EXPECT_LE(rig.now_s() - let_go, 0.25 + 2 * rig.period_s());
  ASSERT_TRUE(rig.run_until_state(LoopState::kHolding, rate / (600.0 * kRadPerDeg) + 0.1));
  rig.run_for(0.3);
  expect_within_limits(rig, from);
  EXPECT_EQ(r[r.size() - 1].command_rad[2], r[r.size() - 2].command_rad[2]) << "at rest";
  EXPECT_NEAR(rig.last().feedback_rad[2], r.back().command_rad[2], 2e-4) << "the drive followed";
}

TEST(LoopJog, AZeroJogStopsAndBadJogsAreRefused) {
  LoopRig rig;
  rig.run_for(0.05);
  EXPECT_EQ(rig.outcome(rig.send(joint_jog({0.0, 0.0, 0.0}))), CommandOutcome::kAccepted);
  EXPECT_EQ(rig.last().state, LoopState::kIdle) << "a zero jog at rest moves nothing";
  const std::size_t from = rig.records.size();
  hold_jog(rig, joint_jog({1.0, 0.0, 0.0}), 0.5);
  EXPECT_EQ(rig.outcome(rig.send(joint_jog({0.0, 0.0, 0.0}))), CommandOutcome::kAccepted);
  EXPECT_EQ(rig.last().state, LoopState::kStopping) << "letting go stops at once, not at the dead-man time";
  ASSERT_TRUE(rig.run_until_state(LoopState::kHolding, 1.0));
  expect_within_limits(rig, from);
  EXPECT_EQ(rig.outcome(rig.send(joint_jog({std::nan(""), 0.0, 0.0}))), CommandOutcome::kBadJog);
  LoopCommand no_timeout = joint_jog({0.1, 0.0, 0.0});
  no_timeout.jog_timeout_s = std::numeric_limits<double>::infinity();
  EXPECT_EQ(rig.outcome(rig.send(no_timeout)), CommandOutcome::kBadJog);
  EXPECT_EQ(rig.last().state, LoopState::kHolding);
}

TEST(LoopJog, AgainstTravelItBrakesWithinTheLimitsAndRestsAtTheLimit) {
  LoopRig rig;
  rig.run_for(0.05);  // the first record carries no setpoint yet
  const std::size_t from = rig.records.size();
  const double roll_max = rig.chain->limits()[1].max_rad;
  // Full speed toward the roll limit (45 deg) and beyond: pushed on for 2 s.
  hold_jog(rig, joint_jog({0.0, 10.0, 0.0}), 2.0);
  expect_within_limits(rig, from);
  EXPECT_NEAR(rig.records.back().command_rad[1], roll_max, 1e-3);
  EXPECT_LE(rig.records.back().command_rad[1], roll_max);
  // The jog asked 10 rad/s on roll alone: scaled to its 120 deg/s, never beyond.
  double fastest = 0.0;
  for (std::size_t k = from + 1; k < rig.records.size(); ++k)
    fastest = std::max(fastest, std::abs(rig.records[k].command_rad[1] - rig.records[k - 1].command_rad[1]));
  EXPECT_NEAR(fastest / rig.period_s(), 120.0 * kRadPerDeg, 1e-9);
}

TEST(LoopJog, AWorldJogTurnsAboutTheWorldAxisItNames) {
  LoopRig rig("devices/gimbal3.yaml", {}, {0.3, 0.1, -0.2});
  rig.run_for(0.05);
  JointVector x0 = JointVector::Zero(3);
  for (Eigen::Index i = 0; i < 3; ++i) x0[i] = rig.last().feedback_rad[static_cast<std::size_t>(i)];
  const Quat q0 = rig.chain->forward(x0);
  const std::size_t from = rig.records.size();
  // 20 deg/s about world y (pitch the view down, seen from the world) for 1 s.
  hold_jog(rig, world_jog(0.0, 20.0 * kRadPerDeg, 0.0), 1.0);
  EXPECT_EQ(rig.outcome(rig.send(world_jog(0.0, 0.0, 0.0))), CommandOutcome::kAccepted);
  ASSERT_TRUE(rig.run_until_state(LoopState::kHolding, 1.0));
  rig.run_for(0.3);
  expect_within_limits(rig, from);
  JointVector x1 = JointVector::Zero(3);
  for (Eigen::Index i = 0; i < 3; ++i) x1[i] = rig.last().feedback_rad[static_cast<std::size_t>(i)];
  // The turn from q0 to q1 in the world frame: q1 = d q0.
  const Quat d = rig.chain->forward(x1) * q0.conjugate();
  const Eigen::AngleAxisd turn(d);
  EXPECT_GT(turn.angle(), 15.0 * kRadPerDeg) << "it turned";
  const double sign = turn.axis().y() < 0 ? -1.0 : 1.0;
  EXPECT_GT(sign * turn.axis().y(), 0.999) << "about world y: " << turn.axis().transpose();
  EXPECT_GT(sign, 0.0) << "in the positive sense";
}

TEST(LoopJog, AJogDuringPlayEndsThePlayWithoutAStepAndAFaultRefusesIt) {
  sim::FaultPlan faults;
  faults.drive_fault_at = DeviceTime{static_cast<std::int64_t>(8.0e9)};
  LoopRig rig("devices/gimbal3.yaml", faults);
  rig.load(rig.plan("programs/demo.yaml", true));
  rig.send(CommandKind::kStart);
  ASSERT_TRUE(rig.run_until_state(LoopState::kPlaying, 10.0));
  ASSERT_TRUE(rig.run_until([](const CycleRecord& r) { return r.program_t_s >= 3.3; }, 10.0));
  const std::size_t splice = rig.records.size();
  hold_jog(rig, joint_jog({-0.2, 0.0, 0.0}), 0.5);
  EXPECT_EQ(rig.last().last_result, PlayResult::kStopped);
  expect_within_limits(rig, splice - 3);
  ASSERT_TRUE(rig.run_until_state(LoopState::kFault, 8.0));
  EXPECT_EQ(rig.outcome(rig.send(joint_jog({0.1, 0.0, 0.0}))), CommandOutcome::kFaulted);
}

}  // namespace
}  // namespace qservo::runtime
