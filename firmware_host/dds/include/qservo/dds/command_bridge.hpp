#pragma once
// A qservo_msgs/Command at the DDS boundary (docs/guide/ros2.md): whether it
// is for this daemon, and if so the control-socket request it carries or the error reply it gets.
// Pure (no DDS), never throws; the fuzz target dds_command drives it with arbitrary bytes.
//
//  - target "*" or exactly this daemon's namespace is ours; on our own topic (rt/NS/command) an
//    empty target is ours too. Any other target is another daemon's: ignored, no reply. So is a
//    target longer than kMaxTargetBytes (no namespace is that long).
//  - A Command of ours whose id is longer than kMaxIdBytes, has a control character (a byte
//    below 0x20) or is not UTF-8 gets an error reply (ROS 2 tools print the id).
//  - The request is one control-socket line: daemon::parse_request_line checks it (its
//    messages, its 64 KiB cap); a refusal becomes the error reply.
//  - `subscribe` is refused: over DDS, telemetry is the topics /NS/joint_states and
//    /NS/orientation, and a reply carries exactly one message.
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "control_request.hpp"

namespace qservo::ros {

/// Which topic a Command arrived on.
enum class CommandTopic : std::uint8_t {
  kAll,  ///< rt/qservo/command, read by every daemon in the domain
  kOwn,  ///< rt/NS/command, this daemon's own
};

/// What the daemon does with a Command.
enum class CommandRoute : std::uint8_t {
  kIgnore,   ///< not ours: no reply
  kReply,    ///< ours but refused: send `reply` on rt/NS/reply
  kExecute,  ///< ours: execute `request`, send its reply
};

/// The fields of a qservo_msgs/Command.
struct CommandEnvelope {
  std::string_view id, target, request;
};

struct CommandDecision {
  CommandRoute route = CommandRoute::kIgnore;
  std::string reply;        ///< kReply: the whole reply JSON text (one line, no newline): {"ok":false,"error":...}
  daemon::Request request;  ///< kExecute
};

inline constexpr std::size_t kMaxIdBytes = 256;
inline constexpr std::size_t kMaxTargetBytes = 256;

/// Routes one Command that arrived on `topic` at the daemon whose namespace is `own_ns`.
[[nodiscard]] CommandDecision route_command(const CommandEnvelope& command, std::string_view own_ns,
                                            CommandTopic topic) noexcept;

/// A reply as one line of JSON text: invalid UTF-8 in its strings is replaced (U+FFFD), never
/// thrown; should even that fail, a fixed error reply.
[[nodiscard]] std::string reply_text(const nlohmann::json& reply) noexcept;

/// Whether `text` is well-formed UTF-8 (no overlong forms, no surrogates, at most U+10FFFF).
[[nodiscard]] bool is_utf8(std::string_view text) noexcept;

}  // namespace qservo::ros
