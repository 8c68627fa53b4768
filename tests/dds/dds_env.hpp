#pragma once
// The DDS environment of every DDS test: traffic stays on loopback (no multicast, unicast
// peers at 127.0.0.1) and in a domain of the test process's own, so a test never reaches a
// daemon of another run on the machine, nor ROS 2 nodes on the network.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <string>

namespace qservo::test {

/// A domain id of this test process's own (100..219): DDS tests are serialised among
/// themselves (RESOURCE_LOCK qservo_wire), and runs of other checkouts get other pids.
inline std::uint32_t test_domain_id() {
  static const std::uint32_t id = 100u + static_cast<std::uint32_t>(getpid()) % 120u;
  return id;
}

/// Cyclone DDS configuration (CYCLONEDDS_URI text): the loopback interface only, multicast
/// off, discovery by unicast to 127.0.0.1 over the first 32 participant indices (Cyclone's
/// default index "none" would make unicast discovery impossible).
inline std::string cyclone_loopback_config() {
  return "<CycloneDDS><Domain Id=\"any\">"
         "<General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
         "<AllowMulticast>false</AllowMulticast></General>"
         "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
         "<MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>"
         "<Peers><Peer Address=\"127.0.0.1\"/></Peers></Discovery>"
         "<Tracing><Verbosity>warning</Verbosity><OutputFile>stderr</OutputFile></Tracing>"
         "</Domain></CycloneDDS>";
}

/// Puts this process (and the children it starts) in the test's DDS environment.
inline void enter_test_dds_environment() {
  setenv("CYCLONEDDS_URI", cyclone_loopback_config().c_str(), 1);
  setenv("ROS_DOMAIN_ID", std::to_string(test_domain_id()).c_str(), 1);
  unsetenv("ROS_LOCALHOST_ONLY");
}

}  // namespace qservo::test
