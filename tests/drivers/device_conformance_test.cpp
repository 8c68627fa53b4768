// One device conformance suite, run over four backends behind the same Device port:
//   SimDevice         the in-process simulator on a simulated clock;
//   QservoSimTcp      drivers::ModbusDevice to a qservo-sim process over Modbus TCP;
//   QservoSimRtu      drivers::ModbusDevice to qservo-sim over Modbus RTU on a pty, with the
//                     line's timing emulated at 115200 8N1;
//   Pymodbus          drivers::ModbusDevice to tests/drivers/pymodbus_drive.py, an independent
//                     implementation of the register map on Debian's pymodbus.
// The real-time rigs share a machine that stalls up to ~120 ms: they bound what matters (the
// state reached, a fault reported, no stale value accepted), count cycles rather than time,
// and never assert a latency.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "device_rigs.hpp"
#include "qservo/base/units.hpp"
#include "qservo/protocol/register_codec.hpp"

namespace qservo::test {
namespace {

/// Drives a rig cycle by cycle at its rate with a fresh heartbeat each cycle, and checks on
/// every accepted reply that it answers this cycle's command (its echo is this heartbeat).
class Stream {
 public:
  explicit Stream(Rig& rig) : rig_(rig), next_(rig.now()) {}

  DeviceCommand command;
  DeviceFeedback feedback;  ///< the last accepted feedback
  IoResult last = IoResult::kLost;
  int cycles = 0;

  IoResult step() {
    command.heartbeat = ++heartbeat_;
    rig_.wait_until(next_);
    DeviceFeedback fb = feedback;
    last = rig_.device()->exchange(rig_.now(), command, fb);
    ++cycles;
    if (last == IoResult::kOk || last == IoResult::kHold) {
      EXPECT_EQ(fb.heartbeat_echo, command.heartbeat) << "a reply that does not answer this cycle was accepted";
      feedback = fb;
    }
    next_ += rig_.period();
    // After a host stall, carry on from now rather than racing through the missed slots.
    if (rig_.now() > next_ + rig_.period()) next_ = rig_.now() + rig_.period();
    return last;
  }
  /// Steps until `done` holds after an exchange (true) or `max_cycles` ran out (false).
  bool until(const std::function<bool()>& done, int max_cycles) {
    for (int i = 0; i < max_cycles; ++i) {
      step();
      if (done()) return true;
    }
    return false;
  }
  void run(int n) {
    for (int i = 0; i < n; ++i) step();
  }
  [[nodiscard]] std::uint16_t heartbeat() const { return heartbeat_; }

