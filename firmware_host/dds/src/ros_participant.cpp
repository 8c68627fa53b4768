#include "ros_participant.hpp"

#include <cstdlib>
#include <string>
#include <string_view>

namespace qservo::dds {
namespace {

/// Whether the environment asks for ROS_LOCALHOST_ONLY (its value exactly "1", as ROS 2 reads it).
bool ros_localhost_only_from_env() noexcept {
  const char* v = std::getenv("ROS_LOCALHOST_ONLY");
  return v != nullptr && std::string_view(v) == "1";
}

// The Cyclone configuration ROS_LOCALHOST_ONLY=1 stands for, then the user's CYCLONEDDS_URI: the
// loopback interface only, taken as multicast-capable (Linux's lo often lacks the flag: then
// discovery goes by the unicast peer), and fixed participant indices so that unicast discovery
// reaches every process on the host.
std::string localhost_only_config() {
  std::string config =
      "<CycloneDDS><Domain Id=\"any\"><General><Interfaces><NetworkInterface address=\"127.0.0.1\" "
      "multicast=\"true\"/></Interfaces></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
      "<MaxAutoParticipantIndex>32</MaxAutoParticipantIndex><Peers><Peer Address=\"127.0.0.1\"/></Peers>"
      "</Discovery></Domain></CycloneDDS>";
  if (const char* uri = std::getenv("CYCLONEDDS_URI"); uri != nullptr && *uri != '\0') config.append(",").append(uri);
  return config;
}

}  // namespace

Expected<bool> RosParticipant::join(std::uint32_t domain_id) {
  leave();
  if (ros_localhost_only_from_env()) {
    const dds_entity_t d = dds_create_domain(domain_id, localhost_only_config().c_str());
    if (d < 0)
      return fail(std::string("ROS_LOCALHOST_ONLY=1: cannot configure DDS domain ") + std::to_string(domain_id) + ": " +
                      dds_strretcode(d),
                  ErrorKind::kUnreachable);
    domain_ = d;
  }
  const dds_entity_t p = dds_create_participant(domain_id, nullptr, nullptr);
  if (p < 0) {
    leave();
    return fail("cannot join DDS domain " + std::to_string(domain_id) + " (check CYCLONEDDS_URI): " + dds_strretcode(p),
                ErrorKind::kUnreachable);
  }
  participant_ = p;
  return true;
}

void RosParticipant::leave() noexcept {
  if (participant_ > 0) dds_delete(participant_);
  if (domain_ > 0) dds_delete(domain_);
  participant_ = domain_ = 0;
}

}  // namespace qservo::dds
