#include "qservo/config/program_writer.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

#include "qservo/base/units.hpp"
#include "qservo/interpolation/program_rounding.hpp"
#include "qservo/rotation/conversions.hpp"

namespace qservo::host {
namespace {

std::string printf_text(const char* format, double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, value);
  return buf;
}

// A time or hold with the rounding's places, or in full (17 significant digits) when unrounded.
std::string seconds_text(double s, int decimals) {
  if (decimals == 2) return printf_text("%.2f", s);
  if (decimals == 3) return printf_text("%.3f", s);
  return printf_text("%.17g", s);
}

// A quaternion component with ten decimals, trailing zeros dropped ("1", "0.7071067812").
std::string component_text(double v) {
  std::string s = printf_text("%.10f", v);
  while (s.back() == '0') s.pop_back();
  if (s.back() == '.') s.pop_back();
  if (s == "-0") s = "0";
  return s;
}

// Degrees with two decimals, without a "-0.00".
std::string degrees_text(double rad) {
  std::string s = printf_text("%.2f", rad * kDegPerRad);
  if (s == "-0.00") s = "0.00";
  return s;
}

// One line of a comment: line breaks become spaces, so the text cannot end the comment.
std::string comment_text(std::string s) {
  std::replace_if(
      s.begin(), s.end(), [](char c) { return c == '\n' || c == '\r'; }, ' ');
  return s;
}

// The name as a YAML scalar: plain when it cannot be mistaken for anything else, else quoted.
std::string yaml_string(const std::string& s) {
  static const char* const kReserved[] = {"true", "false", "yes", "no", "on", "off", "null", "y", "n", "~"};
  bool plain = !s.empty() && (std::isalpha(static_cast<unsigned char>(s[0])) != 0 || s[0] == '_');
  for (char c : s)
    if (std::isalnum(static_cast<unsigned char>(c)) == 0 && c != '_' && c != '-' && c != '.') plain = false;
  std::string lower = s;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const char* r : kReserved)
    if (lower == r) plain = false;
  if (plain) return s;
  std::string out = "\"";
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20 || u == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", u);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string tolerance_text(double deg) { return printf_text(deg >= 0.001 ? "%.3f" : "%.3g", deg); }

Error write_error(const std::string& path, int err) {
  return fail("cannot write " + path + ": " + std::strerror(err), ErrorKind::kFailed);
}

}  // namespace

std::string format_program(const Program& program, const ProgramHeader& header, int coarsest_decimals) {
  Program p = program;
  int decimals = -1;
  if (auto rounded = round_key_times(program, coarsest_decimals)) {
    p = std::move(rounded->program);
    decimals = rounded->decimals;
  }
  std::string out;
  out += "# program: " + comment_text(p.name.empty() ? "(unnamed)" : p.name) + "\n";
  if (!header.device.empty()) out += "# device: " + comment_text(header.device) + "\n";
  if (!header.created.empty()) out += "# created: " + comment_text(header.created) + "\n";
  if (!header.how.empty()) out += "# " + comment_text(header.how) + "\n";
  if (header.tolerance_deg) out += "# pointing tolerance achieved: " + tolerance_text(*header.tolerance_deg) + " deg\n";
  if (!p.name.empty()) out += "name: " + yaml_string(p.name) + "\n";
  out += "method: " + std::string(to_string(p.method)) + "\n";
  if (p.retime) out += "retime: true\n";
  out += "keyframes:                # t and hold [s]; quat [w, x, y, z]\n";

  const auto zyx = parse_euler_sequence("ZYX");
  std::vector<std::string> entries;
  entries.reserve(p.keyframes.size());
  std::size_t width = 0;
  for (const Keyframe& k : p.keyframes) {
    std::string e = "  - {t: " + seconds_text(k.t_s, decimals) + ", quat: [" + component_text(k.q.w()) + ", " +
                    component_text(k.q.x()) + ", " + component_text(k.q.y()) + ", " + component_text(k.q.z()) + "]";
    if (k.hold_s > 0.0) e += ", hold: " + seconds_text(k.hold_s, decimals);
    e += "}";
    width = std::max(width, e.size());
    entries.push_back(std::move(e));
  }
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const Vec3 a = to_euler(p.keyframes[i].q.normalized(), *zyx);  // z, y, x: yaw, pitch, roll
    out += entries[i] + std::string(width - entries[i].size() + 2, ' ') + "# yaw " + degrees_text(a[0]) + ", pitch " +
           degrees_text(a[1]) + ", roll " + degrees_text(a[2]) + " deg (ZYX)\n";
  }
  return out;
}

Expected<std::string> write_program_file(const std::string& path, const Program& program, const ProgramHeader& header,
                                         int coarsest_decimals) {
  const auto valid = validate(program);
  if (!valid) return Error{"cannot write " + path + ": " + valid.error().what(), {}, ErrorKind::kInvalid};
  const std::string text = format_program(*valid, header, coarsest_decimals);

  const std::filesystem::path target(path);
  const std::filesystem::path dir = target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  std::string temp = (dir / ("." + target.filename().string() + ".XXXXXX")).string();
  const int fd = mkstemp(temp.data());
  if (fd < 0) return write_error(path, errno);
  const auto abandon = [&](int err) {
    ::close(fd);
    ::unlink(temp.c_str());
    return write_error(path, err);
  };
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return abandon(errno);
    done += static_cast<std::size_t>(n);
  }
  if (::fchmod(fd, 0644) != 0) return abandon(errno);
  if (::fsync(fd) != 0) return abandon(errno);
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(temp.c_str());
    return write_error(path, err);
  }
  if (std::rename(temp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(temp.c_str());
    return write_error(path, err);
  }
  return path;
}

}  // namespace qservo::host
