// Fuzz target: a qservo_msgs/Command as a peer on the DDS domain sends it (command_bridge). The
// input splits at its first two 0 bytes into id, target and request (missing parts are empty);
// it is routed at a daemon "cam" as arriving on both topics. Routing must never throw or crash;
// a refusal must be one line of JSON {"ok": false, "error": non-empty}; an accepted request a
// known, non-empty cmd other than subscribe; another daemon's Command no reply at all.
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "fuzz_check.hpp"
#include "qservo/dds/command_bridge.hpp"

namespace {

using nlohmann::json;
using qservo::ros::CommandRoute;

std::string_view take_until_nul(std::string_view& rest) {
  const std::size_t at = rest.find('\0');
  const std::string_view part = rest.substr(0, at);
  rest = at == std::string_view::npos ? std::string_view() : rest.substr(at + 1);
  return part;
}

void check(const qservo::ros::CommandEnvelope& command, qservo::ros::CommandTopic topic) {
  const qservo::ros::CommandDecision d = qservo::ros::route_command(command, "cam", topic);
  switch (d.route) {
    case CommandRoute::kIgnore: QSERVO_FUZZ_CHECK(d.reply.empty()); break;
    case CommandRoute::kReply: {
      QSERVO_FUZZ_CHECK(d.reply.find('\n') == std::string::npos);
      const json j = json::parse(d.reply, nullptr, /*allow_exceptions=*/false);
      QSERVO_FUZZ_CHECK(j.is_object() && j.contains("ok") && j["ok"] == false);
      QSERVO_FUZZ_CHECK(j.contains("error") && j["error"].is_string() && !j["error"].get<std::string>().empty());
      break;
    }
    case CommandRoute::kExecute: {
      QSERVO_FUZZ_CHECK(d.reply.empty());
      QSERVO_FUZZ_CHECK(!d.request.cmd.empty() && d.request.cmd != "subscribe");
      QSERVO_FUZZ_CHECK(d.request.body.is_object() && d.request.body.value("cmd", std::string()) == d.request.cmd);
      QSERVO_FUZZ_CHECK(command.id.size() <= qservo::ros::kMaxIdBytes && qservo::ros::is_utf8(command.id));
      // The daemon's reply quotes parts of the request: printing must not throw, and must be JSON.
      json reply;
      reply["ok"] = false;
      reply["error"] = std::string(command.request.substr(0, 200));
      const json back = json::parse(qservo::ros::reply_text(reply), nullptr, /*allow_exceptions=*/false);
      QSERVO_FUZZ_CHECK(back.is_object() && back["ok"] == false);
      break;
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view rest(reinterpret_cast<const char*>(data), size);
  qservo::ros::CommandEnvelope command;
  command.id = take_until_nul(rest);
  command.target = take_until_nul(rest);
  command.request = rest;
  check(command, qservo::ros::CommandTopic::kAll);
  check(command, qservo::ros::CommandTopic::kOwn);
  return 0;
}
