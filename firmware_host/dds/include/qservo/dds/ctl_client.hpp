#pragma once
// `qservo ctl --dds`: one control-socket request to every qservod in the DDS domain (or to one
// namespace), each reply collected from its /NS/reply (docs/guide/ros2.md).
//
// How it goes:
//  1. A Command writer on rt/qservo/command. Each daemon's reader there carries USER_DATA
//     "qservo_ns=NS;", so the matched readers name the daemons and their namespaces.
//  2. Discovery ends when `expect` daemons (of the target) are matched, or when at least one is
//     and the matched set has not changed for kSteadyS, or when the discovery window passes
//     (the timeout; without `expect` at most kDiscoveryS, so that an empty domain is reported
//     in seconds, not after a long reply timeout).
//  3. A reader on each rt/NS/reply, matched with its daemon's reply writer (this side's view).
//  4. One Command (a fresh id, target "*" or NS), resent under that id every 250 ms until every
//     daemon has answered or the timeout (counted from the start) passes. Discovery is not
//     symmetric and the topics are VOLATILE: a daemon that has not yet processed our writer's
//     or our readers' discovery loses that copy or its reply, without any sign on this side. A
//     daemon runs an id once and answers a repeat from memory (dds_bridge.hpp), so resending
//     is safe for every request.
// Cyclone DDS reads CYCLONEDDS_URI itself; the domain is ROS_DOMAIN_ID's (0 when unset).
// Cyclone's types stay in the source: this header is plain C++.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "qservo/base/expected.hpp"

namespace qservo::dds {

/// The matched set must stay unchanged this long before discovery ends (without `expect`).
inline constexpr double kSteadyS = 0.3;
/// The longest discovery lasts without `expect`.
inline constexpr double kDiscoveryS = 5.0;

struct CtlRequest {
  std::string request;      ///< one control-socket request: a JSON object's text
  std::string target;       ///< one daemon's namespace; empty: every daemon
  std::size_t expect = 0;   ///< end discovery once this many daemons are found (0: when steady)
  double timeout_s = 10.0;  ///< the whole exchange, discovery included
};

struct DaemonAnswer {
  std::string ns;                    ///< the daemon's namespace (from its USER_DATA)
  std::optional<std::string> reply;  ///< its JSON reply; nothing when none came in time
};

struct CtlOutcome {
  std::uint32_t domain_id = 0;
  double discovery_s = 0;             ///< how long discovery looked
  std::vector<DaemonAnswer> answers;  ///< one per daemon found, sorted by namespace; empty: none
};

/// Sends `request` as above. Fails (kInvalid) for a bad ROS_DOMAIN_ID or target, and
/// (kUnreachable) when DDS cannot be joined; finding no daemon is an empty outcome.
[[nodiscard]] Expected<CtlOutcome> send_to_daemons(const CtlRequest& request);

}  // namespace qservo::dds