 private:
  Rig& rig_;
  DeviceTime next_;
  std::uint16_t heartbeat_ = 0;
};

class Conformance : public ::testing::TestWithParam<RigKind> {
 protected:
  /// Configures with a watchdog loose enough for a host stall, activates, and enables from the
  /// measured pose. Returns false (with a failure recorded) when any step fails.
  bool bring_up(Rig& rig, Stream& s, std::uint16_t watchdog_ms = 1000) {
    if (!rig.device()) return false;
    auto info = rig.device()->configure(rig.now(), DeviceSettings{watchdog_ms});
    if (!info) {
      ADD_FAILURE() << info.error().what();
      return false;
    }
    EXPECT_EQ(rig.device()->activate(rig.now()), IoResult::kOk);
    if (!s.until([&] { return s.last == IoResult::kOk; }, 50)) {
      ADD_FAILURE() << "no good exchange after activate: " << to_string(s.last);
      return false;
    }
    s.command.position_rad = s.feedback.position_rad;
    s.command.control = bits(ControlBit::kEnable);
    if (!s.until([&] { return s.last == IoResult::kOk && s.feedback.state() == DriveState::kEnabled; }, 100)) {
      ADD_FAILURE() << "the drive did not enable: " << to_string(s.last) << ", status " << s.feedback.status;
      return false;
    }
    return true;
  }
  /// Cycles for a duration at the rig's rate.
  static int cycles(const Rig& rig, std::chrono::milliseconds d) {
    return static_cast<int>(std::chrono::nanoseconds(d) / rig.period());
  }
};

TEST_P(Conformance, ConfigureReadsTheMapVersionAndAxisCount) {
  Rig rig(GetParam());
  ASSERT_NE(rig.device(), nullptr);
  EXPECT_EQ(rig.device()->lifecycle(), Lifecycle::kUnconfigured);
  auto info = rig.device()->configure(rig.now(), DeviceSettings{1000});
  ASSERT_TRUE(info) << info.error().what();
  EXPECT_EQ(info->axis_count, 2u);
  EXPECT_EQ(info->map_version, 1);
  EXPECT_EQ(rig.device()->lifecycle(), Lifecycle::kInactive);
  EXPECT_EQ(rig.device()->axis_count(), 2u);
  DeviceCommand c;
  DeviceFeedback fb;
  EXPECT_EQ(rig.device()->exchange(rig.now(), c, fb), IoResult::kLost) << "no cyclic exchange before activate()";
}

TEST_P(Conformance, RefusesADeviceThatIsNotTheOneConfigured) {
  if (GetParam() == RigKind::kInProcess)
    GTEST_SKIP() << "the in-process simulator is built from the device file itself";
  // qservo-sim serving a 3-axis gimbal, or the pymodbus drive lying about its axis count.
  std::unique_ptr<Rig> rig =
      GetParam() == RigKind::kPymodbus
          ? std::make_unique<Rig>(GetParam(), std::vector<std::string>{"--report-axes", "3"})
          : std::make_unique<Rig>(GetParam(), std::vector<std::string>{}, sim::FaultPlan{}, kGimbal3);
  ASSERT_NE(rig->device(), nullptr);
  auto info = rig->device()->configure(rig->now(), DeviceSettings{});
  ASSERT_FALSE(info);
  EXPECT_EQ(info.error().kind, ErrorKind::kMismatch) << info.error().what();
  EXPECT_EQ(info.error().field, "axis_count") << info.error().what();
  EXPECT_NE(info.error().message.find("3 axes"), std::string::npos) << info.error().message;
  EXPECT_EQ(rig->device()->lifecycle(), Lifecycle::kUnconfigured);
  if (GetParam() == RigKind::kPymodbus) {
    Rig other(GetParam(), {"--map-version", "2"});
    auto v = other.device()->configure(other.now(), DeviceSettings{});
    ASSERT_FALSE(v);
    EXPECT_EQ(v.error().kind, ErrorKind::kMismatch);
    EXPECT_EQ(v.error().field, "map_version") << v.error().what();
  }
}

TEST_P(Conformance, EnablesAndFollowsATargetStream) {
  Rig rig(GetParam());
  Stream s(rig);
  ASSERT_TRUE(bring_up(rig, s));
  const double p0 = s.feedback.position_rad[0];
  const double t0 = s.feedback.position_rad[1];
  // A 10°/s ramp on pan and a -5°/s one on tilt for one second, then hold.
  const int ramp = cycles(rig, 1000ms);
  const double dt = std::chrono::duration<double>(rig.period()).count();
  for (int i = 1; i <= ramp; ++i) {
    s.command.position_rad[0] = p0 + 10.0 * kRadPerDeg * i * dt;
    s.command.position_rad[1] = t0 - 5.0 * kRadPerDeg * i * dt;
    s.command.velocity_rad_s[0] = 10.0 * kRadPerDeg;
    s.command.velocity_rad_s[1] = -5.0 * kRadPerDeg;
    s.step();
    ASSERT_NE(s.last, IoResult::kHold) << "fault " << to_string(s.feedback.fault) << " while following";
  }
  s.command.velocity_rad_s = {};
  const bool settled = s.until(
      [&] {
        return s.last == IoResult::kOk &&
               std::abs(s.feedback.position_rad[0] - s.command.position_rad[0]) < 0.02 * kRadPerDeg &&
               std::abs(s.feedback.position_rad[1] - s.command.position_rad[1]) < 0.02 * kRadPerDeg;
      },
      cycles(rig, 3000ms));
  EXPECT_TRUE(settled) << "pan " << s.feedback.position_rad[0] / kRadPerDeg << " deg for "
                       << s.command.position_rad[0] / kRadPerDeg << ", tilt " << s.feedback.position_rad[1] / kRadPerDeg
                       << " for " << s.command.position_rad[1] / kRadPerDeg;
  EXPECT_TRUE(s.feedback.has(StatusBit::kEnabled));
  EXPECT_EQ(s.feedback.fault, FaultCode::kNone);
  EXPECT_EQ(s.feedback.axis_count, 2);
}

TEST_P(Conformance, FeedbackIsQuantisedToOneMillidegree) {
  Rig rig(GetParam());
  Stream s(rig);
  ASSERT_TRUE(bring_up(rig, s));
  s.command.position_rad[0] = 1.2345678 * kRadPerDeg;  // 1234.5678 mdeg: sent as 1235
  s.command.position_rad[1] = -0.4321 * kRadPerDeg;    // -432.1 mdeg: sent as -432
  const bool settled = s.until(
      [&] {
        return std::abs(s.feedback.position_rad[0] - 1.235 * kRadPerDeg) < 0.0015 * kRadPerDeg &&
               std::abs(s.feedback.position_rad[1] + 0.432 * kRadPerDeg) < 0.0015 * kRadPerDeg &&
               !s.feedback.has(StatusBit::kMoving);
      },
      cycles(rig, 3000ms));
  EXPECT_TRUE(settled) << s.feedback.position_rad[0] / kRadPerDeg << ", " << s.feedback.position_rad[1] / kRadPerDeg;
  for (std::size_t i = 0; i < 2; ++i) {
    const double mdeg = s.feedback.position_rad[i] * codec::kMdegPerRad;
    EXPECT_NEAR(mdeg, std::round(mdeg), 1e-6) << "axis " << i << " is not on the 1 mdeg grid";
    const double mdeg_s = s.feedback.velocity_rad_s[i] * codec::kMdegPerRad;
    EXPECT_NEAR(mdeg_s, std::round(mdeg_s), 1e-6) << "axis " << i << " velocity is not on the 1 mdeg/s grid";
  }
}

TEST_P(Conformance, ALimitFaultLatchesUntilAResetAndANewEnable) {
  Rig rig(GetParam());
  Stream s(rig);
  ASSERT_TRUE(bring_up(rig, s));
  const auto home = s.feedback.position_rad;
  s.command.position_rad[0] = 175.0 * kRadPerDeg;  // pan's travel ends at 170°
  ASSERT_TRUE(s.until([&] { return s.last == IoResult::kHold; }, cycles(rig, 1000ms)));
  EXPECT_EQ(s.feedback.fault, FaultCode::kLimit);
  EXPECT_TRUE(s.feedback.has(StatusBit::kFault));
  EXPECT_FALSE(s.feedback.has(StatusBit::kEnabled));
  // Back in range, still enabled: the fault stays latched.
  s.command.position_rad = home;
  s.run(cycles(rig, 200ms));
  EXPECT_EQ(s.last, IoResult::kHold);
  EXPECT_EQ(s.feedback.fault, FaultCode::kLimit);
  // Reset (rising edge), with enable dropped: the latch clears and the drive stays disabled.
  s.command.control = bits(ControlBit::kFaultReset);
  ASSERT_TRUE(
      s.until([&] { return s.last == IoResult::kOk && s.feedback.fault == FaultCode::kNone; }, cycles(rig, 1000ms)));
  EXPECT_EQ(s.feedback.state(), DriveState::kDisabled);
  s.command.control = 0;
  s.run(3);
  s.command.position_rad = s.feedback.position_rad;
  s.command.control = bits(ControlBit::kEnable);
  EXPECT_TRUE(s.until([&] { return s.last == IoResult::kOk && s.feedback.state() == DriveState::kEnabled; },
                      cycles(rig, 1000ms)));
}

TEST_P(Conformance, TheWatchdogTripsWhenHeartbeatsStop) {
  Rig rig(GetParam());
  Stream s(rig);
  ASSERT_TRUE(bring_up(rig, s, 300));
  s.run(cycles(rig, 100ms));
  ASSERT_EQ(s.feedback.fault, FaultCode::kNone) << "tripped before the heartbeats stopped (a host stall over 300 ms?)";
  rig.wait_until(rig.now() + 1000ms);  // the host goes quiet for over three watchdog windows
  ASSERT_TRUE(s.until([&] { return s.last == IoResult::kHold; }, 20));
  EXPECT_EQ(s.feedback.fault, FaultCode::kWatchdog);
  EXPECT_TRUE(s.feedback.has(StatusBit::kWatchdog));
}

TEST_P(Conformance, QuickStopHoldsUntilReleased) {
  Rig rig(GetParam());
  Stream s(rig);
  ASSERT_TRUE(bring_up(rig, s));
  s.command.position_rad[0] += 20.0 * kRadPerDeg;
  s.run(cycles(rig, 100ms));
  s.command.control = bits(ControlBit::kEnable) | bits(ControlBit::kQuickStop);
  // Generous bounds for the waits (they end as soon as the state is seen): at 50 Hz on a pty a
  // loaded machine may delay a run of replies past their timeout.
  ASSERT_TRUE(s.until([&] { return s.last == IoResult::kHold; }, cycles(rig, 2000ms)));
  EXPECT_TRUE(s.feedback.has(StatusBit::kQuickStop));
  EXPECT_EQ(s.feedback.state(), DriveState::kQuickStop);
  EXPECT_EQ(s.feedback.fault, FaultCode::kNone);
  s.run(cycles(rig, 500ms));  // decelerated and holding short of the target
  const double held = s.feedback.position_rad[0];
  EXPECT_LT(held, s.command.position_rad[0] - 1.0 * kRadPerDeg);
  s.command.control = bits(ControlBit::kEnable);
  ASSERT_TRUE(s.until([&] { return s.last == IoResult::kOk && s.feedback.state() == DriveState::kEnabled; },
                      cycles(rig, 2000ms)));
  EXPECT_TRUE(
      s.until([&] { return std::abs(s.feedback.position_rad[0] - s.command.position_rad[0]) < 0.05 * kRadPerDeg; },
              cycles(rig, 3000ms)));
}

TEST_P(Conformance, ALostPeerIsReportedAndContactComesBack) {
  sim::FaultPlan plan;
  plan.close_at = DeviceTime(1500ms);  // the in-process simulator's way of dying
  Rig rig(GetParam(), {}, plan);
  Stream s(rig);
  ASSERT_TRUE(bring_up(rig, s));
  s.run(cycles(rig, 200ms));
  ASSERT_NE(s.last, IoResult::kLost);
  if (rig.real_time()) rig.kill_peer(SIGKILL);
  // Detected within 3 cycles of the death (each bounded by the response timeout).
  const int limit = rig.real_time() ? 3 : cycles(rig, 2000ms);
  int n = 0;
  while (n < limit && s.step() != IoResult::kLost) ++n;
  EXPECT_EQ(s.last, IoResult::kLost) << "still " << to_string(s.last) << " after " << n << " cycles";
  if (rig.real_time()) {
    EXPECT_GE(rig.device()->link_counters().count(LinkOutcome::kDisconnect), 1u);
    ASSERT_TRUE(rig.restart_peer());
  }
  // Back: the device reconnects by itself (Modbus, with backoff) or after configure() (sim).
  const bool back = s.until(
      [&] {
        if (s.last != IoResult::kLost) return true;
        if (rig.device()->lifecycle() == Lifecycle::kUnconfigured &&
            rig.device()->configure(rig.now(), DeviceSettings{1000}))
          (void)rig.device()->activate(rig.now());
        return false;
      },
      cycles(rig, 10000ms));
  EXPECT_TRUE(back) << "no contact after the peer came back";
  if (rig.real_time()) {
    EXPECT_GE(rig.device()->link_counters().connects, 2u);
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, Conformance,
                         ::testing::Values(RigKind::kInProcess, RigKind::kSimTcp, RigKind::kSimRtu, RigKind::kPymodbus),
                         [](const ::testing::TestParamInfo<RigKind>& p) { return std::string(rig_name(p.param)); });

}  // namespace
}  // namespace qservo::test
