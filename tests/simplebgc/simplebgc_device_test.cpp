// drivers::SimpleBgcDevice against sim::SimpleBgcController in one process, on a simulated
// clock: the driver's frames go straight to the controller and its replies straight back
// (InProcessLink below), so every cycle is deterministic. The same contract over qservo-sim on
// a real pty is simplebgc_wire_test.cpp.
#include "qservo/drivers/simplebgc_device.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <memory>

#include "byte_link.hpp"  // drivers/src: the host end of the byte wire
#include "qservo/base/units.hpp"
#include "qservo/sim/simplebgc_controller.hpp"

namespace qservo::test {
namespace {

namespace sb = simplebgc;
using namespace std::chrono_literals;

// The host's wire, short-circuited into a controller at the caller's simulated time.
class InProcessLink final : public drivers::detail::ByteLink {
 public:
  InProcessLink(sim::SimpleBgcController& c, const DeviceTime& now) : controller_(c), now_(now) {}
  bool send(std::span<const std::uint8_t> bytes) noexcept override {
    if (broken) return false;
    sent_bytes += bytes.size();
    if (!answering) return true;
    sim::ByteReplies out;
    controller_.receive(now_, bytes, out);
    for (std::size_t i = 0; i < out.count(); ++i) {
      auto f = out.frame(i);
      inbox_.insert(inbox_.end(), f.begin(), f.end());
      if (corrupt_replies) inbox_[inbox_.size() - 1] ^= 0x5A;  // the CRC's high byte
    }
    return true;
  }
  std::ptrdiff_t receive(std::span<std::uint8_t> into, Clock::time_point) noexcept override {
    if (broken) return -1;
    const std::size_t n = std::min(into.size(), inbox_.size());
    for (std::size_t i = 0; i < n; ++i) into[i] = inbox_[i];
    inbox_.erase(inbox_.begin(), inbox_.begin() + static_cast<std::ptrdiff_t>(n));
    return static_cast<std::ptrdiff_t>(n);
  }
  void discard_input() noexcept override { inbox_.clear(); }
  const std::string& name() const noexcept override { return name_; }
  double byte_time_s() const noexcept override { return 10.0 / 115200.0; }

  bool answering = true;
  bool broken = false;
  bool corrupt_replies = false;
  std::size_t sent_bytes = 0;

