// sim::SimDevice through core's Device port: lifecycle, cyclic exchange and every in-process
// fault injection, on a simulated clock.
#include "qservo/sim/sim_device.hpp"

#include <gtest/gtest.h>

#include "qservo/base/units.hpp"
#include "sim/sim_fixtures.hpp"
#include "support/seeded.hpp"

namespace qservo::sim {
namespace {
using namespace qservo::test;

std::unique_ptr<SimDevice> make(FaultPlan plan = {}) {
  auto d = SimDevice::create(pan_tilt_model(), SimParams{}, plan);
  EXPECT_TRUE(d) << d.error().what();
  return d ? std::move(*d) : nullptr;
}

/// Runs a 1 kHz host loop through the port from t to t + duration; returns the results seen.
struct Loop {
  Device& dev;
  DeviceTime t{0};
  std::uint16_t hb = 0;
  int ok = 0, hold = 0, missed = 0, lost = 0;
  DeviceFeedback state{};

  void run(DeviceTime duration, DeviceCommand c) {
    const DeviceTime end = t + duration;
    while (t < end) {
      t += 1ms;
      c.heartbeat = ++hb;
      count(dev.exchange(t, c, state));
    }
  }
  void count(IoResult r) {
    switch (r) {
      case IoResult::kOk: ++ok; break;
      case IoResult::kHold: ++hold; break;
      case IoResult::kMissed: ++missed; break;
      case IoResult::kLost: ++lost; break;
    }
  }
};

TEST(SimDevice, LifecycleAndCyclicExchange) {
  auto dev = make();
  ASSERT_TRUE(dev);
  static_assert(!std::is_copy_constructible_v<SimDevice>);
  DeviceFeedback s;
  EXPECT_EQ(dev->exchange(0ms, DeviceCommand{}, s), IoResult::kLost) << "not configured yet";
  EXPECT_EQ(dev->lifecycle(), Lifecycle::kUnconfigured);
  auto info = dev->configure(0ms, DeviceSettings{100});
  ASSERT_TRUE(info) << info.error().what();
  EXPECT_EQ(info->axis_count, 2u);
  EXPECT_EQ(info->map_version, 1);
  EXPECT_EQ(dev->drive().watchdog_ms(), 100);
  EXPECT_EQ(dev->lifecycle(), Lifecycle::kInactive);
  EXPECT_EQ(dev->exchange(0ms, DeviceCommand{}, s), IoResult::kLost) << "configured but not active";
  EXPECT_EQ(dev->activate(0ms), IoResult::kOk);
  Loop loop{*dev};
  loop.run(1500ms, command(kEnable, 0, 30.0, -20.0));
  EXPECT_EQ(loop.ok, 1500);
  EXPECT_TRUE(loop.state.has(StatusBit::kEnabled));
  EXPECT_EQ(loop.state.heartbeat_echo, loop.hb) << "write then read: this cycle's heartbeat is echoed";
  EXPECT_NEAR(loop.state.position_rad[0], 30 * kRadPerDeg, 0.0015 * kRadPerDeg);
  EXPECT_NEAR(loop.state.position_rad[1], -20 * kRadPerDeg, 0.0015 * kRadPerDeg);
  EXPECT_EQ(dev->deactivate(loop.t), IoResult::kOk);
  EXPECT_EQ(dev->drive().state(), DriveState::kDisabled);
}

TEST(SimDevice, ExchangeReportsHoldWhileFaultedOrQuickStopped) {
  auto dev = make();
  ASSERT_TRUE(dev->configure(0ms, {}));
  ASSERT_EQ(dev->activate(0ms), IoResult::kOk);
  Loop loop{*dev};
  loop.run(10ms, command(kEnable | kQuickStop, 0));
  EXPECT_EQ(loop.hold, 10);
  dev->drive().raise_drive_fault();
  loop.run(1ms, command(kEnable, 0));
  EXPECT_EQ(loop.hold, 11);
  EXPECT_EQ(loop.state.fault, FaultCode::kDriveFault);
}

TEST(SimDeviceFaults, DroppedRepliesAreSeededAndStillExecute) {
  auto rng = seeded_rng();
  const std::uint64_t seed = rng();
  SCOPED_TRACE(seed_note());
  auto run = [&](std::uint64_t s) {
    FaultPlan plan;
    plan.drop_reply_percent = 25.0;
    plan.seed = s;
    auto dev = make(plan);
    EXPECT_TRUE(dev->configure(0ms, {}));
    EXPECT_EQ(dev->activate(0ms), IoResult::kOk);
    Loop loop{*dev};
    loop.run(2s, command(kEnable, 0, 10.0));
    EXPECT_EQ(dev->drive().state(), DriveState::kEnabled) << "dropped answers, executed commands";
    EXPECT_NEAR(dev->drive().axis(0).position_rad(), 10 * kRadPerDeg, 0.001 * kRadPerDeg);
    return loop.missed;
  };
  const int missed = run(seed);
  // 2000 exchanges at 25 %: mean 500, standard deviation 19.4; 6 sigma either side.
  EXPECT_GT(missed, 383);
  EXPECT_LT(missed, 617);
  EXPECT_EQ(run(seed), missed) << "the same seed drops the same replies";
}

TEST(SimDeviceFaults, StopAnsweringStarvesTheWatchdog) {
  FaultPlan plan;
  plan.stop_answering_at = 500ms;
  auto dev = make(plan);
  ASSERT_TRUE(dev->configure(0ms, {}));
  ASSERT_EQ(dev->activate(0ms), IoResult::kOk);
  Loop loop{*dev};
  loop.run(500ms, command(kEnable, 0));
  EXPECT_EQ(loop.missed, 1) << "the exchange at exactly 500 ms is the first one ignored";
  loop.run(500ms, command(kEnable, 0));
  EXPECT_EQ(loop.ok, 499);
  EXPECT_EQ(loop.missed, 501);
  EXPECT_EQ(dev->drive().fault(), FaultCode::kWatchdog) << "commands no longer arrive";
}

TEST(SimDeviceFaults, CloseLosesTheConnectionUntilReconfigured) {
  FaultPlan plan;
  plan.close_at = 300ms;
  auto dev = make(plan);
  ASSERT_TRUE(dev->configure(0ms, {}));
  ASSERT_EQ(dev->activate(0ms), IoResult::kOk);
  Loop loop{*dev};
  loop.run(400ms, command(kEnable, 0));
  EXPECT_EQ(loop.ok, 299) << "every exchange before 300 ms";
  EXPECT_GT(loop.lost, 0);
  EXPECT_EQ(dev->lifecycle(), Lifecycle::kUnconfigured);
  ASSERT_TRUE(dev->configure(loop.t, {}));
  ASSERT_EQ(dev->activate(loop.t), IoResult::kOk);
  const int lost = loop.lost;
  loop.run(100ms, command(kEnable, 0));
  EXPECT_EQ(loop.lost, lost) << "closes once";
}

TEST(SimDeviceFaults, DriveFaultAndFreezeFireAtTheirTimes) {
  FaultPlan plan;
  plan.drive_fault_at = 700ms;
  plan.freeze_feedback_at = 200ms;
  auto dev = make(plan);
  ASSERT_TRUE(dev->configure(0ms, {DeviceSettings{0}}));
  ASSERT_EQ(dev->activate(0ms), IoResult::kOk);
  DeviceFeedback s;
  EXPECT_EQ(dev->exchange(1ms, command(kEnable, 1, 5.0), s), IoResult::kOk);
  EXPECT_EQ(dev->exchange(199ms, command(kEnable, 1, 5.0), s), IoResult::kOk);
  const double before = s.position_rad[0];
  EXPECT_GT(before, 0.0);
  EXPECT_EQ(dev->exchange(699ms, command(kEnable, 1, 5.0), s), IoResult::kOk);
  EXPECT_EQ(s.position_rad[0], dev->drive().feedback().position_rad[0]);
  EXPECT_LT(std::abs(s.position_rad[0] - before), 0.1 * kRadPerDeg) << "frozen near its 200 ms value";
  EXPECT_NEAR(dev->drive().axis(0).position_rad(), 5 * kRadPerDeg, 0.01 * kRadPerDeg) << "while the axis moved on";
  EXPECT_EQ(s.fault, FaultCode::kNone);
  EXPECT_EQ(dev->exchange(700ms, command(kEnable, 1, 5.0), s), IoResult::kHold);
  EXPECT_EQ(s.fault, FaultCode::kDriveFault);
}

TEST(SimDeviceFaults, CreateRejectsBadPlans) {
  FaultPlan plan;
  plan.drop_reply_percent = 120;
  auto d = SimDevice::create(pan_tilt_model(), SimParams{}, plan);
  ASSERT_FALSE(d);
  EXPECT_EQ(d.error().what(), "drop_reply_percent: must be in [0, 100]");
}

}  // namespace
}  // namespace qservo::sim
