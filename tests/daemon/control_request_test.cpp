// The control socket's line parser (docs/reference/control-socket.md, control_request.hpp): what
// it accepts, what it refuses and with which message. The fuzz target control_request checks
// its invariants over arbitrary bytes; these are the decisions themselves.
#include "control_request.hpp"

#include <gtest/gtest.h>

#include <string>

namespace qservo::daemon {
namespace {

using nlohmann::json;

std::string refusal(const std::string& line) {
  const ParsedRequest p = parse_request_line(line);
  EXPECT_FALSE(p.ok) << line.substr(0, 200);
  return p.error;
}

TEST(ControlRequest, AcceptsEveryCommandOfTheInterface) {
  for (const char* line : {
           R"({"cmd":"status"})",
           R"({"cmd":"load","path":"config/programs/demo.yaml","retime":true})",
           R"({"cmd":"load","program":{"keyframes":[{"t":0,"euler_deg":{"seq":"ZYX","angles":[1,2,3]}}]}})",
           R"({"cmd":"start","at":1797552000.25})",
           R"({"cmd":"pause"})",
           R"({"cmd":"resume"})",
           R"({"cmd":"stop"})",
           R"({"cmd":"goto","quat":[1,0,0,0],"duration":2})",
           R"({"cmd":"jog","world_dps":[0,0,10],"timeout_ms":200})",
           R"({"cmd":"jog","joints_dps":[-5,0.5],"timeout_ms":5000})",
           R"({"cmd":"record","t":3,"hold":0.5})",
           R"({"cmd":"record","live":false,"tolerance_deg":0.02})",
           R"({"cmd":"save","path":"/tmp/p.yaml","name":"crane move"})",
           R"({"cmd":"reset"})",
           R"({"cmd":"subscribe","rate_hz":1000})",
       }) {
    const ParsedRequest p = parse_request_line(line);
    EXPECT_TRUE(p.ok) << line << ": " << p.error;
    EXPECT_EQ(p.request.body, json::parse(line));
  }
  EXPECT_TRUE(parse_request_line("{\"cmd\":\"stop\"}\r").ok);  // a CRLF client
}

TEST(ControlRequest, RefusesWhatIsNotOneJsonObjectSayingWhere) {
  const std::string comma = refusal(R"({"cmd":"status",})");
  EXPECT_EQ(comma.rfind("not valid JSON: parse error at line 1, column 17: syntax error while parsing object key", 0),
            0u)
      << comma;
  EXPECT_NE(refusal(R"({"cmd":"status"}{"cmd":"stop"})").find("not valid JSON"), std::string::npos);
  EXPECT_NE(refusal(R"({"cmd":"start","at":NaN})").find("not valid JSON"), std::string::npos);
  EXPECT_NE(refusal(R"({"cmd":"start","at":1e400})").find("number overflow parsing '1e400'"), std::string::npos);
  EXPECT_EQ(refusal(R"(["status"])"), "expected a JSON object");
  EXPECT_EQ(refusal(R"({"command":"status"})"), "cmd: missing, or not a string");
  EXPECT_EQ(refusal(R"({"cmd":"launch"})"), "cmd: unknown command 'launch'");
  EXPECT_EQ(refusal(std::string(kMaxLineBytes + 1, ' ')), "line longer than 64 KiB");
}

TEST(ControlRequest, RefusesAKeyGivenTwiceAtAnyDepth) {
  // The parsed value would keep the last silently: `stop` would read as `status`, or a goto
  // would go to the second of two orientations.
  EXPECT_EQ(refusal(R"({"cmd":"stop","cmd":"status"})"),
            "'cmd' appears twice in one object; a field may be given once");
  EXPECT_NE(refusal(R"({"cmd":"load","program":{"keyframes":[{"t":0,"t":1}]}})").find("'t' appears twice"),
            std::string::npos);
  // The same key in two different objects is fine.
  EXPECT_TRUE(parse_request_line(R"({"cmd":"load","program":{"keyframes":[{"t":0},{"t":1}]}})").ok);
}

TEST(ControlRequest, RefusesNestingDeeperThanTheCap) {
  auto nested = [](std::size_t levels) {  // the request object, then levels - 1 arrays inside
    return R"({"cmd":"status","x":)" + std::string(levels - 1, '[') + std::string(levels - 1, ']') + "}";
  };
  EXPECT_TRUE(parse_request_line(nested(kMaxNesting)).ok);
  EXPECT_EQ(refusal(nested(kMaxNesting + 1)), "nested deeper than 32 levels");
  // A line at the size cap nested all the way (32 Ki levels) is refused as quickly.
  EXPECT_EQ(refusal(std::string(kMaxLineBytes / 2, '[') + std::string(kMaxLineBytes / 2, ']')),
            "nested deeper than 32 levels");
}

TEST(ControlRequest, ChecksTheFieldsItKnows) {
  EXPECT_EQ(refusal(R"({"cmd":"start","at":"now"})"), "at: expected a number");
  EXPECT_NE(refusal(R"({"cmd":"start","at":-1})").find("at: "), std::string::npos);
  EXPECT_NE(refusal(R"({"cmd":"subscribe","rate_hz":0})").find("out of range"), std::string::npos);
  EXPECT_NE(refusal(R"({"cmd":"subscribe","rate_hz":1000.001})").find("out of range"), std::string::npos);
  EXPECT_NE(refusal(R"({"cmd":"goto","quat":[1,0,0,0],"duration":-1})").find("duration: "), std::string::npos);
  EXPECT_EQ(refusal(R"({"cmd":"load"})"), "load: give exactly one of path or program");
  EXPECT_EQ(refusal(R"({"cmd":"load","path":"a","program":{}})"), "load: give exactly one of path or program");
  EXPECT_EQ(refusal(R"({"cmd":"load","path":1})"), "path: expected a string");
  EXPECT_EQ(refusal(R"({"cmd":"load","program":[]})"), "program: expected the program file's mapping as an object");
  EXPECT_EQ(refusal(R"({"cmd":"load","path":"a","retime":"yes"})"), "retime: expected true or false");
  // Teach-in.
  EXPECT_EQ(refusal(R"({"cmd":"jog"})"), "jog: give exactly one of world_dps or joints_dps");
  EXPECT_EQ(refusal(R"({"cmd":"jog","world_dps":[1,0,0],"joints_dps":[1,0,0]})"),
            "jog: give exactly one of world_dps or joints_dps");
  EXPECT_EQ(refusal(R"({"cmd":"jog","world_dps":[1,0]})"), "world_dps: expected [x, y, z]");
  EXPECT_EQ(refusal(R"({"cmd":"jog","joints_dps":[1,0,0,0]})"), "joints_dps: expected a list of 1 to 3 numbers");
  EXPECT_EQ(refusal(R"({"cmd":"jog","joints_dps":[]})"), "joints_dps: expected a list of 1 to 3 numbers");
  EXPECT_EQ(refusal(R"({"cmd":"jog","joints_dps":[1,"fast",0]})"), "joints_dps: expected numbers within ±10000");
  EXPECT_EQ(refusal(R"({"cmd":"jog","world_dps":[0,0,1e6]})"), "world_dps: expected numbers within ±10000");
  EXPECT_NE(refusal(R"({"cmd":"jog","world_dps":[0,0,1],"timeout_ms":10})").find("timeout_ms: "), std::string::npos);
  EXPECT_NE(refusal(R"({"cmd":"record","t":-1})").find("t: "), std::string::npos);
  EXPECT_NE(refusal(R"({"cmd":"record","hold":"long"})").find("hold: expected a number"), std::string::npos);
  EXPECT_EQ(refusal(R"({"cmd":"record","live":1})"), "live: expected true or false");
  EXPECT_NE(refusal(R"({"cmd":"record","live":false,"tolerance_deg":0})").find("tolerance_deg: "), std::string::npos);
  EXPECT_EQ(refusal(R"({"cmd":"save"})"), "save: path: expected the program file's path");
  EXPECT_EQ(refusal(R"({"cmd":"save","path":""})"), "save: path: expected the program file's path");
  EXPECT_EQ(refusal(R"({"cmd":"save","path":"a.yaml","name":3})"), "name: expected a string");
}

TEST(ControlRequest, ARefusalIsOneLineOfJsonEvenWhenItQuotesBrokenText) {
  // The unknown command is quoted cut to 64 bytes, which splits a two-byte character.
  std::string name;
  for (int i = 0; i < 40; ++i) name += "\xc3\xa9";
  const std::string error = refusal(R"({"cmd":")" + name + R"("})");
  const std::string reply = error_reply(error);
  EXPECT_EQ(reply.find('\n'), std::string::npos);
  const json j = json::parse(reply);
  EXPECT_EQ(j["ok"], false);
  EXPECT_NE(j["error"].get<std::string>().find("cmd: unknown command"), std::string::npos);
}

}  // namespace
}  // namespace qservo::daemon
