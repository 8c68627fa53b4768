#pragma once
// A DDS peer for tests, written on Cyclone DDS's C API with the generated ROS 2 types: what a
// ROS 2 node would do to a qservod on the network (read /NS/joint_states and /NS/orientation,
// publish a JointTrajectory, send Commands and read their Replies). It runs in the test's DDS
// environment (dds_env.hpp). Waits are on matched status or data, never fixed sleeps.
#include <dds/dds.h>

#include <chrono>
#include <cmath>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "dds/dds_participant.hpp"
#include "qservo_ros2.h"

namespace qservo::test {

struct JointStateSample {
  double stamp_s = 0.0;
  std::vector<std::string> names;
  std::vector<double> position, velocity;
};

struct OrientationSample {
  double stamp_s = 0.0;
  std::string frame_id;
  double x = 0, y = 0, z = 0, w = 1;
};

struct TrajectoryPointSpec {
  std::vector<double> positions;
  double time_from_start_s = 0.0;
  std::vector<double> velocities;
};

inline double stamp_seconds(const builtin_interfaces_msg_dds__Time_& t) {
  return static_cast<double>(t.sec) + static_cast<double>(t.nanosec) * 1e-9;
}

class CyclonePeer {
 public:
  explicit CyclonePeer(const std::string& ns) : ns_(ns) {
    // Deeper history than ROS's 10 on the readers: a test drains them less often than a node.
    dds_qos_t* deep = dds_create_qos();
    dds_qset_history(deep, DDS_HISTORY_KEEP_LAST, 2000);
    joint_states_ = pp_.reader(&sensor_msgs_msg_dds__JointState__desc, topic("joint_states"), deep);
    orientation_ = pp_.reader(&geometry_msgs_msg_dds__QuaternionStamped__desc, topic("orientation"), deep);
    replies_ = pp_.reader(&qservo_msgs_msg_dds__Reply__desc, topic("reply"), deep);
    dds_delete_qos(deep);
    trajectory_ = pp_.writer(&trajectory_msgs_msg_dds__JointTrajectory__desc, topic("joint_trajectory"));
    command_ = pp_.writer(&qservo_msgs_msg_dds__Command__desc, topic("command"));
  }
  CyclonePeer(const CyclonePeer&) = delete;
  CyclonePeer& operator=(const CyclonePeer&) = delete;

  /// Until every reader and writer here has matched the daemon's. That is this side's view of
  /// discovery: the daemon may learn of us a moment later, so ask() resends.
  [[nodiscard]] bool wait_connected(std::chrono::milliseconds timeout = std::chrono::seconds(20)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (matched_reader(joint_states_) && matched_reader(orientation_) && matched_reader(replies_) &&
          matched_writer(trajectory_) && matched_writer(command_))
        return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }

