#pragma once
// Joining a DDS domain the way a ROS 2 node does, for qservod's bridge and `qservo ctl --dds`
// alike, so that both find each other under the same environment (docs/guide/ros2.md):
//  - the domain id is the caller's (ROS_DOMAIN_ID, read by ros::domain_id_from_env);
//  - CYCLONEDDS_URI configures Cyclone as it does for rmw_cyclonedds;
//  - ROS_LOCALHOST_ONLY=1 keeps discovery and data on the loopback interface: the domain is
//    created with a loopback-only configuration, the user's CYCLONEDDS_URI applied on top.
// Private to the DDS libraries (Cyclone's C types in the interface).
#include <dds/dds.h>

#include <cstdint>

#include "qservo/base/expected.hpp"

namespace qservo::dds {

/// A domain participant and, under ROS_LOCALHOST_ONLY=1, the domain configured for it; both
/// deleted with the object (the participant first: deleting it deletes all it owns).
class RosParticipant {
 public:
  RosParticipant() = default;
  ~RosParticipant() { leave(); }
  RosParticipant(const RosParticipant&) = delete;
  RosParticipant& operator=(const RosParticipant&) = delete;

  /// Joins `domain_id`. The error says what failed and Cyclone's reason (kUnreachable).
  [[nodiscard]] Expected<bool> join(std::uint32_t domain_id);
  void leave() noexcept;

  [[nodiscard]] dds_entity_t get() const noexcept { return participant_; }

 private:
  dds_entity_t domain_ = 0;
  dds_entity_t participant_ = 0;
};

}  // namespace qservo::dds
