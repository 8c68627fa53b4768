#include "control_request.hpp"

#include <array>
#include <cmath>
#include <set>
#include <vector>

#include "qservo/interpolation/program.hpp"
#include "qservo/joints/joint_space.hpp"

namespace qservo::daemon {
namespace {

constexpr std::array<std::string_view, 12> kCommands = {"status", "load", "start",  "pause", "resume", "stop",
                                                        "goto",   "jog",  "record", "save",  "reset",  "subscribe"};

// The first pass over a line, before any value is built: refuses nesting deeper than
// kMaxNesting and a key given twice in one object (the DOM would silently keep the last), and
// keeps the parser's own reason for a line that is not JSON. Returning false stops the parse.
class LineChecks final : public nlohmann::json_sax<nlohmann::json> {
 public:
  std::string error;  ///< empty when the line passed

  bool null() override { return true; }
  bool boolean(bool) override { return true; }
  bool number_integer(number_integer_t) override { return true; }
  bool number_unsigned(number_unsigned_t) override { return true; }
  bool number_float(number_float_t, const string_t&) override { return true; }
  bool string(string_t&) override { return true; }
  bool binary(binary_t&) override { return true; }
  bool start_object(std::size_t) override {
    open_.emplace_back();
    return deep_enough();
  }
  bool key(string_t& k) override {
    if (open_.back().keys.insert(k).second) return true;
    error = "'" + k.substr(0, 64) + "' appears twice in one object; a field may be given once";
    return false;
  }
  bool end_object() override {
    open_.pop_back();
    return true;
  }
  bool start_array(std::size_t) override {
    open_.emplace_back();
    return deep_enough();
  }
  bool end_array() override {
    open_.pop_back();
    return true;
  }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception& e) override {
    // e.what() is "[json.exception.parse_error.101] parse error at line 1, column 5: ...":
    // the part after the library's tag is for people.
    std::string why = e.what();
    const std::size_t tag_end = why.find("] ");
    if (tag_end != std::string::npos) why.erase(0, tag_end + 2);
    error = "not valid JSON: " + why;
    return false;
  }

 private:
  struct Open {
    std::set<std::string> keys;  ///< of an object; an array's stay empty
  };
  std::vector<Open> open_;

  bool deep_enough() {
    if (open_.size() <= kMaxNesting) return true;
    error = "nested deeper than " + std::to_string(kMaxNesting) + " levels";
    return false;
  }
};

bool known(const std::string& cmd) {
  for (std::string_view c : kCommands)
    if (c == cmd) return true;
  return false;
}

// Empty when the field is absent or fine.
std::string check_number(const nlohmann::json& j, const char* key, double lo, double hi, bool lo_open) {
  if (!j.contains(key)) return {};
  const auto& v = j[key];
  if (!v.is_number()) return std::string(key) + ": expected a number";
  const double x = v.get<double>();
  if (!std::isfinite(x) || x > hi || x < lo || (lo_open && x == lo))
    return std::string(key) + ": " + std::to_string(x) + " is out of range";
  return {};
}

// Empty when the field is absent or a list of 1 to `most` finite numbers of magnitude <= limit.
std::string check_numbers(const nlohmann::json& j, const char* key, std::size_t most, double limit) {
  if (!j.contains(key)) return {};
  const auto& v = j[key];
  if (!v.is_array() || v.empty() || v.size() > most)
    return std::string(key) + ": expected a list of 1 to " + std::to_string(most) + " numbers";
  for (const auto& x : v)
    if (!x.is_number() || !std::isfinite(x.get<double>()) || std::abs(x.get<double>()) > limit)
      return std::string(key) + ": expected numbers within ±" + std::to_string(static_cast<int>(limit));
  return {};
}

std::string check_boolean(const nlohmann::json& j, const char* key) {
  if (j.contains(key) && !j[key].is_boolean()) return std::string(key) + ": expected true or false";
  return {};
}

std::string first_error(std::initializer_list<std::string> errors) {
  for (const std::string& e : errors)
    if (!e.empty()) return e;
  return {};
}

std::string check_fields(const Request& r) {
  const nlohmann::json& j = r.body;
  if (r.cmd == "jog") {
    const bool world = j.contains("world_dps"), joints = j.contains("joints_dps");
    if (world == joints) return "jog: give exactly one of world_dps or joints_dps";
    return first_error({check_numbers(j, "world_dps", 3, kMaxJogRate_dps),
                        check_numbers(j, "joints_dps", kMaxJoints, kMaxJogRate_dps),
                        world && j["world_dps"].size() != 3 ? "world_dps: expected [x, y, z]" : "",
                        check_number(j, "timeout_ms", 20.0, 5000.0, false)});
  }
  if (r.cmd == "record")
    return first_error({check_number(j, "t", 0.0, kMaxProgramDuration, false),
                        check_number(j, "hold", 0.0, kMaxProgramDuration, false), check_boolean(j, "live"),
                        check_number(j, "tolerance_deg", 0.0, 10.0, true)});
  if (r.cmd == "save") {
    if (!j.contains("path") || !j["path"].is_string() || j["path"].get<std::string>().empty())
      return "save: path: expected the program file's path";
    if (j.contains("name") && !j["name"].is_string()) return "name: expected a string";
    return {};
  }
  if (r.cmd == "start") return check_number(j, "at", 0.0, 1e11, false);
  if (r.cmd == "subscribe") return check_number(j, "rate_hz", 0.0, 1000.0, true);
  if (r.cmd == "goto") return check_number(j, "duration", 0.0, 1e6, false);
  if (r.cmd == "load") {
    const bool path = j.contains("path"), program = j.contains("program");
    if (path == program) return "load: give exactly one of path or program";
    if (path && !j["path"].is_string()) return "path: expected a string";
    if (program && !j["program"].is_object()) return "program: expected the program file's mapping as an object";
    if (j.contains("retime") && !j["retime"].is_boolean()) return "retime: expected true or false";
  }
  return {};
}

}  // namespace

ParsedRequest parse_request_line(std::string_view line) noexcept {
  ParsedRequest out;
  try {
    if (line.size() > kMaxLineBytes) {
      out.error = "line longer than 64 KiB";
      return out;
    }
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    LineChecks checks;
    if (!nlohmann::json::sax_parse(line, &checks)) {
      out.error = checks.error.empty() ? "not valid JSON" : checks.error;
      return out;
    }
    nlohmann::json j = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded()) {  // the first pass read the same line, so this is not expected
      out.error = "not valid JSON";
      return out;
    }
    if (!j.is_object()) {
      out.error = "expected a JSON object";
      return out;
    }
    if (!j.contains("cmd") || !j["cmd"].is_string()) {
      out.error = "cmd: missing, or not a string";
      return out;
    }
    Request r;
    r.cmd = j["cmd"].get<std::string>();
    if (!known(r.cmd)) {
      out.error = "cmd: unknown command '" + r.cmd.substr(0, 64) + "'";
      return out;
    }
    r.body = std::move(j);
    const std::string field_error = check_fields(r);
    if (!field_error.empty()) {
      out.error = field_error;
      return out;
    }
    out.ok = true;
    out.request = std::move(r);
  } catch (const std::exception& e) {  // allocation failure, or a library surprise: still a reply
    out = ParsedRequest{};
    out.error = std::string("request not understood: ") + e.what();
  }
  return out;
}

std::string error_reply(const std::string& message) {
  nlohmann::json j;
  j["ok"] = false;
  j["error"] = message;
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace qservo::daemon
