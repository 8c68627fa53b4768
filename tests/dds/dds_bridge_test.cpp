// qservod --dds against a Cyclone DDS peer in the test (tests/dds/cyclone_peer.hpp): a real
// daemon process on the in-process simulated gimbal, DDS on loopback in a domain of the test's
// own. What a ROS 2 node sees and does: joint states and orientation, Commands and their
// Replies, JointTrajectory goals followed or refused; and the command line's refusals.
#include <gtest/gtest.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "daemon/daemon_fixture.hpp"
#include "dds/cyclone_peer.hpp"
#include "qservo/config/device_file.hpp"
#include "qservo/joints/kinematics.hpp"
#include "support/process.hpp"

namespace qservo::test {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
/// The register map's position step (1 mdeg) [rad], with a little room for the double round trip.
constexpr double kQuantum_rad = 1.01e-3 * kDeg;

double realtime_now_s() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

host::DeviceConfig gimbal() {
  auto c = host::load_device_file(std::string(QSERVO_CONFIG_DIR) + "/devices/gimbal3.yaml");
  if (!c) throw std::runtime_error(c.error().what());
  return *c;
}

/// The gimbal's axis names in chain order (yaw, roll, pitch).
const std::vector<std::string>& axes() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const AxisSpec& a : gimbal().model.axes) n.push_back(a.name);
    return n;
  }();
  return names;
}