  /// Every JointState received so far (taken: each is returned once).
  std::vector<JointStateSample> take_joint_states() {
    std::vector<JointStateSample> out;
    take<sensor_msgs_msg_dds__JointState_>(joint_states_, [&](const sensor_msgs_msg_dds__JointState_& m) {
      JointStateSample s;
      s.stamp_s = stamp_seconds(m.header.stamp);
      for (std::uint32_t i = 0; i < m.name._length; ++i) s.names.emplace_back(m.name._buffer[i]);
      s.position.assign(m.position._buffer, m.position._buffer + m.position._length);
      s.velocity.assign(m.velocity._buffer, m.velocity._buffer + m.velocity._length);
      out.push_back(std::move(s));
    });
    return out;
  }
  /// Waits for at least `n` JointStates, accumulating them in `into`.
  bool wait_joint_states(std::vector<JointStateSample>& into, std::size_t n,
                         std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (into.size() < n && std::chrono::steady_clock::now() < deadline) {
      for (auto& s : take_joint_states()) into.push_back(std::move(s));
      if (into.size() < n) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return into.size() >= n;
  }

  std::vector<OrientationSample> take_orientations() {
    std::vector<OrientationSample> out;
    take<geometry_msgs_msg_dds__QuaternionStamped_>(
        orientation_, [&](const geometry_msgs_msg_dds__QuaternionStamped_& m) {
          out.push_back({stamp_seconds(m.header.stamp), m.header.frame_id != nullptr ? m.header.frame_id : "",
                         m.quaternion.x, m.quaternion.y, m.quaternion.z, m.quaternion.w});
        });
    return out;
  }

  /// Sends one Command on /NS/command and waits for the Reply with its id. The Command is
  /// resent every half second until then: a daemon that had not yet discovered this writer
  /// drops the first copy, and it answers a repeated id once (dds_bridge.hpp).
  std::optional<std::string> ask(const std::string& id, const std::string& target, const std::string& request,
                                 std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    qservo_msgs_msg_dds__Command_ c{};
    c.id = const_cast<char*>(id.c_str());
    c.target = const_cast<char*>(target.c_str());
    c.request = const_cast<char*>(request.c_str());
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    auto next_send = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() < deadline) {
      if (std::chrono::steady_clock::now() >= next_send) {
        if (dds_write(command_, &c) < 0) return std::nullopt;
        next_send += std::chrono::milliseconds(500);
      }
      std::optional<std::string> found;
      take<qservo_msgs_msg_dds__Reply_>(replies_, [&](const qservo_msgs_msg_dds__Reply_& r) {
        if (r.id != nullptr && id == r.id && r.reply != nullptr) found = r.reply;
      });
      if (found) return found;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return std::nullopt;
  }

  /// Publishes a JointTrajectory (stamp in CLOCK_REALTIME seconds; 0: start on arrival).
  bool publish_trajectory(const std::vector<std::string>& names, const std::vector<TrajectoryPointSpec>& points,
                          double stamp_s = 0.0) {
    std::vector<char*> name_ptrs;
    for (const auto& n : names) name_ptrs.push_back(const_cast<char*>(n.c_str()));
    std::vector<trajectory_msgs_msg_dds__JointTrajectoryPoint_> pts(points.size());
    std::vector<std::vector<double>> positions, velocities;
    for (const auto& p : points) {
      positions.push_back(p.positions);
      velocities.push_back(p.velocities);
    }
    for (std::size_t i = 0; i < points.size(); ++i) {
      auto& m = pts[i];
      m = {};
      m.positions._buffer = positions[i].data();
      m.positions._length = m.positions._maximum = static_cast<std::uint32_t>(positions[i].size());
      m.velocities._buffer = velocities[i].data();
      m.velocities._length = m.velocities._maximum = static_cast<std::uint32_t>(velocities[i].size());
      const double t = points[i].time_from_start_s;
      m.time_from_start.sec = static_cast<std::int32_t>(std::floor(t));
      m.time_from_start.nanosec = static_cast<std::uint32_t>(std::llround((t - std::floor(t)) * 1e9) % 1000000000);
    }
    trajectory_msgs_msg_dds__JointTrajectory_ msg{};
    msg.header.stamp.sec = static_cast<std::int32_t>(std::floor(stamp_s));
    msg.header.stamp.nanosec =
        static_cast<std::uint32_t>(std::llround((stamp_s - std::floor(stamp_s)) * 1e9) % 1000000000);
    msg.header.frame_id = const_cast<char*>("");
    msg.joint_names._buffer = name_ptrs.data();
    msg.joint_names._length = msg.joint_names._maximum = static_cast<std::uint32_t>(name_ptrs.size());
    msg.points._buffer = pts.data();
    msg.points._length = msg.points._maximum = static_cast<std::uint32_t>(pts.size());
    return dds_write(trajectory_, &msg) >= 0;
  }

 private:
  std::string topic(const std::string& leaf) const { return "rt/" + ns_ + "/" + leaf; }
  static bool matched_reader(dds_entity_t r) {
    dds_subscription_matched_status_t s{};
    return dds_get_subscription_matched_status(r, &s) == DDS_RETCODE_OK && s.current_count > 0;
  }
  static bool matched_writer(dds_entity_t w) {
    dds_publication_matched_status_t s{};
    return dds_get_publication_matched_status(w, &s) == DDS_RETCODE_OK && s.current_count > 0;
  }
  template <typename T, typename F>
  static void take(dds_entity_t reader, F&& each) {
    for (;;) {
      void* samples[16] = {};
      dds_sample_info_t infos[16];
      const dds_return_t n = dds_take(reader, samples, infos, 16, 16);
      if (n <= 0) return;
      for (dds_return_t i = 0; i < n; ++i)
        if (infos[i].valid_data) each(*static_cast<const T*>(samples[i]));
      dds_return_loan(reader, samples, n);
    }
  }

  std::string ns_;
  TestParticipant pp_;
  dds_entity_t joint_states_ = 0, orientation_ = 0, replies_ = 0, trajectory_ = 0, command_ = 0;
};

}  // namespace qservo::test
