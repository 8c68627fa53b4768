// drivers::MavlinkGimbalDevice against sim::MavlinkGimbal in one process, on a simulated clock:
// the driver's frames go straight to the simulated gimbal and its frames straight back (a
// loopback ByteLink), so every cycle is deterministic. Over real wires (UDP, pty) the driver
// meets qservo-sim in mavlink_conformance_test.cpp, and an independent MAVLink implementation
// (node-mavlink, tests/mavlink/gimbal_peer.js) in mavlink_peer_test.cpp.
#include "qservo/sim/mavlink_gimbal.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <thread>
#include <vector>

#include "byte_link.hpp"
#include "qservo/base/units.hpp"
#include "qservo/drivers/mavlink_gimbal_device.hpp"

namespace qservo {
namespace {

using namespace std::chrono_literals;
using drivers::MavlinkGimbalDevice;
using sim::MavlinkGimbal;

// The shipped gimbal3's axes (config/devices/gimbal3.yaml), yaw limited to ±170° unless asked.
DeviceModel gimbal3(bool continuous_yaw = false, double pitch_max_deg = 120.0) {
  DeviceModel m;
  m.name = "test-gimbal";
  m.kinematics = Kinematics::kGimbal3;
  m.rate_hz = 250.0;
  auto axis = [](const char* name, Vec3 a, double lo, double hi, double v, double acc) {
    AxisSpec s;
    s.name = name;
    s.axis = a;
    s.min_rad = lo * kRadPerDeg;
    s.max_rad = hi * kRadPerDeg;
    s.max_vel_rad_s = v * kRadPerDeg;
    s.max_acc_rad_s2 = acc * kRadPerDeg;
    return s;
  };
  m.axes = {axis("yaw", Vec3::UnitZ(), -170, 170, 180, 720), axis("roll", Vec3::UnitX(), -45, 45, 120, 600),
            axis("pitch", Vec3::UnitY(), -100, pitch_max_deg, 150, 600)};
  m.axes[0].continuous = continuous_yaw;
  return *validate(m);
}

// The driver's link, wired to the simulated gimbal at the test's clock.
class LoopbackLink final : public drivers::detail::ByteLink {
 public:
  LoopbackLink(MavlinkGimbal& gimbal, const DeviceTime& clock) : gimbal_(gimbal), clock_(clock) {}
  bool send(std::span<const std::uint8_t> bytes) noexcept override {
    sent_.feed(bytes, [&](const mavlink::Frame& f) { frames.push_back(f); });
    if (silent) return true;
    replies_.clear();
    gimbal_.receive(clock_, bytes, replies_);
    queue();
    return true;
  }
  std::ptrdiff_t receive(std::span<std::uint8_t> into, Clock::time_point deadline) noexcept override {
    if (!silent) {
      replies_.clear();
      gimbal_.advance(clock_, replies_);
      queue();
    }
    if (inbox_.empty()) {
      // Nothing arrives: on a real wire the wait lasts until the deadline. Configure's retries
      // count on it; the cyclic tests need not wait.
      if (block_when_empty) std::this_thread::sleep_until(deadline);
      return 0;
    }
    std::size_t n = 0;
    while (n < into.size() && !inbox_.empty()) {
      into[n++] = inbox_.front();
      inbox_.pop_front();
    }
    return static_cast<std::ptrdiff_t>(n);
  }
  void discard_input() noexcept override { inbox_.clear(); }
  const std::string& name() const noexcept override { return name_; }
  double byte_time_s() const noexcept override { return 0.0; }

  bool silent = false;
  bool block_when_empty = false;
  std::vector<mavlink::Frame> frames;  ///< every frame the driver sent

 private:
  void queue() {
    for (std::size_t i = 0; i < replies_.count(); ++i) {
      const auto f = replies_.frame(i);
      inbox_.insert(inbox_.end(), f.begin(), f.end());
    }
  }
  MavlinkGimbal& gimbal_;
  const DeviceTime& clock_;
  sim::ByteReplies replies_;
  std::deque<std::uint8_t> inbox_;
  mavlink::Parser sent_;
  std::string name_ = "loopback";
};

struct Rig {
  explicit Rig(const DeviceModel& driver_model, const DeviceModel& gimbal_model, sim::FaultPlan faults = {},
               mavlink::GimbalSettings driver_ids = {}) {
    auto g = MavlinkGimbal::create(gimbal_model, sim::SimParams{}, mavlink::GimbalSettings{}, faults);
    EXPECT_TRUE(g) << (g ? "" : g.error().what());
    gimbal = std::move(*g);
    auto l = std::make_unique<LoopbackLink>(*gimbal, clock);
    link = l.get();
    auto d = MavlinkGimbalDevice::create(driver_model, driver_ids, std::move(l));
    EXPECT_TRUE(d) << (d ? "" : d.error().what());
    device = std::move(*d);
  }
  explicit Rig(const DeviceModel& m = gimbal3(), sim::FaultPlan faults = {}) : Rig(m, m, faults) {}