/// A daemon with --dds on the simulated gimbal, and a peer connected to it.
struct DdsRig {
  explicit DdsRig(std::vector<std::string> extra = {})
      : daemon((enter_test_dds_environment(), Daemon::sim_gimbal()), with_dds(std::move(extra))), peer("cam") {
    EXPECT_TRUE(daemon.wait_state("idle", 15).is_object()) << "the daemon serves its socket";
    EXPECT_TRUE(peer.wait_connected()) << "the peer discovered the daemon's topics";
    // A round trip: the daemon has discovered this peer too (its Commands reach it).
    EXPECT_TRUE(peer.ask("hello", "cam", R"({"cmd":"status"})").has_value());
  }
  static std::vector<std::string> with_dds(std::vector<std::string> extra) {
    std::vector<std::string> a = {"--no-realtime", "--dds", "--ros-namespace", "cam", "--dds-rate-hz", "125"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  Daemon daemon;
  CyclonePeer peer;
};

nlohmann::json ask_json(CyclonePeer& peer, const std::string& id, const std::string& request) {
  const auto reply = peer.ask(id, "cam", request);
  if (!reply) return nlohmann::json();
  return nlohmann::json::parse(*reply, nullptr, false);
}

/// JointStates until the device has rested at `target` (every axis within a quantum for 0.2 s).
std::vector<JointStateSample> follow_until_rest(CyclonePeer& peer, const std::vector<double>& target,
                                                double timeout_s) {
  std::vector<JointStateSample> seen;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  double rest_since = -1.0;
  while (std::chrono::steady_clock::now() < deadline) {
    for (auto& s : peer.take_joint_states()) {
      bool there = s.position.size() == target.size();
      for (std::size_t i = 0; there && i < target.size(); ++i)
        there = std::abs(s.position[i] - target[i]) <= kQuantum_rad;
      if (!there)
        rest_since = -1.0;
      else if (rest_since < 0.0)
        rest_since = s.stamp_s;
      const bool rested = rest_since >= 0.0 && s.stamp_s - rest_since >= 0.2;
      seen.push_back(std::move(s));
      if (rested) return seen;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return seen;
}

void expect_within_limits(const std::vector<JointStateSample>& seen) {
  const host::DeviceConfig config = gimbal();
  for (const auto& s : seen)
    for (std::size_t i = 0; i < s.position.size() && i < config.model.axes.size(); ++i) {
      const AxisSpec& a = config.model.axes[i];
      EXPECT_LE(std::abs(s.velocity[i]), a.max_vel_rad_s * 1.001 + kQuantum_rad) << a.name << " at " << s.stamp_s;
      if (a.continuous) continue;
      EXPECT_GE(s.position[i], a.min_rad - kQuantum_rad) << a.name;
      EXPECT_LE(s.position[i], a.max_rad + kQuantum_rad) << a.name;
    }
}

TEST(DdsBridge, JointStatesNameTheAxesAndCarryTheMeasuredPose) {
  DdsRig rig;
  // Somewhere other than the start: a goto over the socket, then rest there.
  ASSERT_TRUE(rig.daemon.ask(
      {{"cmd", "goto"}, {"euler_deg", {{"seq", "ZYX"}, {"angles", {20, -10, 5}}}}, {"duration", 0.5}})["ok"]);
  ASSERT_TRUE(rig.daemon.wait_state("holding", 10)["state"] == "holding");
  // At rest (the drive settles after the move): the measured velocity zero for a while.
  std::vector<JointStateSample> seen;
  int still = 0;
  for (int k = 0; k < 2000 && still < 25; ++k) {
    seen.clear();
    ASSERT_TRUE(rig.peer.wait_joint_states(seen, 1));
    bool zero = true;
    for (const double v : seen.back().velocity) zero = zero && v == 0.0;
    still = zero ? still + 1 : 0;
  }
  ASSERT_GE(still, 25) << "the device came to rest";
  const double asked_at = realtime_now_s();
  const nlohmann::json status = rig.daemon.ask({{"cmd", "status"}});
  seen.clear();
  ASSERT_TRUE(rig.peer.wait_joint_states(seen, 5));
  const JointStateSample s = seen.back();
  EXPECT_EQ(s.names, axes());
  ASSERT_EQ(s.position.size(), 3u);
  ASSERT_EQ(s.velocity.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(s.position[i], status["joints_deg"][i].get<double>() * kDeg, kQuantum_rad) << axes()[i];
    EXPECT_EQ(s.velocity[i], 0.0) << "at rest";
  }
  // Stamped with the measurement time on CLOCK_REALTIME: within the stalls of a loaded
  // machine of when it was asked, and in order.
  EXPECT_NEAR(s.stamp_s, asked_at, 2.0);
  for (std::size_t k = 1; k < seen.size(); ++k) EXPECT_GT(seen[k].stamp_s, seen[k - 1].stamp_s);
  // At --dds-rate-hz 125 from a 250 Hz loop: every second record, 8 ms apart by their
  // measurement stamps (the median: a stall of the machine restarts the schedule).
  ASSERT_TRUE(rig.peer.wait_joint_states(seen, 60));
  std::vector<double> gaps;
  for (std::size_t k = 1; k < seen.size(); ++k) gaps.push_back(seen[k].stamp_s - seen[k - 1].stamp_s);
  std::nth_element(gaps.begin(), gaps.begin() + static_cast<std::ptrdiff_t>(gaps.size() / 2), gaps.end());
  EXPECT_NEAR(gaps[gaps.size() / 2], 0.008, 0.001) << "median interval of the JointState stamps";

  // The orientation is the chain's FK of those joints, in frame NS/base (x, y, z, w).
  const auto chain = KinematicChain::build(gimbal().model);
  ASSERT_TRUE(chain.has_value());
  std::vector<OrientationSample> o;
  for (int tries = 0; tries < 200 && o.empty(); ++tries) {
    o = rig.peer.take_orientations();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_FALSE(o.empty());
  EXPECT_EQ(o.back().frame_id, "cam/base");
  JointVector x(3);
  for (Eigen::Index i = 0; i < 3; ++i) x[i] = s.position[static_cast<std::size_t>(i)];
  const Quat q = chain->forward(x);
  const double dot = std::abs(q.w() * o.back().w + q.x() * o.back().x + q.y() * o.back().y + q.z() * o.back().z);
  EXPECT_NEAR(dot, 1.0, 1e-9) << "the measured orientation";
}

TEST(DdsBridge, CommandsGetTheirRepliesAndBadOnesAnError) {
  DdsRig rig;
  const nlohmann::json status = ask_json(rig.peer, "s-1", R"({"cmd":"status"})");
  ASSERT_TRUE(status.is_object());
  EXPECT_TRUE(status.value("ok", false));
  EXPECT_EQ(status.value("state", ""), "idle");

  // Bad requests: an error reply each, and the daemon goes on.
  for (const std::string& bad :
       {std::string("not json"), std::string(R"({"cmd":"fly"})"), std::string(R"({"cmd":"start","at":"soon"})"),
        std::string(R"({"cmd":"subscribe"})"), std::string(70 * 1024, '{')}) {
    const nlohmann::json r = ask_json(rig.peer, "bad-" + std::to_string(bad.size()), bad);
    ASSERT_TRUE(r.is_object()) << bad.substr(0, 40);
    EXPECT_FALSE(r.value("ok", true)) << bad.substr(0, 40);
    EXPECT_FALSE(r.value("error", "").empty()) << bad.substr(0, 40);
  }
  const auto subscribe = ask_json(rig.peer, "sub", R"({"cmd":"subscribe"})");
  EXPECT_NE(subscribe.value("error", "").find("joint_states"), std::string::npos) << subscribe.dump();

  // A repeated id is answered from memory, not run again: `record` twice under one id keeps
  // one keyframe; a new id records the next.
  const auto first = ask_json(rig.peer, "r-1", R"({"cmd":"record"})");
  ASSERT_TRUE(first.value("ok", false)) << first.dump();
  EXPECT_EQ(first.value("keyframe", -1), 0);
  EXPECT_EQ(ask_json(rig.peer, "r-1", R"({"cmd":"record"})"), first);
  EXPECT_EQ(ask_json(rig.peer, "r-2", R"({"cmd":"record"})").value("keyframe", -1), 1) << "a new id runs";
  EXPECT_TRUE(rig.daemon.ask({{"cmd", "status"}})["ok"]) << "the socket still serves";
}

TEST(DdsBridge, AOnePointTrajectoryMovesTheDeviceThereWithinItsLimits) {
  DdsRig rig;
  const std::vector<double> target = {30 * kDeg, -20 * kDeg, 10 * kDeg};
  // Names in another order than the device's: the goal maps them.
  ASSERT_TRUE(rig.peer.publish_trajectory({"pitch", "yaw", "roll"}, {{{target[2], target[0], target[1]}, 1.5, {}}}));
  const auto seen = follow_until_rest(rig.peer, target, 15.0);
  ASSERT_FALSE(seen.empty());
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(seen.back().position[i], target[i], kQuantum_rad) << axes()[i];
  // It took at least time_from_start (goto's "at least this long").
  double left = -1.0;
  for (const auto& s : seen)
    if (left < 0.0 && std::abs(s.position[0]) > kQuantum_rad) left = s.stamp_s;
  double arrived = -1.0;
  for (const auto& s : seen)
    if (arrived < 0.0 && std::abs(s.position[0] - target[0]) <= kQuantum_rad) arrived = s.stamp_s;
  ASSERT_GE(left, 0.0);
  EXPECT_GE(arrived - left, 1.5 - 0.1);
  expect_within_limits(seen);
}

TEST(DdsBridge, ASeveralPointTrajectoryPlaysAsAProgram) {
  DdsRig rig;
  const std::vector<double> mid = {10 * kDeg, -5 * kDeg, 0.0}, end = {25 * kDeg, 5 * kDeg, -5 * kDeg};
  ASSERT_TRUE(rig.peer.publish_trajectory(axes(), {{mid, 1.0, {}}, {end, 2.0, {}}}));
  ASSERT_EQ(rig.daemon.wait_state("playing", 10).value("state", ""), "playing");
  const auto seen = follow_until_rest(rig.peer, end, 15.0);
  ASSERT_FALSE(seen.empty());
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(seen.back().position[i], end[i], 2 * kQuantum_rad) << axes()[i];
  // It passed the middle point on the way.
  double closest = 1e9;
  for (const auto& s : seen) {
    double d = 0.0;
    for (std::size_t i = 0; i < 3; ++i) d = std::max(d, std::abs(s.position[i] - mid[i]));
    closest = std::min(closest, d);
  }
  EXPECT_LT(closest, 0.2 * kDeg);
  expect_within_limits(seen);
}

TEST(DdsBridge, RefusedTrajectoriesDoNotMoveTheDevice) {
  DdsRig rig;
  const std::vector<double> target = {30 * kDeg, -20 * kDeg, 10 * kDeg};
  const double nan = std::nan("");
  // Each refused for its own reason (the log says which): an unknown joint, a missing one, a
  // NaN, a past stamp, outside travel (roll, the second axis, has ±45°), times not increasing.
  ASSERT_TRUE(rig.peer.publish_trajectory({"yaw", "pitch", "twist"}, {{target, 1.0, {}}}));
  ASSERT_TRUE(rig.peer.publish_trajectory({"yaw", "pitch"}, {{{target[0], target[1]}, 1.0, {}}}));
  ASSERT_TRUE(rig.peer.publish_trajectory(axes(), {{{target[0], nan, target[2]}, 1.0, {}}}));
  ASSERT_TRUE(rig.peer.publish_trajectory(axes(), {{target, 1.0, {}}}, realtime_now_s() - 5.0));
  ASSERT_TRUE(rig.peer.publish_trajectory(axes(), {{{0.0, 80 * kDeg, 0.0}, 1.0, {}}}));
  ASSERT_TRUE(rig.peer.publish_trajectory(axes(), {{target, 1.0, {}}, {target, 1.0, {}}}));
  // Then two round trips on the command topic: the bridge takes commands before goals on each
  // wake-up, so by the second reply it has taken every goal published before the first.
  ASSERT_TRUE(ask_json(rig.peer, "after-1", R"({"cmd":"status"})").is_object());
  const nlohmann::json status = ask_json(rig.peer, "after-2", R"({"cmd":"status"})");
  ASSERT_TRUE(status.is_object());
  EXPECT_EQ(status.value("state", ""), "idle") << status.dump();
  std::vector<JointStateSample> seen;
  ASSERT_TRUE(rig.peer.wait_joint_states(seen, 20));
  for (const auto& s : seen)
    for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(s.position[i], seen.front().position[i], kQuantum_rad);
}

// ROS_LOCALHOST_ONLY=1 (no CYCLONEDDS_URI): the daemon configures loopback itself, and a peer
// on loopback finds it there.
TEST(DdsBridge, LocalhostOnlyIsFoundOnLoopback) {
  setenv("ROS_DOMAIN_ID", std::to_string(test_domain_id()).c_str(), 1);
  setenv("ROS_LOCALHOST_ONLY", "1", 1);
  unsetenv("CYCLONEDDS_URI");
  Daemon daemon(Daemon::sim_gimbal(), DdsRig::with_dds({}));
  enter_test_dds_environment();  // the peer: the tests' own loopback configuration
  CyclonePeer peer("cam");
  ASSERT_TRUE(daemon.wait_state("idle", 15).is_object());
  ASSERT_TRUE(peer.wait_connected()) << "discovered over loopback";
  std::vector<JointStateSample> seen;
  EXPECT_TRUE(peer.wait_joint_states(seen, 10));
  EXPECT_TRUE(peer.ask("lo", "cam", R"({"cmd":"status"})").has_value());
}

// The command line: bad input is exit 2 with the reason, and never opens the device.
TEST(DdsBridge, BadDdsOptionsExitTwoWithTheReason) {
  enter_test_dds_environment();
  TempFile device(Daemon::sim_gimbal(), "device.yaml");
  const std::string base =
      std::string(QSERVOD) + " --no-realtime --device " + device.path() + " --socket " + device.dir() + "/q.sock ";
  struct Case {
    std::string args, env, says;
  };
  const std::vector<Case> cases = {
      {"--dds --ros-namespace camera-gimbal", "", "'-'"}, {"--dds --ros-namespace /cam", "", "leading '/'"},
      {"--dds --ros-namespace cam__a", "", "'__'"},       {"--dds --dds-rate-hz 1000", "", "above the device rate"},
      {"--dds --dds-rate-hz fast", "", "dds-rate-hz"},    {"--ros-namespace cam", "", "need --dds"},
      {"--dds", "ROS_DOMAIN_ID=233 ", "ROS_DOMAIN_ID"},   {"--dds", "ROS_DOMAIN_ID=one ", "ROS_DOMAIN_ID"},
  };
  for (const Case& c : cases) {
    const ProcessResult r = run_process(c.env + base + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.says), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_EQ(r.output.find("camera-gimbal (gimbal3"), std::string::npos) << "the device was not opened: " << c.args;
  }
}

}  // namespace
}  // namespace qservo::test
