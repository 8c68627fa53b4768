#pragma once
// The control socket's request line (docs/reference/control-socket.md): one JSON object per
// line, with "cmd". parse_request_line is a pure function of the line, never throws, and is
// the fuzz target for the socket's input.
//
//  - A line longer than kMaxLineBytes, not a JSON object (the parser's reason and position are
//    in the message), nested deeper than kMaxNesting, with a key given twice in one object,
//    without a string "cmd", naming an unknown command, or with a known field of the wrong type
//    is refused with a message.
//  - Fields checked here: start.at (number, CLOCK_REALTIME seconds), subscribe.rate_hz
//    (number in (0, 1000]), goto.duration (number >= 0), load.path (string) or load.program
//    (object), load.retime (bool), jog (exactly one of world_dps [x, y, z] or joints_dps
//    [1..kMaxJoints], finite within ±kMaxJogRate_dps; timeout_ms in [20, 5000]), record.t,
//    record.hold (>= 0), record.live (bool), record.tolerance_deg (0, 10], save.path (a
//    non-empty string), save.name (string). Everything else about a request is checked where it is
//    used (a program by the program loader, an orientation by the keyframe rules).
#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace qservo::daemon {

inline constexpr std::size_t kMaxLineBytes = 64 * 1024;
/// Deepest nesting of objects and arrays in a request: a program's mapping needs 5; the cap
/// keeps every later recursive walk of the value (printing it, copying it) shallow.
inline constexpr std::size_t kMaxNesting = 32;
/// Largest jog rate a request may give [deg/s]: far above any device (the loop scales a jog
/// to the device's own limits); larger is a mistake in the request.
inline constexpr double kMaxJogRate_dps = 10000.0;

struct Request {
  std::string cmd;
  nlohmann::json body;  ///< the whole object, "cmd" included
};

struct ParsedRequest {
  bool ok = false;
  Request request;    ///< when ok
  std::string error;  ///< when not: what was wrong
};

/// Parses one line (without its newline).
[[nodiscard]] ParsedRequest parse_request_line(std::string_view line) noexcept;

/// The reply to a refused line: {"ok": false, "error": ...} as one line (no newline).
[[nodiscard]] std::string error_reply(const std::string& message);

}  // namespace qservo::daemon
