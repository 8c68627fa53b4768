#include "qservo/config/program_file.hpp"

#include <numbers>

#include "qservo/base/units.hpp"
#include "qservo/config/yaml_fields.hpp"
#include "qservo/rotation/conversions.hpp"

namespace qservo::host {
namespace {

constexpr const char* kNotations[] = {"quat",   "euler_deg", "euler_rad", "axis_angle_deg",
                                      "rotvec", "matrix",    "look_at"};

// Converts a core builder's result, locating its error at the notation's field.
Quat take(Expected<Quat> q, FieldReader& r, const std::string& key) {
  if (!q) r.fail_at(key, q.error().what());
  return *q;
}

Quat read_euler(FieldReader& key_reader, const std::string& key, double unit) {
  FieldReader r(key_reader.node(key), key_reader.file(), key_reader.field_path(key));
  const std::string seq_text = r.text("seq");
  const auto seq = parse_euler_sequence(seq_text);
  if (!seq) r.fail_at("seq", seq.error().what());
  const auto a = r.fixed<3>("angles");
  r.finish();
  return take(quat_from_euler(*seq, Vec3(a[0], a[1], a[2]) * unit), key_reader, key);
}

Quat read_orientation(FieldReader& r) {
  std::string found;
  for (const char* n : kNotations) {
    if (!r.has(n)) continue;
    if (!found.empty()) r.fail_at(n, "a keyframe takes one orientation, but has both " + found + " and " + n);
    found = n;
  }
  if (found.empty())
    r.fail_here(
        "keyframe has no orientation (one of quat, euler_deg, euler_rad, axis_angle_deg, rotvec, matrix, look_at)");
  if (found == "quat") {
    const auto v = r.fixed<4>("quat");
    return take(quat_from_wxyz(v[0], v[1], v[2], v[3]), r, found);
  }
  if (found == "euler_deg") return read_euler(r, found, kRadPerDeg);
  if (found == "euler_rad") return read_euler(r, found, 1.0);
  if (found == "axis_angle_deg") {
    FieldReader a(r.node(found), r.file(), r.field_path(found));
    const auto axis = a.fixed<3>("axis");
    const double angle = a.number("angle");
    a.finish();
    return take(quat_from_axis_angle(Vec3(axis[0], axis[1], axis[2]), angle * kRadPerDeg), r, found);
  }
  if (found == "rotvec") {
    const auto v = r.fixed<3>("rotvec");
    return take(quat_from_rotation_vector(Vec3(v[0], v[1], v[2])), r, found);
  }
  if (found == "look_at") {
    const auto v = r.fixed<3>("look_at");
    return take(quat_look_at(Vec3(v[0], v[1], v[2])), r, found);
  }
  // matrix: three rows of three.
  const YAML::Node m = r.node("matrix");
  if (!m.IsSequence() || m.size() != 3) r.fail_at("matrix", "expected three rows of three numbers");
  Mat3 mat;
  for (std::size_t i = 0; i < 3; ++i) {
    const std::string row_field = r.field_path("matrix") + "[" + std::to_string(i) + "]";
    if (!m[i].IsSequence() || m[i].size() != 3)
      fail_at_node(m[i], r.file(), row_field, "expected a row of three numbers");
    for (std::size_t j = 0; j < 3; ++j)
      mat(static_cast<int>(i), static_cast<int>(j)) =
          node_number(m[i][j], r.file(), row_field + "[" + std::to_string(j) + "]");
  }
  return take(quat_from_matrix(mat), r, "matrix");
}

Program parse(const YAML::Node& root, const std::string& path) {
  FieldReader r(root, path, "");
  Program p;
  p.name = r.text_or("name", "");
  const std::string method = r.text_or("method", "squad");
  const auto m = parse_method(method);
  if (!m) r.fail_at("method", m.error().what());
  p.method = *m;
  p.retime = r.flag_or("retime", false);
  const YAML::Node keys = r.node("keyframes");
  if (!keys.IsSequence()) r.fail_at("keyframes", "expected a list of keyframes");
  for (std::size_t i = 0; i < keys.size(); ++i) {
    FieldReader k(keys[i], path, "keyframes[" + std::to_string(i) + "]");
    Keyframe key;
    key.t_s = k.number("t");
    key.hold_s = k.number_or("hold", 0.0);
    key.q = read_orientation(k);
    k.finish();
    p.keyframes.push_back(key);
  }
  r.finish();
  auto valid = validate(std::move(p));
  if (!valid) fail_located(root, path, valid.error());
  return *valid;
}

}  // namespace

Expected<Program> load_program_file(const std::string& path) {
  return catch_config_error([&] { return parse(load_yaml_file(path), path); });
}

Expected<Program> parse_program_text(const std::string& text, const std::string& name) {
  return catch_config_error([&] { return parse(load_yaml_text(text, name), name); });
}

}  // namespace qservo::host