  template <typename Fn>
  std::size_t count_sent(Fn&& pred) const {
    std::size_t n = 0;
    for (const auto& f : link->frames) n += pred(f) ? 1u : 0u;
    return n;
  }

  DeviceTime clock{0};
  std::unique_ptr<MavlinkGimbal> gimbal;
  LoopbackLink* link = nullptr;
  std::unique_ptr<MavlinkGimbalDevice> device;
};

constexpr DeviceTime kPeriod = 4ms;  // 250 Hz

TEST(MavlinkGimbalDriver, ConfigureRequestsTheInformationAndTheStatusStreamWithoutMoving) {
  Rig r;
  auto info = r.device->configure(r.clock, {});
  ASSERT_TRUE(info) << info.error().what();
  EXPECT_EQ(info->axis_count, 3u);
  EXPECT_EQ(r.gimbal->status_interval(), kPeriod);  // SET_MESSAGE_INTERVAL at the device rate
  EXPECT_EQ(r.gimbal->setpoints(), 0u);
  // The driver's first frames: a heartbeat as an onboard controller, the request, the interval.
  ASSERT_GE(r.link->frames.size(), 3u);
  const auto hb = mavlink::unpack_heartbeat(r.link->frames[0]);
  EXPECT_EQ(r.link->frames[0].msgid, 0u);
  EXPECT_EQ(hb.type, 18);      // MAV_TYPE_ONBOARD_CONTROLLER
  EXPECT_EQ(hb.autopilot, 8);  // MAV_AUTOPILOT_INVALID
  EXPECT_EQ(r.link->frames[0].sysid, 1);
  EXPECT_EQ(r.link->frames[0].compid, 191);
  const auto req = mavlink::unpack_command_long(r.link->frames[1]);
  EXPECT_EQ(req.command, 512);
  EXPECT_EQ(req.param[0], 283.f);
  EXPECT_EQ(req.target_system, 1);
  EXPECT_EQ(req.target_component, 154);
  const auto iv = mavlink::unpack_command_long(r.link->frames[2]);
  EXPECT_EQ(iv.command, 511);
  EXPECT_EQ(iv.param[0], 285.f);
  EXPECT_EQ(iv.param[1], 4000.f);  // µs
  auto probe = r.device->probe(r.clock);
  ASSERT_TRUE(probe);
  EXPECT_EQ(mavlink::text(probe->info.vendor_name), "qservo");
  EXPECT_NEAR(probe->info.pitch_max, 100.0 * kRadPerDeg, 1e-6);  // qservo -100° (up) is MAVLink +100°
  EXPECT_NEAR(probe->info.pitch_min, -120.0 * kRadPerDeg, 1e-6);
  EXPECT_NEAR(probe->info.yaw_min, -170.0 * kRadPerDeg, 1e-6);
}

// Runs `seconds` of a joint-space sine within the travel through the driver; returns the
// largest |feedback - setpoint| after the first half second [rad].
double follow(Rig& r, double seconds, int* missed = nullptr) {
  EXPECT_EQ(r.device->activate(r.clock), IoResult::kOk);
  DeviceFeedback fb{};
  double worst = 0.0;
  int miss = 0;
  const double amp[3] = {40.0 * kRadPerDeg, 20.0 * kRadPerDeg, 30.0 * kRadPerDeg};  // peaks 80°, 40°, 60°
  const double w = 2.0 * M_PI * 0.3;
  const auto cycles = static_cast<int>(seconds / 0.004);
  for (int k = 0; k < cycles; ++k) {
    const double t = k * 0.004;
    DeviceCommand c;
    c.control = bits(ControlBit::kEnable);
    c.heartbeat = static_cast<std::uint16_t>(k);
    // 1 - cos: the setpoint starts at rest at the measured (zero) pose, its velocity exact.
    for (std::size_t i = 0; i < 3; ++i) {
      c.position_rad[i] = amp[i] * (1.0 - std::cos(w * t));
      c.velocity_rad_s[i] = amp[i] * w * std::sin(w * t);
    }
    r.clock = DeviceTime(k * kPeriod);
    const IoResult res = r.device->exchange(r.clock, c, fb);
    if (res == IoResult::kMissed) {
      ++miss;
      continue;
    }
    EXPECT_EQ(res, IoResult::kOk) << "cycle " << k;
    if (res != IoResult::kOk) break;
    if (t > 0.5) {
      for (std::size_t i = 0; i < 3; ++i) {
        const double e = std::abs(fb.position_rad[i] - c.position_rad[i]);
        if (e > worst && std::getenv("QSERVO_DEBUG"))
          std::printf("t %.3f axis %zu err %.3f deg (set %.3f fb %.3f)\n", t, i, e * kDegPerRad,
                      c.position_rad[i] * kDegPerRad, fb.position_rad[i] * kDegPerRad);
        worst = std::max(worst, e);
      }
    }
  }
  if (missed) *missed = miss;
  return worst;
}

TEST(MavlinkGimbalDriver, FollowsASetpointStreamAndSendsFkInFrd) {
  Rig r;
  ASSERT_TRUE(r.device->configure(r.clock, {}));
  int missed = 0;
  const double worst = follow(r, 4.0, &missed);
  std::printf("worst |feedback - setpoint| %.4f deg, %d cycles without a new status\n", worst * kDegPerRad, missed);
  // The status reports the attitude the drive reached after this setpoint: with the velocity
  // feedforward from the angular velocity it stays within docs/reference/targets.md's tracking p99 (0.1°).
  EXPECT_LT(worst * kDegPerRad, 0.1);
  EXPECT_LT(missed, 10);
  // Every SET_ATTITUDE: the gimbal's ids, ROLL_LOCK | PITCH_LOCK | YAW_IN_VEHICLE_FRAME, a unit q.
  const std::size_t sets = r.count_sent([](const mavlink::Frame& f) {
    if (f.msgid != 284) return false;
    const auto m = mavlink::unpack_set_attitude(f);
    EXPECT_EQ(m.target_system, 1);
    EXPECT_EQ(m.target_component, 154);
    EXPECT_EQ(m.flags, 4 | 8 | 32);
    EXPECT_NEAR(std::hypot(std::hypot(m.q[0], m.q[1]), std::hypot(m.q[2], m.q[3])), 1.0, 1e-6);
    return true;
  });
  EXPECT_EQ(sets, 1000u);
  EXPECT_EQ(r.gimbal->setpoints(), 1000u);
  // One heartbeat a second of simulated time (configure's first, then at 1, 2, 3 s).
  const std::size_t hbs = r.count_sent([](const mavlink::Frame& f) { return f.msgid == 0; });
  EXPECT_GE(hbs, 4u);
  EXPECT_LE(hbs, 5u);
}

TEST(MavlinkGimbalDriver, CameraPointingUpReachesTheGimbalAsPositivePitch) {
  Rig r;
  ASSERT_TRUE(r.device->configure(r.clock, {}));
  ASSERT_EQ(r.device->activate(r.clock), IoResult::kOk);
  DeviceFeedback fb{};
  DeviceCommand c;
  c.control = bits(ControlBit::kEnable);
  for (int k = 0; k < 400; ++k) {  // ramp the pitch to -20° (the camera 20° up) and hold
    c.position_rad[2] = -20.0 * kRadPerDeg * std::min(1.0, k / 250.0);
    c.velocity_rad_s[2] = k < 250 ? -20.0 * kRadPerDeg / 1.0 : 0.0;
    r.clock = DeviceTime(k * kPeriod);
    (void)r.device->exchange(r.clock, c, fb);
  }
  const auto& m = r.gimbal->last_setpoint();
  const Quat q(m.q[0], m.q[1], m.q[2], m.q[3]);
  EXPECT_NEAR(mavlink::frd_euler_rpy(q).y() * kDegPerRad, 20.0, 1e-4);  // MAVLink pitch +20°: up
  EXPECT_NEAR(fb.position_rad[2] * kDegPerRad, -20.0, 0.2);             // and back as qservo's -20°
}

TEST(MavlinkGimbalDriver, AFailureFlagIsAFaultThatHolds) {
  sim::FaultPlan plan;
  plan.drive_fault_at = DeviceTime(1s);
  Rig r(gimbal3(), plan);
  ASSERT_TRUE(r.device->configure(r.clock, {}));
  ASSERT_EQ(r.device->activate(r.clock), IoResult::kOk);
  DeviceFeedback fb{};
  DeviceCommand c;
  c.control = bits(ControlBit::kEnable);
  bool held = false;
  std::uint64_t sets_at_fault = 0;
  for (int k = 0; k < 500; ++k) {
    r.clock = DeviceTime(k * kPeriod);
    const IoResult res = r.device->exchange(r.clock, c, fb);
    if (res == IoResult::kHold) {
      if (!held) sets_at_fault = r.gimbal->setpoints();
      held = true;
      EXPECT_EQ(fb.fault, FaultCode::kDriveFault);
      EXPECT_TRUE(fb.has(StatusBit::kFault));
      EXPECT_FALSE(fb.has(StatusBit::kEnabled));
      EXPECT_EQ(fb.detail.code & mavlink::error_flags::kMotorError, mavlink::error_flags::kMotorError);
      ASSERT_NE(fb.detail.state, nullptr);
      EXPECT_STREQ(fb.detail.state, "motor error");
    } else {
      EXPECT_FALSE(held) << "the fault is latched: cycle " << k << " " << to_string(res);
    }
  }
  EXPECT_TRUE(held);
  EXPECT_EQ(r.gimbal->setpoints(), sets_at_fault) << "no setpoint after the fault";
}

TEST(MavlinkGimbalDriver, ASilentGimbalIsMissedThenLostAfterOneSecond) {
  Rig r;
  ASSERT_TRUE(r.device->configure(r.clock, {}));
  ASSERT_EQ(r.device->activate(r.clock), IoResult::kOk);
  DeviceFeedback fb{};
  DeviceCommand c;
  c.control = bits(ControlBit::kEnable);
  int k = 0;
  for (; k < 50; ++k) {
    r.clock = DeviceTime(k * kPeriod);
    (void)r.device->exchange(r.clock, c, fb);
  }
  r.link->silent = true;
  const DeviceTime silent_from = r.clock;
  IoResult res = IoResult::kOk;
  for (; k < 1000 && res != IoResult::kLost; ++k) {
    r.clock = DeviceTime(k * kPeriod);
    res = r.device->exchange(r.clock, c, fb);
    if (res != IoResult::kLost) {
      EXPECT_EQ(res, IoResult::kMissed);
    }
  }
  ASSERT_EQ(res, IoResult::kLost);
  const DeviceTime lost_after = r.clock - silent_from;
  EXPECT_GT(lost_after, 1s - kPeriod);
  EXPECT_LE(lost_after, 1s + 2 * kPeriod);
  EXPECT_EQ(r.device->lifecycle(), Lifecycle::kUnconfigured);
}

TEST(MavlinkGimbalDriver, RefusesTravelBeyondTheGimbalsLimits) {
  // The device file asks for pitch down to 130°, the gimbal reports 120° (MAVLink -120°).
  Rig r(gimbal3(false, 130.0), gimbal3(false, 120.0));
  auto info = r.device->configure(r.clock, {});
  ASSERT_FALSE(info);
  EXPECT_EQ(info.error().kind, ErrorKind::kMismatch);
  EXPECT_EQ(info.error().field, "axes[2].max_deg");
  EXPECT_NE(info.error().message.find("pitch"), std::string::npos) << info.error().message;
}

TEST(MavlinkGimbalDriver, AContinuousYawNeedsTheInfiniteYawCapability) {
  Rig r(gimbal3(true), gimbal3(false));
  auto info = r.device->configure(r.clock, {});
  ASSERT_FALSE(info);
  EXPECT_EQ(info.error().field, "axes[0].continuous");
  // And with a gimbal that has it, it is accepted.
  Rig ok(gimbal3(true), gimbal3(true));
  EXPECT_TRUE(ok.device->configure(ok.clock, {}));
}

TEST(MavlinkGimbalDriver, NeverSendsASetpointOutsideTheTravel) {
  Rig r;
  ASSERT_TRUE(r.device->configure(r.clock, {}));
  ASSERT_EQ(r.device->activate(r.clock), IoResult::kOk);
  DeviceFeedback fb{};
  DeviceCommand c;
  c.control = bits(ControlBit::kEnable);
  c.position_rad[1] = 60.0 * kRadPerDeg;  // roll travel is ±45°
  const std::size_t before = r.count_sent([](const mavlink::Frame& f) { return f.msgid == 284; });
  EXPECT_EQ(r.device->exchange(r.clock, c, fb), IoResult::kHold);
  EXPECT_EQ(fb.fault, FaultCode::kLimit);
  c.position_rad[1] = std::nan("");
  r.clock += kPeriod;
  EXPECT_EQ(r.device->exchange(r.clock, c, fb), IoResult::kHold);
  EXPECT_EQ(r.count_sent([](const mavlink::Frame& f) { return f.msgid == 284; }), before);
}

TEST(MavlinkGimbalDriver, WrongIdsAreUnreachableAndNameWhatWasHeard) {
  mavlink::GimbalSettings ids;
  ids.target_component = 155;
  Rig r(gimbal3(), gimbal3(), {}, ids);
  r.link->block_when_empty = true;
  auto info = r.device->configure(r.clock, {});
  ASSERT_FALSE(info);
  EXPECT_EQ(info.error().kind, ErrorKind::kUnreachable);
  EXPECT_NE(info.error().message.find("heard system 1 component 154"), std::string::npos) << info.error().message;
}

}  // namespace
}  // namespace qservo
