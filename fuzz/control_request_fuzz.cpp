// Fuzz target: the daemon's control-socket line parser (parse_request_line), the first code that
// sees what a client sends. It must never throw or crash, refuse what docs/reference/control-socket.md refuses,
// promise the fields its header promises for what it accepts, and every refusal must become a
// reply that is one line of JSON with "ok": false, even when the line was not UTF-8.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "control_request.hpp"
#include "fuzz_check.hpp"

namespace {

using nlohmann::json;

bool in_range(const json& body, const char* key, double lo, double hi, bool lo_open) {
  if (!body.contains(key)) return true;
  const json& v = body[key];
  if (!v.is_number()) return false;
  const double x = v.get<double>();
  return std::isfinite(x) && x >= lo && x <= hi && !(lo_open && x == lo);
}

void check_accepted(std::string_view line, const qservo::daemon::Request& r) {
  QSERVO_FUZZ_CHECK(line.size() <= qservo::daemon::kMaxLineBytes);
  const json& b = r.body;
  QSERVO_FUZZ_CHECK(b.is_object());
  QSERVO_FUZZ_CHECK(b.contains("cmd") && b["cmd"].is_string() && b["cmd"].get<std::string>() == r.cmd);
  if (r.cmd == "start") QSERVO_FUZZ_CHECK(in_range(b, "at", 0.0, 1e11, false));
  if (r.cmd == "subscribe") QSERVO_FUZZ_CHECK(in_range(b, "rate_hz", 0.0, 1000.0, true));
  if (r.cmd == "goto") QSERVO_FUZZ_CHECK(in_range(b, "duration", 0.0, 1e6, false));
  if (r.cmd == "load") {
    QSERVO_FUZZ_CHECK(b.contains("path") != b.contains("program"));
    QSERVO_FUZZ_CHECK(!b.contains("path") || b["path"].is_string());
    QSERVO_FUZZ_CHECK(!b.contains("program") || b["program"].is_object());
    QSERVO_FUZZ_CHECK(!b.contains("retime") || b["retime"].is_boolean());
  }
  // The daemon prints what it accepted (a program is handed to the loader as JSON text): that
  // must not throw, and must read back as the same value.
  const std::string text = b.dump();
  const json back = json::parse(text, nullptr, /*allow_exceptions=*/false);
  QSERVO_FUZZ_CHECK(!back.is_discarded() && back == b);
}

void check_refused(const std::string& error) {
  QSERVO_FUZZ_CHECK(!error.empty());
  const std::string reply = qservo::daemon::error_reply(error);
  QSERVO_FUZZ_CHECK(reply.find('\n') == std::string::npos);  // one line on the socket
  const json j = json::parse(reply, nullptr, /*allow_exceptions=*/false);
  QSERVO_FUZZ_CHECK(j.is_object() && j.contains("ok") && j["ok"] == false);
  QSERVO_FUZZ_CHECK(j.contains("error") && j["error"].is_string() && !j["error"].get<std::string>().empty());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  const qservo::daemon::ParsedRequest parsed = qservo::daemon::parse_request_line(line);
  if (parsed.ok) {
    QSERVO_FUZZ_CHECK(parsed.error.empty());
    check_accepted(line, parsed.request);
  } else {
    check_refused(parsed.error);
  }
  return 0;
}
