#pragma once
// A small eProsima Fast DDS client for the interop tests: an implementation written
// independently of the daemon's Cyclone DDS, in the tests' DDS environment (the loopback
// profile of dds/fastdds_loopback.xml, the domain of dds_env.hpp). It subscribes to a
// daemon's /NS/joint_states and publishes JointTrajectory goals to /NS/joint_trajectory, with
// ROS 2's default QoS (RELIABLE, KEEP_LAST 10, VOLATILE). No Fast DDS type in this header.
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace qservo::test {

/// One sensor_msgs/JointState as received.
struct JointStateSample {
  std::vector<std::string> name;
  std::vector<double> position;  ///< [rad]
  std::vector<double> velocity;  ///< [rad/s]
  std::int64_t stamp_ns = 0;     ///< header.stamp [ns since the epoch]
  std::int64_t received_ns = 0;  ///< CLOCK_REALTIME when it reached the listener [ns]
};

/// One trajectory_msgs/JointTrajectoryPoint (positions only).
struct TrajectoryPointSpec {
  std::vector<double> positions;  ///< [rad]
  double time_from_start_s = 0;
};

/// CLOCK_REALTIME now [ns since the epoch].
std::int64_t realtime_now_ns();

class FastDdsPeer {
 public:
  /// A participant in `domain_id` with the loopback profile (`profile_path`).
  FastDdsPeer(std::uint32_t domain_id, const std::string& profile_path);
  ~FastDdsPeer();
  FastDdsPeer(const FastDdsPeer&) = delete;
  FastDdsPeer& operator=(const FastDdsPeer&) = delete;

  /// Whether the participant exists (the profile loaded, the domain joined).
  [[nodiscard]] bool ok() const;
  /// What went wrong when not ok().
  [[nodiscard]] const std::string& error() const;

  /// A reader on rt/NS/joint_states; every sample from then on is kept.
  bool subscribe_joint_states(const std::string& ns);
  /// A writer on rt/NS/joint_trajectory.
  bool advertise_joint_trajectory(const std::string& ns);

  /// Waits until the reader (writer) has matched at least one remote writer (reader).
  bool wait_joint_states_matched(std::chrono::milliseconds timeout);
  bool wait_joint_trajectory_matched(std::chrono::milliseconds timeout);

  /// Publishes a JointTrajectory (header.stamp `stamp_ns`, 0 = now).
  bool publish_joint_trajectory(const std::vector<std::string>& joint_names,
                                const std::vector<TrajectoryPointSpec>& points, std::int64_t stamp_ns = 0);

  /// Every JointState received so far, oldest first.
  [[nodiscard]] std::vector<JointStateSample> joint_states() const;
  [[nodiscard]] std::size_t joint_state_count() const;
  /// Waits until `done` holds for the samples received so far (checked at each new sample);
  /// returns whether it did within `timeout`.
  bool wait_joint_states(const std::function<bool(const std::vector<JointStateSample>&)>& done,
                         std::chrono::milliseconds timeout);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace qservo::test
