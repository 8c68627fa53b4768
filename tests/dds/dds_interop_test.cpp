// Interop with an independent DDS implementation (issue 13, docs/guide/ros2.md): eProsima Fast DDS, the RMW ROS 2
// Humble uses by default, against a real `qservod --dds` on the in-process simulated gimbal. Fast DDS sees the daemon's
// /NS/joint_states as the device reports it, and its JointTrajectory moves the device there
// within the device's limits. Only the wire connects the two: this executable does not link
// Cyclone DDS.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "daemon/daemon_fixture.hpp"
#include "dds/dds_env.hpp"
#include "dds/fastdds_peer.hpp"
#include "qservo/base/units.hpp"
#include "qservo/config/device_file.hpp"

namespace qservo::test {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;

// The register map's unit: angles are int32 millidegrees, velocities int32 mdeg/s
// (docs/reference/generic-register-map.md); the simulated drive reports on that grid.
constexpr double kQuantumRad = 1e-3 / kDegPerRad;
// Rounding of doubles through deg <-> rad and JSON.
constexpr double kRoundingRad = 1e-9;

const std::vector<std::string> kAxes = {"yaw", "roll", "pitch"};  // config/devices/gimbal3.yaml, in file order

class DdsInterop : public ::testing::Test {
 protected:
  void SetUp() override { enter_test_dds_environment(); }

