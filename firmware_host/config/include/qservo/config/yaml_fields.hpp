#pragma once
// Strict reading of YAML configuration files (programs, device files) with errors that point
// at the offending text: `file:line:column: field: what is wrong`.
//
// Rules every config file follows:
//  - Unknown fields are errors (a typo must not silently fall back to a default).
//  - A file is at most kMaxConfigFileBytes and holds exactly one YAML document; a key appears
//    at most once in a mapping and is plain text (yaml-cpp itself would keep the first of two
//    equal keys and ignore a second document: both are silent wrong answers).
//  - Numbers follow one rule, the command line's too (parse_decimal): decimal, finite, in
//    range; no hex, octal, inf or nan. Vectors must have the stated length.
//  - Lines and columns are 1-based, as editors show them.
// Loaders read through FieldReader and throw ConfigError; the loader's public entry point
// catches it and returns Expected, so nothing above the loader sees an exception.
#include <yaml-cpp/yaml.h>

#include <array>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "qservo/base/expected.hpp"

namespace qservo::host {

/// A bad-input finding with its place in the file.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, int line, int column, std::string field, std::string message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  int column() const { return column_; }
  const std::string& field() const { return field_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  int line_;
  int column_;
  std::string field_;
  std::string message_;
};

/// Turns a ConfigError into core's Error carrying the full `file:line:column: field: message`.
[[nodiscard]] Error to_error(const ConfigError& e);

/// A loader's public entry point: what `parse()` returns, or the error of the ConfigError it
/// throws.
template <typename Parse>
[[nodiscard]] auto catch_config_error(Parse&& parse) -> Expected<decltype(parse())> {
  try {
    return parse();
  } catch (const ConfigError& e) {
    return to_error(e);
  }
}

/// Largest program or device file read [bytes]. yaml-cpp's node tree takes up to ~250 bytes
/// of memory per byte of text (measured: a 1 MiB flow list of numbers took 250 MB), so 512 KiB
/// keeps the worst case near 125 MB, while the largest sensible file (thousands of keyframes)
/// stays far below it. Anything longer, /dev/zero included, is refused after reading this much.
inline constexpr std::size_t kMaxConfigFileBytes = 512 * 1024;

/// Parses a whole file; throws ConfigError for an unreadable or oversized file, malformed
/// YAML, a second document, a duplicate or non-text key.
[[nodiscard]] YAML::Node load_yaml_file(const std::string& path);
/// Same, from text already in memory (`file` names it in messages).
[[nodiscard]] YAML::Node load_yaml_text(const std::string& text, const std::string& file);

/// The one number rule for files and the command line: optional sign, decimal digits with an
/// optional fraction and exponent ("12", "-0.5", "1e-3", ".5", "5."), finite as a double.
/// Refuses hex (0x10), inf, nan, values beyond the largest double (1e999), empty text, spaces
/// and anything after the number; a leading zero stays decimal (010 is 10, never octal 8).
/// The error says why.
[[nodiscard]] Expected<double> parse_decimal(std::string_view text);
/// parse_decimal, then a whole number in [min, max].
[[nodiscard]] Expected<long long> parse_whole(std::string_view text, long long min, long long max);

/// Reads the fields of one YAML mapping, remembering which it consumed so that
/// `finish()` can reject the rest as unknown. `path` is the field path used in messages,
/// e.g. "keyframes[2]".
class FieldReader {
 public:
  FieldReader(const YAML::Node& mapping, std::string file, std::string path);

  [[nodiscard]] bool has(const std::string& key) const;
  /// The raw child node; marks the key as consumed. Throws when required and absent.
  [[nodiscard]] YAML::Node node(const std::string& key);

  [[nodiscard]] double number(const std::string& key);
  [[nodiscard]] double number_or(const std::string& key, double fallback);
  [[nodiscard]] std::string text(const std::string& key);
  [[nodiscard]] std::string text_or(const std::string& key, const std::string& fallback);
  [[nodiscard]] bool flag_or(const std::string& key, bool fallback);
  [[nodiscard]] long long integer(const std::string& key);
  [[nodiscard]] long long integer_or(const std::string& key, long long fallback);
  [[nodiscard]] std::vector<double> numbers(const std::string& key, std::size_t count);
  template <std::size_t N>
  [[nodiscard]] std::array<double, N> fixed(const std::string& key) {
    const auto v = numbers(key, N);
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = v[i];
    return out;
  }

  /// Rejects every key that was not consumed; call after reading all known fields.
  void finish() const;

  /// Throws a ConfigError located at `key`'s value (or at the mapping when absent).
  [[noreturn]] void fail_at(const std::string& key, const std::string& message) const;
  /// Throws a ConfigError located at the mapping itself.
  [[noreturn]] void fail_here(const std::string& message) const;

  [[nodiscard]] std::string field_path(const std::string& key) const;
  [[nodiscard]] const std::string& file() const { return file_; }
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] const YAML::Node& mapping() const { return mapping_; }

 private:
  YAML::Node required(const std::string& key);

  YAML::Node mapping_;
  std::string file_;
  std::string path_;
  std::set<std::string> consumed_;
};

/// Located helpers for nodes that are not read through a FieldReader (sequence items).
[[noreturn]] void fail_at_node(const YAML::Node& node, const std::string& file, const std::string& field,
                               const std::string& message);
[[nodiscard]] double node_number(const YAML::Node& node, const std::string& file, const std::string& field);

}  // namespace qservo::host

namespace qservo::host {
/// The node a field path such as "keyframes[3].t" names, or the deepest existing node on the
/// way there; used to point a validation finding from core at the text it concerns.
[[nodiscard]] YAML::Node locate(const YAML::Node& root, const std::string& path);

/// Turns a core validation message "field.path: what" into a located ConfigError.
[[noreturn]] void fail_located(const YAML::Node& root, const std::string& file, const Error& error);
}  // namespace qservo::host
