#pragma once
// qservod on DDS (docs/guide/ros2.md): one Cyclone DDS participant in
// domain ROS_DOMAIN_ID, configured by CYCLONEDDS_URI as for ROS 2, with
//  - out: rt/NS/joint_states (sensor_msgs/JointState: axis names in chain order, measured
//    position [rad] and velocity [rad/s], stamped with the measurement time on
//    CLOCK_REALTIME) and rt/NS/orientation (geometry_msgs/QuaternionStamped: FK of the
//    measured joints in frame NS/base), at most at the telemetry rate;
//  - in: rt/NS/joint_trajectory (trajectory_msgs/JointTrajectory, checked by
//    ros::check_trajectory: one point starting now is a goto, anything else a program through
//    `load`'s checks and a `start`), rt/qservo/command and rt/NS/command (qservo_msgs/Command:
//    one control-socket request), answered on rt/NS/reply (qservo_msgs/Reply).
//
// Threads: every DDS call runs on the bridge's own thread ("qservo-dds", normal priority) or
// on Cyclone's threads, never on the control thread. Records reach it from the Session's
// telemetry thread through a ring (drops counted, the telemetry thread never waits), so DDS
// cannot delay the loop. Commands run through ControlCommands like the socket's, one at a
// time with the socket's requests; telemetry waits while one runs (a `load` of a long
// program, a command the loop takes up to 2 s to answer).
//
// A Command is answered once per id: a repeated id (a client resending because it could not
// know whether its first copy arrived before discovery completed) gets the first reply again
// without running the request twice.
#include <cstdint>
#include <memory>
#include <string>

#include "control_commands.hpp"
#include "qservo/base/expected.hpp"
#include "qservo/runtime/session.hpp"

namespace qservo::dds {

struct BridgeOptions {
  std::string ns;               ///< ROS namespace (valid: ros::check_namespace)
  std::uint32_t domain_id = 0;  ///< DDS domain (ROS_DOMAIN_ID)
  double rate_hz = 50.0;        ///< telemetry rate, at most the device rate
};

class DdsBridge {
 public:
  /// Joins the domain, creates the topics and starts the thread; the error says why not
  /// (kUnreachable: Cyclone could not create the participant, e.g. a bad CYCLONEDDS_URI).
  [[nodiscard]] static Expected<std::unique_ptr<DdsBridge>> open(runtime::Session& session,
                                                                 daemon::ControlCommands& commands,
                                                                 const BridgeOptions& options);
  ~DdsBridge();
  DdsBridge(const DdsBridge&) = delete;
  DdsBridge& operator=(const DdsBridge&) = delete;

  /// Leaves the domain: stops the thread (a request under way finishes first) and deletes
  /// every DDS entity. Idempotent.
  void stop();

  struct Impl;

 private:
  explicit DdsBridge(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace qservo::dds