 private:
  sim::SimpleBgcController& controller_;
  const DeviceTime& now_;
  std::deque<std::uint8_t> inbox_;
  std::string name_ = "in-process";
};

AxisSpec axis(const char* name, Vec3 v, double lo, double hi, double vel) {
  AxisSpec a;
  a.name = name;
  a.axis = v;
  a.min_rad = lo * kRadPerDeg;
  a.max_rad = hi * kRadPerDeg;
  a.max_vel_rad_s = vel * kRadPerDeg;
  a.max_acc_rad_s2 = 600 * kRadPerDeg;
  return a;
}

DeviceModel gimbal() {
  DeviceModel m;
  m.name = "sbgc";
  m.kinematics = Kinematics::kGimbal3;
  m.axes = {axis("yaw", Vec3::UnitZ(), -170, 170, 180), axis("roll", Vec3::UnitX(), -45, 45, 120),
            axis("pitch", Vec3::UnitY(), -100, 120, 150)};
  m.rate_hz = 100;
  return *validate(m);
}

TransportSpec transport() {
  TransportSpec t;
  t.kind = TransportKind::kSimpleBgc;
  t.device = "/dev/in-process";
  t.baud = 115200;
  return t;
}

struct Rig {
  explicit Rig(sb::Mapping m = {{1, 2, 0}, {1, -1, 1}}, sim::FaultPlan plan = {}) : mapping(m) {
    auto params = sim::validate(sim::SimParams{}, model);
    EXPECT_TRUE(params);
    auto c = sim::SimpleBgcController::create(model, *params, mapping, plan);
    EXPECT_TRUE(c) << c.error().what();
    controller = std::move(*c);
    auto l = std::make_unique<InProcessLink>(*controller, now);
    link = l.get();
    auto d = drivers::SimpleBgcDevice::create(model, transport(), mapping, std::move(l));
    EXPECT_TRUE(d) << d.error().what();
    device = std::move(*d);
  }
  IoResult cycle(const DeviceCommand& c, DeviceFeedback& fb) {
    now += 10ms;
    sim::ByteReplies none;
    controller->advance(now, none);
    return device->exchange(now, c, fb);
  }
  DeviceModel model = gimbal();
  sb::Mapping mapping;
  DeviceTime now{0};
  std::unique_ptr<sim::SimpleBgcController> controller;
  InProcessLink* link = nullptr;
  std::unique_ptr<drivers::SimpleBgcDevice> device;
};

TEST(SimpleBgcDevice, ConfigureReadsBoardInfo) {
  Rig rig;
  auto info = rig.device->configure(rig.now, {});
  ASSERT_TRUE(info) << info.error().what();
  EXPECT_EQ(info->axis_count, 3u);
  EXPECT_EQ(rig.device->board_info().firmware_version, sim::SimpleBgcController::kFirmwareVersion);
  EXPECT_EQ(rig.device->board_info().board_version, 30);
  EXPECT_FALSE(rig.controller->motors_on());  // configure never switches the motors on
}

TEST(SimpleBgcDevice, SilentControllerIsUnreachable) {
  Rig rig;
  rig.link->answering = false;
  auto info = rig.device->configure(rig.now, {});
  ASSERT_FALSE(info);
  EXPECT_EQ(info.error().kind, ErrorKind::kUnreachable);
  EXPECT_NE(info.error().message.find("BOARD_INFO"), std::string::npos);
}

TEST(SimpleBgcDevice, EnableFollowAndDisable) {
  Rig rig;
  ASSERT_TRUE(rig.device->configure(rig.now, {}));
  ASSERT_EQ(rig.device->activate(rig.now), IoResult::kOk);
  DeviceCommand cmd;
  DeviceFeedback fb;
  cmd.control = bits(ControlBit::kEnable);
  ASSERT_EQ(rig.cycle(cmd, fb), IoResult::kOk);
  EXPECT_TRUE(rig.controller->motors_on());
  EXPECT_TRUE(fb.has(StatusBit::kEnabled));
  // A ramp on every joint, within the limits: the joints follow within the protocol's step
  // plus the drive's tracking lag.
  double max_err_deg = 0.0;
  for (int k = 0; k < 300; ++k) {
    const double t = k * 0.01;
    const double w = 0.5;  // [rad/s]: 15 °/s at most, well under every limit
    for (std::size_t j = 0; j < 3; ++j) {
      const double amp = (j == 1 ? 20.0 : 30.0) * kRadPerDeg;
      cmd.position_rad[j] = amp * std::sin(w * t + static_cast<double>(j));
      cmd.velocity_rad_s[j] = amp * w * std::cos(w * t + static_cast<double>(j));
    }
    cmd.heartbeat = static_cast<std::uint16_t>(k);
    ASSERT_EQ(rig.cycle(cmd, fb), IoResult::kOk) << k;
    EXPECT_EQ(fb.heartbeat_echo, cmd.heartbeat);
    if (k > 50)
      for (std::size_t j = 0; j < 3; ++j)
        max_err_deg = std::max(max_err_deg, std::abs(fb.position_rad[j] - cmd.position_rad[j]) * kDegPerRad);
  }
  // Feedback is the state after this cycle's command, one 10 ms step later, quantised.
  EXPECT_LT(max_err_deg, 0.2) << "tracking error";
  EXPECT_GT(rig.controller->counters().controls, 299u);
  EXPECT_EQ(rig.controller->counters().errors, 0u);
  cmd.control = 0;
  ASSERT_EQ(rig.cycle(cmd, fb), IoResult::kOk);
  EXPECT_FALSE(rig.controller->motors_on());
  EXPECT_FALSE(fb.has(StatusBit::kEnabled));
}

TEST(SimpleBgcDevice, SignsReachTheControllerAxisTheFileMaps) {
  // Controller pitch <- joint 2 with sign -1: a joint pitch of -20° (camera up) is +20° on the
  // controller's pitch axis.
  Rig rig;
  ASSERT_TRUE(rig.device->configure(rig.now, {}));
  ASSERT_EQ(rig.device->activate(rig.now), IoResult::kOk);
  DeviceCommand cmd;
  DeviceFeedback fb;
  cmd.control = bits(ControlBit::kEnable);
  for (int k = 0; k < 200; ++k) {
    cmd.position_rad[2] = std::max(-20.0, -0.2 * k) * kRadPerDeg;
    cmd.velocity_rad_s[2] = k < 100 ? -20.0 * kRadPerDeg : 0.0;
    ASSERT_EQ(rig.cycle(cmd, fb), IoResult::kOk);
  }
  EXPECT_NEAR(fb.position_rad[2] * kDegPerRad, -20.0, 0.05);
  // The drive holds joint angles (device angles); the controller's view is in the GET_ANGLES
  // reply, checked through the probe path.
  auto report = rig.device->probe();
  ASSERT_TRUE(report) << report.error().what();
  EXPECT_NEAR(report->angles.axis[1].imu_angle * sb::kDegPerAngleUnit, 20.0, 0.05);
  EXPECT_NEAR(report->joint_rad[2] * kDegPerRad, -20.0, 0.05);
}

TEST(SimpleBgcDevice, DriveFaultArrivesAsCmdErrorWithItsCodeAndHolds) {
  sim::FaultPlan plan;
  plan.drive_fault_at = DeviceTime(500ms);
  Rig rig({{1, 2, 0}, {1, -1, 1}}, plan);
  ASSERT_TRUE(rig.device->configure(rig.now, {}));
  ASSERT_EQ(rig.device->activate(rig.now), IoResult::kOk);
  DeviceCommand cmd;
  DeviceFeedback fb;
  cmd.control = bits(ControlBit::kEnable);
  IoResult r = IoResult::kOk;
  int k = 0;
  for (; k < 100 && r == IoResult::kOk; ++k) {
    cmd.position_rad[0] = 0.01 * k * kRadPerDeg;
    r = rig.cycle(cmd, fb);
  }
  ASSERT_EQ(r, IoResult::kHold);
  EXPECT_NEAR(k, 50, 2);  // at the plan's time, 10 ms a cycle
  EXPECT_EQ(fb.fault, FaultCode::kDriveFault);
  EXPECT_TRUE(fb.has(StatusBit::kFault));
  EXPECT_EQ(fb.detail.code, static_cast<std::uint16_t>(sb::ErrorCode::kOperationFailed));
  EXPECT_GT(rig.device->link_counters().exceptions[10], 0u);
  // Latched: it stays a hold while the loop sends its hold setpoints.
  EXPECT_EQ(rig.cycle(cmd, fb), IoResult::kHold);
  // The fault reset clears it; MOTORS_ON restarts the controller's motors.
  cmd.control = bits(ControlBit::kFaultReset);
  EXPECT_EQ(rig.cycle(cmd, fb), IoResult::kOk);
  cmd.control = bits(ControlBit::kEnable);
  EXPECT_EQ(rig.cycle(cmd, fb), IoResult::kOk);
  EXPECT_TRUE(rig.controller->motors_on());
  EXPECT_EQ(fb.fault, FaultCode::kNone);
}

TEST(SimpleBgcDevice, SilenceIsMissedAndCorruptRepliesAreRefused) {
  Rig rig;
  ASSERT_TRUE(rig.device->configure(rig.now, {}));
  ASSERT_EQ(rig.device->activate(rig.now), IoResult::kOk);
  DeviceCommand cmd;
  DeviceFeedback fb;
  ASSERT_EQ(rig.cycle(cmd, fb), IoResult::kOk);
  rig.link->answering = false;
  fb.position_rad[0] = 123.0;
  EXPECT_EQ(rig.cycle(cmd, fb), IoResult::kMissed);
  EXPECT_EQ(fb.position_rad[0], 123.0);  // untouched
  EXPECT_GE(rig.device->link_counters().count(LinkOutcome::kTimeout), 1u);
  rig.link->answering = true;
  rig.link->corrupt_replies = true;
  EXPECT_EQ(rig.cycle(cmd, fb), IoResult::kMissed);
  EXPECT_GE(rig.device->link_counters().count(LinkOutcome::kCrc), 1u);
  rig.link->corrupt_replies = false;
  EXPECT_EQ(rig.cycle(cmd, fb), IoResult::kOk);
  rig.link->broken = true;
  EXPECT_EQ(rig.cycle(cmd, fb), IoResult::kLost);
  EXPECT_EQ(rig.device->lifecycle(), Lifecycle::kUnconfigured);
}

TEST(SimpleBgcController, IgnoresFramesWithBadChecksums) {
  auto model = gimbal();
  auto c = sim::SimpleBgcController::create(model, *sim::validate(sim::SimParams{}, model), sb::Mapping{}, {});
  ASSERT_TRUE(c);
  std::array<std::uint8_t, sb::kMaxFrame> f{};
  const std::size_t n = sb::encode_frame(sb::kCmdMotorsOn, {}, f);
  f[n - 1] ^= 1;
  sim::ByteReplies out;
  (*c)->receive(DeviceTime{0}, {f.data(), n}, out);
  EXPECT_EQ(out.count(), 0u);
  EXPECT_FALSE((*c)->motors_on());
  EXPECT_EQ((*c)->bad_frames(), 1u);
  f[n - 1] ^= 1;
  (*c)->receive(DeviceTime{0}, {f.data(), n}, out);
  ASSERT_EQ(out.count(), 1u);  // CMD_CONFIRM of MOTORS_ON
  EXPECT_TRUE((*c)->motors_on());
  // An unknown command: CMD_ERROR with its code, in its own frame.
  out.clear();
  const std::size_t m = sb::encode_frame(200, {}, f);
  (*c)->receive(DeviceTime{0}, {f.data(), m}, out);
  ASSERT_EQ(out.count(), 1u);
  sb::Parser p;
  sb::Frame got;
  for (const std::uint8_t b : out.frame(0)) p.push(b);
  ASSERT_TRUE(p.next(got));
  EXPECT_EQ(got.cmd, sb::kCmdError);
  auto e = sb::decode_error(got.data());
  ASSERT_TRUE(e);
  EXPECT_EQ(e->cmd, 200);
  EXPECT_EQ(e->code, static_cast<std::uint8_t>(sb::ErrorCode::kUnknownCommand));
}

}  // namespace
}  // namespace qservo::test
