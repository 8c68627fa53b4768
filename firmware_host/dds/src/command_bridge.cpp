#include "qservo/dds/command_bridge.hpp"

#include <cstdio>
#include <utility>

namespace qservo::ros {
namespace {

constexpr const char* kFallbackReply = R"({"ok":false,"error":"reply could not be printed"})";

/// The first problem with an id, or empty.
std::string id_problem(std::string_view id) {
  if (id.size() > kMaxIdBytes) return "id: longer than " + std::to_string(kMaxIdBytes) + " bytes";
  for (std::size_t i = 0; i < id.size(); ++i) {
    const auto byte = static_cast<unsigned char>(id[i]);
    if (byte < 0x20) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02x", static_cast<unsigned>(byte));
      return std::string("id: has a control character (byte ") + hex + " at " + std::to_string(i + 1) + ")";
    }
  }
  if (!is_utf8(id)) return "id: not valid UTF-8";
  return {};
}

bool is_ours(std::string_view target, std::string_view own_ns, CommandTopic topic) noexcept {
  if (target.size() > kMaxTargetBytes) return false;
  if (target == "*") return true;
  if (target.empty()) return topic == CommandTopic::kOwn;
  return target == own_ns;
}

CommandDecision refuse(const std::string& message) {
  CommandDecision d;
  d.route = CommandRoute::kReply;
  d.reply = daemon::error_reply(message);
  return d;
}

}  // namespace

bool is_utf8(std::string_view text) noexcept {
  std::size_t i = 0;
  while (i < text.size()) {
    const auto b0 = static_cast<unsigned char>(text[i]);
    if (b0 < 0x80) {
      ++i;
      continue;
    }
    std::size_t extra = 0;
    std::uint32_t cp = 0;
    std::uint32_t min = 0;
    if ((b0 & 0xE0u) == 0xC0u) {
      extra = 1, cp = b0 & 0x1Fu, min = 0x80;
    } else if ((b0 & 0xF0u) == 0xE0u) {
      extra = 2, cp = b0 & 0x0Fu, min = 0x800;
    } else if ((b0 & 0xF8u) == 0xF0u) {
      extra = 3, cp = b0 & 0x07u, min = 0x10000;
    } else {
      return false;
    }
    if (text.size() - i <= extra) return false;
    for (std::size_t k = 1; k <= extra; ++k) {
      const auto b = static_cast<unsigned char>(text[i + k]);
      if ((b & 0xC0u) != 0x80u) return false;
      cp = (cp << 6) | (b & 0x3Fu);
    }
    if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return false;
    i += extra + 1;
  }
  return true;
}

CommandDecision route_command(const CommandEnvelope& command, std::string_view own_ns, CommandTopic topic) noexcept {
  try {
    if (!is_ours(command.target, own_ns, topic)) return {};
    if (const std::string problem = id_problem(command.id); !problem.empty()) return refuse(problem);
    daemon::ParsedRequest parsed = daemon::parse_request_line(command.request);
    if (!parsed.ok) return refuse(parsed.error);
    if (parsed.request.cmd == "subscribe")
      return refuse("subscribe: not over DDS; telemetry is on the ROS 2 topics /" + std::string(own_ns) +
                    "/joint_states and /" + std::string(own_ns) + "/orientation");
    CommandDecision d;
    d.route = CommandRoute::kExecute;
    d.request = std::move(parsed.request);
    return d;
  } catch (...) {  // allocation failure: still a reply, a fixed one
  }
  CommandDecision d;
  d.route = CommandRoute::kReply;
  try {
    d.reply = R"({"ok":false,"error":"request not understood: out of memory"})";
  } catch (...) {  // leave the reply empty: the bridge sends nothing better
  }
  return d;
}

std::string reply_text(const nlohmann::json& reply) noexcept {
  try {
    return reply.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  } catch (...) {
  }
  try {
    return kFallbackReply;
  } catch (...) {
    return {};
  }
}

}  // namespace qservo::ros
