// The Command envelope at the DDS boundary (command_bridge.hpp): which Commands are this
// daemon's, which get an error reply and with which message, and that nothing a peer sends can
// make it throw. The fuzz target dds_command checks the same invariants over arbitrary bytes.
#include "qservo/dds/command_bridge.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

namespace qservo::ros {
namespace {

using nlohmann::json;

constexpr std::string_view kStatus = R"({"cmd":"status"})";

CommandDecision route(std::string_view id, std::string_view target, std::string_view request,
                      CommandTopic topic = CommandTopic::kAll) {
  return route_command(CommandEnvelope{id, target, request}, "cam", topic);
}

/// The error of a refused Command (its reply parsed back).
std::string refusal(const CommandDecision& d) {
  EXPECT_EQ(d.route, CommandRoute::kReply);
  EXPECT_EQ(d.reply.find('\n'), std::string::npos);
  const json j = json::parse(d.reply, nullptr, /*allow_exceptions=*/false);
  EXPECT_TRUE(j.is_object()) << d.reply;
  if (!j.is_object()) return {};
  EXPECT_EQ(j.value("ok", true), false) << d.reply;
  return j.value("error", std::string());
}

TEST(CommandBridge, ExecutesACommandForThisDaemonOrEveryDaemon) {
  for (const std::string_view target : {"cam", "*"}) {
    for (const CommandTopic topic : {CommandTopic::kAll, CommandTopic::kOwn}) {
      const CommandDecision d = route("h-1-1", target, kStatus, topic);
      ASSERT_EQ(d.route, CommandRoute::kExecute) << target;
      EXPECT_EQ(d.request.cmd, "status");
      EXPECT_TRUE(d.reply.empty());
    }
  }
  const CommandDecision start = route("h-1-2", "*", R"({"cmd":"start","at":1797552000.25})");
  ASSERT_EQ(start.route, CommandRoute::kExecute);
  EXPECT_EQ(start.request.cmd, "start");
  EXPECT_DOUBLE_EQ(start.request.body["at"].get<double>(), 1797552000.25);
}

TEST(CommandBridge, AnEmptyTargetIsOursOnlyOnOurOwnTopic) {
  EXPECT_EQ(route("1", "", kStatus, CommandTopic::kOwn).route, CommandRoute::kExecute);
  EXPECT_EQ(route("1", "", kStatus, CommandTopic::kAll).route, CommandRoute::kIgnore);
}

TEST(CommandBridge, IgnoresAnotherDaemonsCommandWithoutAReply) {
  for (const std::string_view target : {"cam_b", "ca", "CAM", "cam/", "/cam", "**", " cam"}) {
    for (const CommandTopic topic : {CommandTopic::kAll, CommandTopic::kOwn}) {
      const CommandDecision d = route("1", target, kStatus, topic);
      EXPECT_EQ(d.route, CommandRoute::kIgnore) << target;
      EXPECT_TRUE(d.reply.empty());
    }
  }
  // Not ours, so not even a malformed one gets a reply.
  EXPECT_EQ(route(std::string(300, 'x'), "other", "not json").route, CommandRoute::kIgnore);
  // No namespace is longer than the cap: ignored even when it starts like ours.
  EXPECT_EQ(route("1", "cam" + std::string(kMaxTargetBytes, 'x'), kStatus).route, CommandRoute::kIgnore);
}

TEST(CommandBridge, RefusesAnIdPastItsCapOrWithControlCharactersOrNotUtf8) {
  EXPECT_EQ(route(std::string(kMaxIdBytes, 'a'), "cam", kStatus).route, CommandRoute::kExecute);
  EXPECT_EQ(route("", "cam", kStatus).route, CommandRoute::kExecute);  // ctl always sends one; no need
  EXPECT_EQ(refusal(route(std::string(kMaxIdBytes + 1, 'a'), "cam", kStatus)), "id: longer than 256 bytes");
  EXPECT_EQ(refusal(route("ab\ncd", "cam", kStatus)), "id: has a control character (byte 0x0a at 3)");
  EXPECT_EQ(refusal(route(std::string_view("a\0b", 3), "cam", kStatus)),
            "id: has a control character (byte 0x00 at 2)");
  EXPECT_EQ(refusal(route("caf\xc3", "cam", kStatus)), "id: not valid UTF-8");
  EXPECT_EQ(route("caf\xc3\xa9-\xe2\x82\xac", "cam", kStatus).route, CommandRoute::kExecute);
}

TEST(CommandBridge, RefusesWhatTheControlSocketRefusesWithItsMessage) {
  EXPECT_EQ(refusal(route("1", "cam", "")).empty(), false);
  EXPECT_EQ(refusal(route("1", "cam", R"({"cmd":"status")")).empty(), false);
  EXPECT_EQ(refusal(route("1", "cam", "[1,2]")), "expected a JSON object");
  EXPECT_EQ(refusal(route("1", "cam", R"({"cmd":"fly"})")), "cmd: unknown command 'fly'");
  EXPECT_EQ(refusal(route("1", "cam", R"({"cmd":7})")), "cmd: missing, or not a string");
  const std::string long_request = R"({"cmd":"status","pad":")" + std::string(70 * 1024, 'x') + "\"}";
  EXPECT_EQ(refusal(route("1", "cam", long_request)), "line longer than 64 KiB");
  EXPECT_EQ(refusal(route("1", "*", R"({"cmd":"goto","duration":-1,"quat":[1,0,0,0]})")).find("duration"), 0u);
}

TEST(CommandBridge, RefusesSubscribeNamingTheTelemetryTopics) {
  const std::string error = refusal(route("1", "cam", R"({"cmd":"subscribe","rate_hz":10})"));
  EXPECT_NE(error.find("/cam/joint_states"), std::string::npos) << error;
  EXPECT_NE(error.find("/cam/orientation"), std::string::npos) << error;
}

TEST(CommandBridge, InvalidUtf8NeverThrowsAndEveryReplyIsJson) {
  // In the request: inside a string of an unknown command (quoted back in the error), and as a
  // bare byte (a JSON error).
  for (const std::string_view request : {std::string_view("{\"cmd\":\"st\xff\xfe\"}"), std::string_view("\xff"),
                                         std::string_view("{\"cmd\":\"status\",\"x\":\"\xc3\"}")}) {
    const CommandDecision d = route("1", "cam", request);
    if (d.route == CommandRoute::kReply) {
      EXPECT_FALSE(refusal(d).empty());
    } else {
      EXPECT_EQ(d.route, CommandRoute::kExecute);
      EXPECT_NO_THROW((void)reply_text(d.request.body));
    }
  }
  // A reply whose strings are not UTF-8 (a daemon's error quoting a peer's bytes) prints, as JSON.
  json reply;
  reply["ok"] = false;
  reply["error"] = std::string("bad \xff\xc3 bytes");
  const std::string text = reply_text(reply);
  const json back = json::parse(text, nullptr, /*allow_exceptions=*/false);
  ASSERT_TRUE(back.is_object()) << text;
  EXPECT_EQ(back["ok"], false);
  EXPECT_EQ(text.find('\n'), std::string::npos);
  EXPECT_EQ(reply_text(json{{"ok", true}}), R"({"ok":true})");
}

TEST(CommandBridge, Utf8Check) {
  EXPECT_TRUE(is_utf8(""));
  EXPECT_TRUE(is_utf8("plain ascii"));
  EXPECT_TRUE(is_utf8("\xf0\x9f\x99\x82"));   // U+1F642
  EXPECT_FALSE(is_utf8("\xc0\xaf"));          // overlong '/'
  EXPECT_FALSE(is_utf8("\xed\xa0\x80"));      // a surrogate
  EXPECT_FALSE(is_utf8("\xf4\x90\x80\x80"));  // past U+10FFFF
  EXPECT_FALSE(is_utf8("\xe2\x82"));          // cut short
  EXPECT_FALSE(is_utf8("\x80"));              // a lone continuation byte
}

}  // namespace
}  // namespace qservo::ros