  /// The daemon on the simulated gimbal with DDS on, `extra` flags appended.
  static std::unique_ptr<Daemon> start_daemon(std::vector<std::string> extra = {}) {
    std::vector<std::string> flags = {"--dds", "--no-realtime"};
    flags.insert(flags.end(), extra.begin(), extra.end());
    auto d = std::make_unique<Daemon>(Daemon::sim_gimbal(), flags);
    EXPECT_TRUE(d->process->started());
    return d;
  }
};

/// Whether `x` [rad] lies on the register grid (a whole number of millidegrees).
bool on_register_grid(double x) {
  const double mdeg = x * kDegPerRad * 1e3;
  return std::abs(mdeg - std::round(mdeg)) < 1e-6;
}

// (a) /NS/joint_states (NS: the device name made a ROS name) carries the axis names in the
// device file's order and the measured positions the daemon's `status` reports, stamped with
// the measurement's CLOCK_REALTIME.
TEST_F(DdsInterop, FastDdsSubscriberSeesJointStatesMatchingStatus) {
  auto d = start_daemon();
  FastDdsPeer peer(test_domain_id(), QSERVO_FASTDDS_PROFILE);
  ASSERT_TRUE(peer.ok()) << peer.error();
  ASSERT_TRUE(peer.subscribe_joint_states("camera_gimbal"));
  ASSERT_TRUE(peer.wait_joint_states_matched(30s)) << "no Cyclone writer on rt/camera_gimbal/joint_states";

  // Away from zero first, so that matching positions says something: a goto over the socket.
  json r = d->ask({{"cmd", "goto"}, {"euler_deg", {{"seq", "ZYX"}, {"angles", {30, 10, -5}}}}, {"duration", 1.0}});
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  json s = d->wait_state("holding", 20);
  ASSERT_EQ(s.value("state", ""), "holding") << s.dump();

  // Holding is the plan's end; the drive settles after it. Once the samples say the device is
  // at rest, status and the samples after it describe the same pose.
  auto at_rest = [](const std::vector<JointStateSample>& all) {
    if (all.empty()) return false;
    for (double v : all.back().velocity)
      if (std::abs(v) > kRoundingRad) return false;
    return true;
  };
  ASSERT_TRUE(peer.wait_joint_states(at_rest, 20s)) << "never at rest";
  s = d->ask({{"cmd", "status"}});
  ASSERT_EQ(s["joints_deg"].size(), kAxes.size()) << s.dump();
  const std::int64_t after_status = realtime_now_ns();
  ASSERT_TRUE(peer.wait_joint_states(
      [&](const std::vector<JointStateSample>& all) { return !all.empty() && all.back().received_ns > after_status; },
      10s))
      << "no JointState after status (" << peer.joint_state_count() << " in all)";

  const std::vector<JointStateSample> all = peer.joint_states();
  const JointStateSample& last = all.back();
  ASSERT_EQ(last.name, kAxes);
  ASSERT_EQ(last.position.size(), kAxes.size());
  ASSERT_EQ(last.velocity.size(), kAxes.size());
  for (std::size_t i = 0; i < kAxes.size(); ++i) {
    const double status_rad = s["joints_deg"][i].get<double>() / kDegPerRad;
    EXPECT_NEAR(last.position[i], status_rad, kQuantumRad + kRoundingRad) << kAxes[i];
    EXPECT_TRUE(on_register_grid(last.position[i])) << kAxes[i] << " " << last.position[i] << " rad";
    EXPECT_NEAR(last.velocity[i], 0.0, kQuantumRad + kRoundingRad) << kAxes[i] << " at rest";
  }
  EXPECT_GT(std::abs(last.position[0]), 0.1) << "the goto moved yaw";

  // Stamps: measurement times on this machine's CLOCK_REALTIME, so never after the sample
  // arrived (1 ms for the monotonic-to-realtime mapping) nor older than a stalled machine
  // explains, and never going back.
  std::int64_t previous = 0;
  for (const JointStateSample& j : all) {
    EXPECT_EQ(j.name, kAxes);
    EXPECT_LE(j.stamp_ns, j.received_ns + 1'000'000) << "stamped in the future";
    EXPECT_GE(j.stamp_ns, j.received_ns - 2'000'000'000) << "stamped long before it arrived";
    EXPECT_GE(j.stamp_ns, previous) << "stamps go back";
    previous = j.stamp_ns;
  }
}

// (b) A JointTrajectory as a joint_trajectory_controller client sends it (header.stamp zero =
// now, one point, time_from_start 1.5 s, joint names in another order than the device's) moves
// the device to that point, within the axes' velocity limits and travel all the way.
TEST_F(DdsInterop, FastDdsJointTrajectoryMovesDeviceWithinLimits) {
  auto d = start_daemon({"--ros-namespace", "interop_gimbal"});
  const auto cfg = host::load_device_file(d->device.path());
  ASSERT_TRUE(cfg) << cfg.error().what();
  const auto& axes = cfg->model.axes;
  ASSERT_EQ(axes.size(), kAxes.size());

  FastDdsPeer peer(test_domain_id(), QSERVO_FASTDDS_PROFILE);
  ASSERT_TRUE(peer.ok()) << peer.error();
  ASSERT_TRUE(peer.subscribe_joint_states("interop_gimbal"));
  ASSERT_TRUE(peer.advertise_joint_trajectory("interop_gimbal"));
  ASSERT_TRUE(peer.wait_joint_states_matched(30s)) << "no writer on rt/interop_gimbal/joint_states";
  ASSERT_TRUE(peer.wait_joint_trajectory_matched(30s)) << "no reader on rt/interop_gimbal/joint_trajectory";
  ASSERT_TRUE(peer.wait_joint_states([](const auto& all) { return !all.empty(); }, 10s));
  const std::vector<double> start = peer.joint_states().back().position;

  // Inside the travel (roll ±45°, pitch -100..120°), on the register grid; yaw, roll, pitch.
  const std::vector<double> target = {40.0 / kDegPerRad, -20.0 / kDegPerRad, 35.0 / kDegPerRad};
  // The goal names the joints pitch, yaw, roll.
  const std::vector<std::string> goal_names = {"pitch", "yaw", "roll"};
  const TrajectoryPointSpec point{{target[2], target[0], target[1]}, 1.5};
  auto moved = [&](const std::vector<JointStateSample>& all) {
    if (all.empty()) return false;
    for (std::size_t i = 0; i < kAxes.size(); ++i)
      if (std::abs(all.back().position[i] - start[i]) > 10 * kQuantumRad) return true;
    return false;
  };
  // Matched on this side does not say the daemon's reader has matched this writer yet; a goal
  // the daemon never saw is sent again (the same goal, so a repeat is harmless).
  bool started = false;
  for (int attempt = 0; attempt < 3 && !started; ++attempt) {
    ASSERT_TRUE(peer.publish_joint_trajectory(goal_names, {point}));
    started = peer.wait_joint_states(moved, 5s);
  }
  ASSERT_TRUE(started) << "the device never left " << start[0] << ", " << start[1] << ", " << start[2];

  auto arrived = [&](const std::vector<JointStateSample>& all) {
    for (std::size_t i = 0; i < kAxes.size(); ++i)
      if (std::abs(all.back().position[i] - target[i]) > kQuantumRad + kRoundingRad) return false;
    return true;
  };
  EXPECT_TRUE(peer.wait_joint_states(arrived, 20s))
      << "never reached the target; status " << d->ask({{"cmd", "status"}}).dump();

  const std::vector<JointStateSample> all = peer.joint_states();
  const JointStateSample& last = all.back();
  for (std::size_t i = 0; i < kAxes.size(); ++i)
    EXPECT_NEAR(last.position[i], target[i], kQuantumRad + kRoundingRad) << kAxes[i];
  int reported = 0;
  for (std::size_t k = 0; k < all.size(); ++k) {
    const JointStateSample& j = all[k];
    ASSERT_EQ(j.name, kAxes);
    for (std::size_t i = 0; i < axes.size(); ++i) {
      const AxisSpec& a = axes[i];
      const double v = j.velocity[i];
      const double q = j.position[i];
      if (std::abs(v) > a.max_vel_rad_s + kQuantumRad + kRoundingRad && ++reported <= 10)
        ADD_FAILURE() << "sample " << k << ": " << a.name << " velocity " << v * kDegPerRad << " deg/s beyond "
                      << a.max_vel_rad_s * kDegPerRad;
      if (!a.continuous && (q < a.min_rad - kQuantumRad || q > a.max_rad + kQuantumRad) && ++reported <= 10)
        ADD_FAILURE() << "sample " << k << ": " << a.name << " position " << q * kDegPerRad
                      << " deg outside its travel";
    }
  }
  // It really moved there, and not in one step: samples in between.
  EXPECT_GT(all.size(), 10u);
  // Reached when time_from_start says, not sooner: from the first sample that had left the
  // start to the first at the target (the daemon's measurement stamps; a stalled machine
  // only lengthens it), the move's 1.5 s less the ends within 10 mdeg of start and target.
  auto first = [&](const auto& done) {
    std::vector<JointStateSample> upto;
    for (const JointStateSample& j : all) {
      upto.push_back(j);
      if (done(upto)) return j.stamp_ns;
    }
    return std::int64_t{0};
  };
  const double took_s = static_cast<double>(first(arrived) - first(moved)) * 1e-9;
  EXPECT_GT(took_s, point.time_from_start_s - 0.25) << "faster than time_from_start";

  // The daemon agrees: holding at the target.
  const json s = d->wait_state("holding", 10);
  ASSERT_EQ(s.value("state", ""), "holding") << s.dump();
  for (std::size_t i = 0; i < kAxes.size(); ++i)
    EXPECT_NEAR(s["joints_deg"][i].get<double>() / kDegPerRad, target[i], kQuantumRad + kRoundingRad) << kAxes[i];
}

}  // namespace
}  // namespace qservo::test
