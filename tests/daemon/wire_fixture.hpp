#pragma once
// The gimbal of config/devices/gimbal3.yaml reached over a real wire: the device file text
// for a qservod that drives a qservo-sim (SimPeer) over Modbus TCP on loopback or Modbus RTU on
// its pseudo-terminal.
#include <string>

#include "daemon/daemon_fixture.hpp"
#include "support/sim_peer.hpp"

namespace qservo::test {

inline const std::string kGimbalFile = std::string(QSERVO_CONFIG_DIR) + "/devices/gimbal3.yaml";

inline std::string gimbal_over_tcp(const SimPeer& sim) {
  return with_transport("devices/gimbal3.yaml",
                        "{kind: modbus_tcp, host: 127.0.0.1, port: " + std::to_string(sim.port()) + "}");
}

// Three axes at 115200 baud leave about 97 Hz (LinkTiming tests); 50 Hz keeps a wide margin
// over the kernel's pty latency on a loaded machine.
inline std::string gimbal_over_pty(const SimPeer& sim) {
  return with_rate(
      with_transport("devices/gimbal3.yaml", "{kind: modbus_rtu, device: " + sim.link() + ", baud: 115200}"), 50);
}

/// Sends a request; when it is refused because a stall of the loaded machine cost three replies
/// in a row (a "no reply" fault at 250 Hz), resets as the operator would and sends it again, a
/// few times at most. Returns the last reply.
inline nlohmann::json ask_resetting_stalls(Daemon& d, const nlohmann::json& request) {
  nlohmann::json r = d.ask(request);
  for (int tries = 0; tries < 3 && !r.value("ok", false); ++tries) {
    const nlohmann::json s = d.ask({{"cmd", "status"}});
    if (!s.contains("fault") || s["fault"] != "no reply") break;
    (void)d.ask({{"cmd", "reset"}});
    (void)d.wait_state("idle", 2);
    r = d.ask(request);
  }
  return r;
}

}  // namespace qservo::test
