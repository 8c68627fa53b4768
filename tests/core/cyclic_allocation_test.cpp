// The cyclic paths never touch the heap: trajectory sampling (every method, with and without
// α), IK, follower step, limiter step, move sampling and stop planning, and the simulated
// device's exchange, and a jog device's poll (decode, shape, dead-man, a vanished device). The executable counts calls
// of the global operator new and the heap allocations Eigen attempts (support/counting_allocator.hpp) while a section
// is watched.
#include <gtest/gtest.h>

#include <vector>

#include "core/test_devices.hpp"
#include "qservo/base/units.hpp"
#include "qservo/interpolation/trajectory.hpp"
#include "qservo/jog/jog_input.hpp"
#include "qservo/planning/ik_follower.hpp"
#include "qservo/planning/joint_move.hpp"
#include "qservo/planning/setpoint_limiter.hpp"
#include "qservo/sim/sim_device.hpp"
#include "support/counting_allocator.hpp"
#include "support/jog_replay.hpp"

namespace qservo {
namespace {
using test::allocations_in;

Program four_keys(Method method) {
  Program p;
  p.method = method;
  p.keyframes = {{0.0, Quat::Identity(), 0.0},
                 {1.0, Quat(Eigen::AngleAxisd(0.6, Vec3::UnitZ())), 0.5},
                 {2.5, Quat(Eigen::AngleAxisd(0.4, Vec3(1, 1, 0).normalized())), 0.0},
                 {3.2, Quat(Eigen::AngleAxisd(-0.3, Vec3::UnitY())), 0.0}};
  return p;
}

TEST(CyclicPaths, TrajectorySamplingAllocatesNothing) {
  for (const Method m : kAllMethods) {
    SCOPED_TRACE(std::string(to_string(m)));
    auto traj = build_trajectory(four_keys(m));
    ASSERT_TRUE(traj) << traj.error().what();
    const Trajectory& tr = **traj;
    double sink = 0;
    const auto n = allocations_in([&] {
      for (int k = -10; k < 4000; ++k) {
        const double t = k * 0.001;
        const TrajectorySample s = tr.sample(t);
        const VelocitySample v = tr.sample_velocity(t);
        sink += s.q.w() + s.alpha.x() + v.omega.y();
      }
    });
    EXPECT_EQ(n.operator_new, 0);
    EXPECT_EQ(n.eigen, 0);
    EXPECT_TRUE(std::isfinite(sink));
  }
}

TEST(CyclicPaths, JogPollAllocatesNothing) {
  for (const char* file : {"spacemouse_separate.rec", "spacemouse_six_axis.rec", "gamepad.rec"}) {
    SCOPED_TRACE(file);
    double now = 0.0;
    auto rec = test::read_jog_recording(std::string(QSERVO_TEST_DATA_DIR) + "/jog/" + file);
    const auto layout = jog::spacemouse_layout(rec.device);
    jog::GamepadMapping pad;
    pad.axes.push_back({1, 1, 8, false, 0, 255, jog::JogChannel::kRz, true});
    pad.buttons.push_back({1, 5, 0, jog::JogAction::kRecord});
    jog::JogShaping joints;
    joints.target = jog::JogTarget::kJoints;
    joints.joint_count = 1;
    joints.joint_max_rad_s[0] = 1.0;
    jog::JogInput in(std::make_unique<test::ReplaySource>(std::move(rec), now),
                     layout ? jog::JogDecoder::spacemouse(*layout) : *jog::JogDecoder::gamepad(pad),
                     layout ? jog::JogShaping{} : joints);
    double sink = 0;
    const auto n = allocations_in([&] {
      for (int k = 0; k <= 400; ++k) {
        now = k * 0.001;
        const jog::JogCommand c = in.poll(now);
        sink += c.velocity_rad_s[0] + c.velocity_rad_s[2] + static_cast<double>(c.buttons);
        sink += static_cast<double>(in.stop_reason(c.stop).size());
      }
    });
    EXPECT_EQ(n.total(), 0);
    EXPECT_GT(in.counters().accepted, 2u);
    EXPECT_TRUE(std::isfinite(sink));
  }
}

TEST(CyclicPaths, SimDeviceExchangeAllocatesNothing) {
  const DeviceModel model = test::all_devices().front();
  auto dev = sim::SimDevice::create(model, sim::SimParams{});
  ASSERT_TRUE(dev) << dev.error().what();
  ASSERT_TRUE((*dev)->configure(DeviceTime{0}, DeviceSettings{200}));
  ASSERT_EQ((*dev)->activate(DeviceTime{0}), IoResult::kOk);
  DeviceCommand c;
  c.control = bits(ControlBit::kEnable);
  DeviceFeedback fb;
  int ok = 0;
  const auto n = allocations_in([&] {
    for (int k = 1; k <= 2000; ++k) {
      c.heartbeat = static_cast<std::uint16_t>(k);
      c.position_rad[0] = 0.2 * std::sin(k * 0.004);
      ok += (*dev)->exchange(DeviceTime{std::chrono::milliseconds(k)}, c, fb) == IoResult::kOk ? 1 : 0;
    }
  });
  EXPECT_EQ(n.operator_new, 0);
  EXPECT_EQ(n.eigen, 0);
  EXPECT_EQ(ok, 2000);
}

TEST(CyclicPaths, AllocateNothing) {
  int watched_sections = 0;
  for (const DeviceModel& m : test::all_devices()) {
    SCOPED_TRACE(m.name);
    const auto chain = test::chain_of(m);
    const JointLimits lim = chain.limits();
    IkFollower follower(chain, FollowerConfig{0.004, 5 * kRadPerDeg, 0.9, 0.5 * kRadPerDeg});
    SetpointLimiter limiter(lim, 0.004);
    const JointState rest{JointVector::Zero(lim.size()), JointVector::Zero(lim.size())};
    JointVector target = JointVector::Constant(lim.size(), 0.1);
    const auto move = JointMove::plan(rest, target, lim);
    ASSERT_TRUE(move);
    double sink = 0;
    const auto n = allocations_in([&] {
      FollowerSample s = follower.start(Quat::Identity(), Vec3::Zero(), rest.position_rad);
      for (int k = 1; k < 500; ++k) {
        const double t = k * 0.004;
        const Quat q(Eigen::AngleAxisd(0.8 * t, Vec3(0.3, 0.2, 1).normalized()));
        s = follower.step(q, Vec3(0.3, 0.2, 1).normalized() * 0.8);
        const IkSolution ik = chain.solve(q, s.position_rad);
        const LimitedSetpoint out = limiter.step(s.position_rad, s.velocity_rad_s);
        const JointState ms = move->sample(t);
        const JointMove stop = JointMove::stop(ms, lim);
        sink += ik.joints_rad[0] + out.position_rad[0] + stop.duration() + chain.forward(ms.position_rad).w();
      }
    });
    EXPECT_EQ(n.operator_new, 0);
    EXPECT_EQ(n.eigen, 0);
    EXPECT_TRUE(std::isfinite(sink));
    ++watched_sections;
  }
  EXPECT_EQ(watched_sections, 6);
}

// The counters themselves work: a vector's growth and a dynamic Eigen matrix are both seen.
TEST(CyclicPaths, TheCountersSeeBothKindsOfAllocation) {
  const auto by_new = allocations_in([] {
    std::vector<int> v(100, 1);
    test::keep(v.data());
    EXPECT_EQ(v.size(), 100u);
  });
  EXPECT_GT(by_new.operator_new, 0);
  const auto by_eigen = allocations_in([] {
    Eigen::MatrixXd m = Eigen::MatrixXd::Identity(8, 8);
    EXPECT_EQ(m.trace(), 8.0);
  });
  EXPECT_GT(by_eigen.eigen, 0) << "Eigen's own allocator is watched too";
}

}  // namespace
}  // namespace qservo
