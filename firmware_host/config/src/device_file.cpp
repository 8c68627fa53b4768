#include "qservo/config/device_file.hpp"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <string_view>
#include <utility>
#include <vector>

#include "mavlink_section.hpp"
#include "pelco_d_section.hpp"
#include "qservo/base/units.hpp"
#include "qservo/config/yaml_fields.hpp"
#include "qservo/joints/kinematics.hpp"
#include "simplebgc_section.hpp"

namespace qservo::host {
namespace {

Kinematics parse_kinematics(FieldReader& r) {
  const std::string k = r.text("kinematics");
  if (k == "pan_tilt") return Kinematics::kPanTilt;
  if (k == "gimbal3") return Kinematics::kGimbal3;
  if (k == "wrist3") return Kinematics::kWrist3;
  r.fail_at("kinematics", "unknown kinematics '" + k + "' (known: pan_tilt, gimbal3, wrist3)");
}

// Which register profile the file names. Read before the axes, whose rows depend on it (the
// cia402 profile adds unit_id and the scales to every axis), so the rows are checked against
// the profile the file really has.
enum class RegisterProfile : std::uint8_t { kGeneric, kCia402 };

RegisterProfile register_profile(const YAML::Node& root, const std::string& file) {
  const YAML::Node regs = std::as_const(root)["registers"];
  if (!regs || !regs.IsMap())
    return RegisterProfile::kGeneric;  // the name `generic` or an error parse_registers reports
  const YAML::Node p = std::as_const(regs)["profile"];
  if (!p) return RegisterProfile::kGeneric;
  if (p.IsScalar() && p.Scalar() == "generic") return RegisterProfile::kGeneric;
  if (p.IsScalar() && p.Scalar() == "cia402") return RegisterProfile::kCia402;
  fail_at_node(
      p, file, "registers.profile",
      "unknown profile" + (p.IsScalar() ? " '" + p.Scalar() + "'" : std::string()) + " (known: generic, cia402)");
}

// The per-axis keys of the cia402 profile, refused on an axis of the generic map with what
// the generic map has instead (a file moved between profiles must not half-work).
void refuse_drive_keys(FieldReader& r) {
  if (r.has("unit_id"))
    r.fail_at("unit_id",
              "unit_id belongs to registers: {profile: cia402}; the generic map has one unit id in transport");
  for (const char* key : {"counts_per_deg", "velocity_counts_per_dps"})
    if (r.has(key))
      r.fail_at(key, std::string(key) +
                         " belongs to registers: {profile: cia402}; the generic map scales with "
                         "registers.position_units_per_deg and velocity_units_per_dps");
}

// One drive's row on its axis. The ranges (unit id 1..247, non-zero finite scales) are
// cia402::layout's, checked there for every axis together with the ids' uniqueness.
cia402::DriveAxis parse_drive(FieldReader& r) {
  cia402::DriveAxis d;
  const long long id = r.integer("unit_id");
  // A value that does not fit the byte is out of layout's range anyway: 0 is never a valid
  // unit id, so layout refuses it with the same message as any other bad id.
  d.unit_id = id >= 0 && id <= std::numeric_limits<std::uint8_t>::max() ? static_cast<std::uint8_t>(id) : 0;
  d.counts_per_deg = r.number("counts_per_deg");
  // Most drives count velocity in position increments per second.
  d.velocity_counts_per_dps = r.number_or("velocity_counts_per_dps", d.counts_per_deg);
  return d;
}

AxisSpec parse_axis(const YAML::Node& node, const std::string& file, const std::string& path, RegisterProfile profile,
                    std::vector<cia402::DriveAxis>& drives) {
  FieldReader r(node, file, path);
  AxisSpec a;
  a.name = r.text("name");
  const auto v = r.fixed<3>("axis");
  a.axis = Vec3(v[0], v[1], v[2]);
  if (a.axis.norm() < 1e-9) r.fail_at("axis", "must be a non-zero vector");
  a.continuous = r.flag_or("continuous", false);
  if (a.continuous) {
    // Travel limits mean nothing on a slip ring; accept them only if absent.
    if (r.has("min_deg")) r.fail_at("min_deg", "a continuous axis has no travel limits");
    if (r.has("max_deg")) r.fail_at("max_deg", "a continuous axis has no travel limits");
  } else {
    a.min_rad = r.number("min_deg") * kRadPerDeg;
    a.max_rad = r.number("max_deg") * kRadPerDeg;
    if (!(a.min_rad < a.max_rad)) r.fail_at("max_deg", "must be above min_deg");
  }
  a.max_vel_rad_s = r.number("max_vel_dps") * kRadPerDeg;
  if (!(a.max_vel_rad_s > 0)) r.fail_at("max_vel_dps", "must be positive");
  a.max_acc_rad_s2 = r.number("max_acc_dps2") * kRadPerDeg;
  if (!(a.max_acc_rad_s2 > 0)) r.fail_at("max_acc_dps2", "must be positive");
  a.zero_offset_rad = r.number_or("zero_offset_deg", 0.0) * kRadPerDeg;
  if (profile == RegisterProfile::kCia402)
    drives.push_back(parse_drive(r));
  else
    refuse_drive_keys(r);
  r.finish();
  return a;
}

template <typename Int>
Int bounded_integer(FieldReader& r, const std::string& key, long long lo, long long hi, Int fallback) {
  const long long v = r.integer_or(key, fallback);
  if (v < lo || v > hi) r.fail_at(key, "must be in " + std::to_string(lo) + ".." + std::to_string(hi));
  return static_cast<Int>(v);
}

TransportSpec parse_transport(const YAML::Node& node, const std::string& file, RegisterProfile profile) {
  FieldReader r(node, file, "transport");
  TransportSpec t;
  const std::string kind = r.text("kind");
  if (kind == "modbus_tcp") {
    t.kind = TransportKind::kModbusTcp;
    t.host = r.text_or("host", t.host);
    t.port = bounded_integer<std::uint16_t>(r, "port", 1, 65535, t.port);
  } else if (kind == "modbus_rtu") {
    t.kind = TransportKind::kModbusRtu;
    t.device = r.text("device");
    t.baud = bounded_integer<std::uint32_t>(r, "baud", 1, 100000000, t.baud);
    const std::string parity = r.text_or("parity", "N");
    if (parity != "N" && parity != "E" && parity != "O") r.fail_at("parity", "must be N, E or O");
    t.parity = parity[0];
    t.data_bits = bounded_integer<std::uint8_t>(r, "data_bits", 7, 8, t.data_bits);
    t.stop_bits = bounded_integer<std::uint8_t>(r, "stop_bits", 1, 2, t.stop_bits);
    t.rs485 = r.flag_or("rs485", false);
  } else if (kind == "simplebgc" || kind == "pelco_d") {
    t.kind = kind == "simplebgc" ? TransportKind::kSimpleBgc : TransportKind::kPelcoD;
    t.device = r.text("device");
    // SimpleBGC controllers ship at 115200; Pelco-D heads run 2400 to 9600, most at 9600.
    t.baud = bounded_integer<std::uint32_t>(r, "baud", 1, 100000000, kind == "simplebgc" ? 115200u : 9600u);
    if (kind == "pelco_d") t.address = bounded_integer<std::uint8_t>(r, "address", 1, 255, t.address);
  } else if (kind == "mavlink_gimbal") {
    t.kind = TransportKind::kMavlinkGimbal;
    if (r.has("udp") == r.has("device"))
      r.fail_at(
          r.has("udp") ? "device" : "kind",
          "mavlink_gimbal needs exactly one of udp: \"HOST:PORT\" (the gimbal's address) or device: (a serial port)");
    if (r.has("udp")) {
      t.udp = true;
      const std::string at = r.text("udp");
      const std::size_t colon = at.rfind(':');
      const std::string port = colon == std::string::npos ? std::string() : at.substr(colon + 1);
      if (colon == 0 || colon == std::string::npos || port.empty() || port.size() > 5 ||
          port.find_first_not_of("0123456789") != std::string::npos || std::stoul(port) < 1 || std::stoul(port) > 65535)
        r.fail_at("udp", "expected \"HOST:PORT\" with a port 1..65535, got '" + at + "'");
      t.host = at.substr(0, colon);
      t.port = static_cast<std::uint16_t>(std::stoul(port));
    } else {
      t.device = r.text("device");
      t.baud = bounded_integer<std::uint32_t>(r, "baud", 1, 100000000, t.baud);
    }
  } else if (kind == "sim") {
    // The in-process simulator serves the generic map only; a cia402 file run on it would
    // test nothing of the drives it describes.
    if (profile == RegisterProfile::kCia402)
      r.fail_at("kind", "the cia402 profile needs a Modbus transport (modbus_tcp or modbus_rtu), not sim");
    t.kind = TransportKind::kSim;
  } else {
    r.fail_at("kind", "unknown transport '" + kind +
                          "' (known: modbus_tcp, modbus_rtu, simplebgc, mavlink_gimbal, pelco_d, sim)");
  }
  const bool modbus = t.kind == TransportKind::kModbusTcp || t.kind == TransportKind::kModbusRtu;
  if (profile == RegisterProfile::kCia402 && !modbus && t.kind != TransportKind::kSim)
    r.fail_at("kind", "the cia402 profile needs a Modbus transport (modbus_tcp or modbus_rtu), not " + kind);
  if (!modbus && t.kind != TransportKind::kSim) {
    if (r.has("unit_id")) r.fail_at("unit_id", kind + " has no Modbus unit id");
  } else if (profile == RegisterProfile::kCia402) {
    if (r.has("unit_id")) r.fail_at("unit_id", "each axis has its own unit_id with the cia402 profile");
  } else {
    t.unit_id = bounded_integer<std::uint8_t>(r, "unit_id", 1, 247, t.unit_id);
  }
  r.finish();
  // The rules themselves (standard bauds, unit ids) live once, in protocol's validate().
  auto valid = validate(t);
  if (!valid) r.fail_at(valid.error().field, valid.error().message);
  return *valid;
}

WordOrder parse_word_order(FieldReader& r) {
  const std::string order = r.text_or("word_order", "high_first");
  if (order == "high_first") return WordOrder::kHighFirst;
  if (order == "low_first") return WordOrder::kLowFirst;
  r.fail_at("word_order", "must be high_first or low_first");
}

RegisterMap parse_registers(const YAML::Node& node, const std::string& file) {
  RegisterMap m;  // the generic map
  if (node.IsScalar()) {
    if (node.Scalar() != "generic")
      fail_at_node(node, file, "registers",
                   "unknown register map '" + node.Scalar() + "' (known: generic, or an inline map)");
    return m;
  }
  FieldReader r(node, file, "registers");
  m.name = "inline";
  (void)r.text_or("profile", "generic");  // register_profile read it; here it is only consumed
  auto reg = [&](const char* key, std::uint16_t& field) {
    field = bounded_integer<std::uint16_t>(r, key, 0, 65535, field);
  };
  reg("control", m.control);
  reg("heartbeat", m.heartbeat);
  reg("target_pos", m.target_pos);
  reg("target_vel", m.target_vel);
  reg("status", m.status);
  reg("fault_code", m.fault_code);
  reg("heartbeat_echo", m.heartbeat_echo);
  reg("axis_count", m.axis_count);
  reg("actual_pos", m.actual_pos);
  reg("actual_vel", m.actual_vel);
  reg("axis_stride", m.axis_stride);
  reg("watchdog_ms", m.watchdog_ms);
  reg("map_version", m.map_version);
  m.word_order = parse_word_order(r);
  m.position_units_per_deg = r.number_or("position_units_per_deg", m.position_units_per_deg);
  m.velocity_units_per_dps = r.number_or("velocity_units_per_dps", m.velocity_units_per_dps);
  m.fc23 = r.flag_or("fc23", m.fc23);
  r.finish();
  return m;
}

// `registers: {profile: cia402, ...}` without the drives (those come from the axes' rows).
// The object map's consistency (overlaps, the velocity offset next to the target) is
// cia402::layout's; this reads the fields.
cia402::Profile parse_cia402(const YAML::Node& node, const std::string& file) {
  FieldReader r(node, file, "registers");
  cia402::Profile p;
  (void)r.text("profile");  // register_profile read it
  const std::string mode = r.text_or("mode", "csp");
  if (mode != "csp")
    r.fail_at("mode",
              "unknown mode '" + mode + "' (known: csp, cyclic synchronous position; the only one qservo drives)");
  p.word_order = parse_word_order(r);
  p.fc23 = r.flag_or("fc23", p.fc23);
  p.state_timeout = std::chrono::milliseconds(r.integer_or("state_timeout_ms", p.state_timeout.count()));
  if (r.has("objects")) {
    FieldReader o(r.node("objects"), file, r.field_path("objects"));
    cia402::ObjectMap& m = p.objects;
    constexpr long long kLastRegister = std::numeric_limits<std::uint16_t>::max();
    auto reg = [&](const char* key, std::uint16_t& field) {
      field = bounded_integer<std::uint16_t>(o, key, 0, kLastRegister, field);
    };
    // Optional objects: absent keeps the map's choice (velocity_actual read at its index; no
    // velocity offset, no interpolation period unless given).
    auto optional_reg = [&](const char* key, std::optional<std::uint16_t>& field) {
      if (o.has(key)) field = bounded_integer<std::uint16_t>(o, key, 0, kLastRegister, 0);
    };
    reg("controlword", m.controlword);
    reg("statusword", m.statusword);
    reg("error_code", m.error_code);
    reg("modes_of_operation", m.modes_of_operation);
    reg("modes_of_operation_display", m.modes_of_operation_display);
    reg("position_actual", m.position_actual);
    optional_reg("velocity_actual", m.velocity_actual);
    reg("target_position", m.target_position);
    optional_reg("velocity_offset", m.velocity_offset);
    optional_reg("interpolation_period", m.interpolation_period);
    o.finish();
  }
  r.finish();
  return p;
}

// The simulated drive's parameters. Field checks that need the device (start positions
// against travel limits) run in sim::validate; its message names the field, located here.
sim::SimParams parse_sim(const YAML::Node& node, const std::string& file, const DeviceModel& model) {
  FieldReader r(node, file, "sim");
  sim::SimParams p;
  p.position_gain_per_s = r.number_or("position_gain_per_s", p.position_gain_per_s);
  p.velocity_gain_per_s = r.number_or("velocity_gain_per_s", p.velocity_gain_per_s);
  p.inertia_kg_m2 = r.number_or("inertia_kg_m2", p.inertia_kg_m2);
  p.damping_nm_s_per_rad = r.number_or("damping_nm_s_per_rad", p.damping_nm_s_per_rad);
  p.torque_limit_nm = r.number_or("torque_limit_nm", p.torque_limit_nm);
  p.limit_margin = r.number_or("limit_margin", p.limit_margin);
  p.following_error_deg = r.number_or("following_error_deg", p.following_error_deg);
  p.noise_mdeg = r.number_or("noise_mdeg", p.noise_mdeg);
  p.seed = static_cast<std::uint64_t>(bounded_integer<long long>(r, "seed", 0, 9007199254740992LL, 1));
  p.step = std::chrono::microseconds(bounded_integer<long long>(r, "step_us", 10, 5000, p.step.count()));
  p.watchdog_ms = bounded_integer<std::uint16_t>(r, "watchdog_ms", 0, 65535, p.watchdog_ms);
  if (r.has("start_deg")) {
    for (const double d : r.numbers("start_deg", model.axes.size())) p.start_rad.push_back(d * kRadPerDeg);
  }
  r.finish();
  auto valid = sim::validate(p, model);
  if (!valid) {
    const Error& e = valid.error();
    if (!e.field.empty() && r.has(e.field)) r.fail_at(e.field, e.message);
    r.fail_here(e.what());
  }
  return *valid;
}

// One "-rz"-style signed channel name.
jog::SignedChannel parse_signed_channel(const YAML::Node& node, const std::string& file, const std::string& field) {
  if (!node.IsScalar()) fail_at_node(node, file, field, "expected a channel name (tx ty tz rx ry rz, '-' to invert)");
  std::string_view name = node.Scalar();
  jog::SignedChannel c;
  c.invert = !name.empty() && name.front() == '-';
  if (c.invert) name.remove_prefix(1);
  const auto ch = jog::channel_from_string(name);
  if (!ch)
    fail_at_node(node, file, field,
                 "unknown channel '" + node.Scalar() + "' (known: tx, ty, tz, rx, ry, rz, each with an optional '-')");
  c.channel = *ch;
  return c;
}

jog::JogChannel parse_channel(FieldReader& r, const std::string& key) {
  const std::string name = r.text(key);
  const auto c = jog::channel_from_string(name);
  if (!c) r.fail_at(key, "unknown channel '" + name + "' (known: tx, ty, tz, rx, ry, rz)");
  return *c;
}

// Where a gamepad value sits: its report id (0: any report) and its byte in the report.
template <typename Entry>
void read_place(FieldReader& r, Entry& e) {
  e.report_id = bounded_integer<std::uint8_t>(r, "report", 0, 255, 0);
  e.offset = bounded_integer<std::uint16_t>(r, "offset", 0, static_cast<long long>(jog::kMaxReportBytes) - 1, 0);
}

jog::GamepadMapping parse_gamepad(const YAML::Node& node, const std::string& file) {
  FieldReader r(node, file, "jog.gamepad");
  jog::GamepadMapping m;
  const YAML::Node axes = r.node("axes");
  if (!axes.IsSequence() || axes.size() == 0) r.fail_at("axes", "expected a list of at least one axis");
  for (std::size_t i = 0; i < axes.size(); ++i) {
    FieldReader a(axes[i], file, r.field_path("axes") + "[" + std::to_string(i) + "]");
    jog::GamepadAxis g;
    read_place(a, g);
    g.bits = bounded_integer<std::uint8_t>(a, "bits", 8, 16, 8);
    if (g.bits != 8 && g.bits != 16) a.fail_at("bits", "must be 8 or 16");
    g.is_signed = a.flag_or("signed", false);
    // Defaults: the whole range of the value's size (-128..127, 0..255, -32768..32767, 0..65535).
    const std::int32_t span = 1 << g.bits;
    g.raw_min = bounded_integer<std::int32_t>(a, "min", -32768, 65535, g.is_signed ? -span / 2 : 0);
    g.raw_max = bounded_integer<std::int32_t>(a, "max", -32768, 65535, g.is_signed ? span / 2 - 1 : span - 1);
    g.channel = parse_channel(a, "axis");
    g.invert = a.flag_or("invert", false);
    a.finish();
    m.axes.push_back(g);
  }
  if (r.has("buttons")) {
    const YAML::Node buttons = r.node("buttons");
    if (!buttons.IsSequence()) r.fail_at("buttons", "expected a list of buttons");
    for (std::size_t i = 0; i < buttons.size(); ++i) {
      FieldReader b(buttons[i], file, r.field_path("buttons") + "[" + std::to_string(i) + "]");
      jog::GamepadButton g;
      read_place(b, g);
      g.bit = bounded_integer<std::uint8_t>(b, "bit", 0, 7, 0);
      const std::string action = b.text("action");
      const auto act = jog::action_from_string(action);
      if (!act) b.fail_at("action", "unknown action '" + action + "' (known: record, delete, faster, slower, stop)");
      g.action = *act;
      b.finish();
      m.buttons.push_back(g);
    }
  }
  r.finish();
  // The size rules (a value inside the report, min and max within its range) live once, in
  // jog::validate; its field is relative to the mapping.
  auto valid = jog::validate(m);
  if (!valid) {
    const Error& e = valid.error();
    fail_at_node(locate(node, e.field), file, e.within("jog.gamepad").field, e.message);
  }
  return *valid;
}

// The HID jog device. Degrees per second in the file, radians per second in the settings.
jog::JogSettings parse_jog(const YAML::Node& node, const std::string& file, const DeviceModel& model) {
  FieldReader r(node, file, "jog");
  jog::JogSettings s;
  jog::JogShaping& sh = s.shaping;
  s.device = r.text_or("device", "");
  if (auto sel = jog::parse_device_selector(s.device); !sel) r.fail_at("device", sel.error().message);
  sh.deadband = r.number_or("deadband", sh.deadband);
  if (!(sh.deadband >= 0.0 && sh.deadband < 1.0))
    r.fail_at("deadband", "must be in [0, 1) (a fraction of full deflection)");
  sh.expo = r.number_or("expo", sh.expo);
  if (!(sh.expo >= 0.0 && sh.expo <= 1.0)) r.fail_at("expo", "must be in [0, 1] (0 linear, 1 cubic)");
  const double timeout_ms = r.number_or("timeout_ms", sh.timeout_s * 1000.0);
  if (!(timeout_ms >= 10.0 && timeout_ms <= 10000.0)) r.fail_at("timeout_ms", "must be in 10..10000 ms");
  sh.timeout_s = timeout_ms / 1000.0;
  if (r.has("max_dps") && r.has("joint_max_dps"))
    r.fail_at("joint_max_dps", "give max_dps (world frame) or joint_max_dps (per joint), not both");
  if (r.has("joint_max_dps")) {
    sh.target = jog::JogTarget::kJoints;
    const std::size_t n = model.axes.size();
    if (n > jog::kMaxJogJoints) r.fail_at("joint_max_dps", "at most " + std::to_string(jog::kMaxJogJoints) + " joints");
    const auto v = r.numbers("joint_max_dps", n);
    sh.joint_count = n;
    for (std::size_t k = 0; k < n; ++k) {
      sh.joint_max_rad_s[k] = v[k] * kRadPerDeg;
      if (!(v[k] > 0.0) || v[k] * kRadPerDeg > model.axes[k].max_vel_rad_s * (1.0 + 1e-12))
        fail_at_node(r.node("joint_max_dps")[k], file, r.field_path("joint_max_dps") + "[" + std::to_string(k) + "]",
                     "must be positive and at most axes[" + std::to_string(k) + "].max_vel_dps");
    }
    if (r.has("joint_axes")) {
      const YAML::Node ja = r.node("joint_axes");
      if (!ja.IsSequence() || ja.size() != n)
        r.fail_at("joint_axes", "expected a list of " + std::to_string(n) + " channels, one per joint");
      for (std::size_t k = 0; k < n; ++k)
        sh.joints[k] = parse_signed_channel(ja[k], file, r.field_path("joint_axes") + "[" + std::to_string(k) + "]");
    }
  } else {
    if (r.has("joint_axes")) r.fail_at("joint_axes", "joint_axes goes with joint_max_dps (jogging joints)");
    const double dps = r.number_or("max_dps", sh.max_rad_s * kDegPerRad);
    if (!(dps > 0.0 && dps <= 3600.0)) r.fail_at("max_dps", "must be in (0, 3600] deg/s");
    sh.max_rad_s = dps * kRadPerDeg;
  }
  if (r.has("gamepad")) {
    if (s.device.empty()) r.fail_at("gamepad", "a gamepad mapping needs jog.device (VVVV:PPPP or a path)");
    s.gamepad = parse_gamepad(r.node("gamepad"), file);
  }
  r.finish();
  auto valid = jog::validate(sh);
  if (!valid) r.fail_here(valid.error().within("jog").what());
  return s;
}

DeviceConfig parse(const YAML::Node& root, const std::string& path) {
  FieldReader r(root, path, "");
  DeviceConfig cfg;
  cfg.path = path;
  DeviceModel& m = cfg.model;
  m.name = r.text_or("name", "");
  m.kinematics = parse_kinematics(r);
  const RegisterProfile profile = register_profile(root, path);
  std::vector<cia402::DriveAxis> drives;
  const YAML::Node axes = r.node("axes");
  if (!axes.IsSequence()) r.fail_at("axes", "expected a list of axes");
  for (std::size_t i = 0; i < axes.size(); ++i)
    m.axes.push_back(parse_axis(axes[i], path, "axes[" + std::to_string(i) + "]", profile, drives));
  if (m.axes.size() != axis_count(m.kinematics))
    r.fail_at("axes", std::string(to_string(m.kinematics)) + " needs " + std::to_string(axis_count(m.kinematics)) +
                          " axes, found " + std::to_string(m.axes.size()));
  m.rate_hz = r.number_or("rate_hz", m.rate_hz);
  if (!(m.rate_hz > 0.0) || m.rate_hz > 10000.0) r.fail_at("rate_hz", "must be in (0, 10000] Hz");
  if (r.has("transport")) {
    cfg.transport = parse_transport(r.node("transport"), path, profile);
  } else if (profile == RegisterProfile::kCia402) {
    // The default transport is the in-process simulator, which the profile refuses.
    fail_at_node(std::as_const(root)["registers"]["profile"], path, "registers.profile",
                 "the cia402 profile needs a Modbus transport: add transport: {kind: modbus_rtu, ...} or "
                 "{kind: modbus_tcp, ...}");
  }
  const TransportKind kind = cfg.transport.kind;
  {
    // Link health: a silence shorter than three periods is indistinguishable from one late
    // reply; MAVLink's default is the protocol's own second without status.
    const double periods3_ms = 3000.0 / m.rate_hz;
    const double fallback_ms = kind == TransportKind::kMavlinkGimbal ? 1000.0 : std::max(100.0, periods3_ms);
    // At most 10 s (or three periods of a slower rate): beyond that a silent device is simply gone.
    const double longest_ms = std::max(10000.0, periods3_ms);
    const double timeout_ms = r.number_or("link_timeout_ms", fallback_ms);
    if (!(timeout_ms >= periods3_ms - 1e-9) || !(timeout_ms <= longest_ms)) {
      char text[160];
      std::snprintf(text, sizeof text, "must be from three periods (%g ms at rate_hz %g) to %g ms, not %g", periods3_ms,
                    m.rate_hz, longest_ms, timeout_ms);
      r.fail_at("link_timeout_ms", text);
    }
    cfg.link_timeout_s = timeout_ms * 1e-3;
  }
  if (r.has("registers") && kind != TransportKind::kModbusTcp && kind != TransportKind::kModbusRtu &&
      kind != TransportKind::kSim)
    fail_at_node(
        std::as_const(root)["registers"], path, "registers",
        std::string("a register map belongs to a Modbus transport; ") + to_string(kind) + " speaks its own protocol");
  if (profile == RegisterProfile::kCia402) {
    cfg.cia402 = parse_cia402(r.node("registers"), path);
    cfg.cia402->drives = std::move(drives);
  } else if (r.has("registers")) {
    cfg.registers = parse_registers(r.node("registers"), path);
  }
  std::optional<YAML::Node> sim_node;
  if (r.has("sim")) sim_node = r.node("sim");
  std::optional<YAML::Node> jog_node;
  if (r.has("jog")) jog_node = r.node("jog");
  std::optional<YAML::Node> pelco_node;
  if (r.has("pelco_d")) pelco_node = r.node("pelco_d");
  std::optional<YAML::Node> simplebgc_node;
  if (r.has("simplebgc")) {
    if (kind != TransportKind::kSimpleBgc)
      r.fail_at("simplebgc",
                std::string("the simplebgc section belongs to transport kind simplebgc, not ") + to_string(kind));
    simplebgc_node = r.node("simplebgc");
  } else if (kind == TransportKind::kSimpleBgc) {
    r.fail_at("simplebgc",
              "transport kind simplebgc needs a simplebgc section: {roll: JOINT, pitch: JOINT, yaw: JOINT, "
              "signs: {roll: 1, pitch: 1, yaw: 1}}");
  }
  std::optional<YAML::Node> mavlink_node;
  if (r.has("mavlink")) mavlink_node = r.node("mavlink");
  r.finish();
  // Cross-field findings name the field they concern ("axes[1].axis"): point at it.
  auto valid = validate(m);
  if (!valid) fail_located(root, path, valid.error());
  m = *valid;
  if (auto chain = KinematicChain::build(m); !chain) fail_located(root, path, chain.error());
  // Checked before any contact: a rate the wire cannot carry would only ever time out.
  if (cfg.cia402) {
    auto cycle = cia402::layout(*cfg.cia402, m.axes.size());
    if (!cycle) fail_located(root, path, cia402::in_device_file(cycle.error()));
    if (auto rate = cia402::check_rate(*cycle, m.axes.size(), cfg.transport, m.rate_hz); !rate)
      fail_located(root, path, rate.error());
  } else {
    if (auto regs = validate(cfg.registers, m.axes.size()); !regs)
      fail_located(root, path, regs.error().within("registers"));
    if (auto rate = check_rate(cfg.registers, m.axes.size(), cfg.transport, m.rate_hz); !rate)
      fail_located(root, path, rate.error());
  }
  if (simplebgc_node) {
    cfg.simplebgc = parse_simplebgc(root, *simplebgc_node, path, m);
    if (auto rate = simplebgc::check_rate(cfg.transport, m.rate_hz); !rate) fail_located(root, path, rate.error());
  }
  if (sim_node) {
    cfg.sim = parse_sim(*sim_node, path, m);
  } else {
    auto defaults = sim::validate(sim::SimParams{}, m);
    if (!defaults) r.fail_here(defaults.error().within("sim").what());
    cfg.sim = *defaults;
  }
  if (jog_node) cfg.jog = parse_jog(*jog_node, path, m);
  cfg.pelco_d = detail::parse_pelco_d(root, path, pelco_node, cfg);
  detail::check_mavlink(root, path, cfg.transport, m, mavlink_node.has_value());
  if (kind == TransportKind::kMavlinkGimbal)
    cfg.mavlink = mavlink_node ? detail::parse_mavlink(*mavlink_node, path) : mavlink::GimbalSettings{};
  return cfg;
}

}  // namespace

Expected<DeviceConfig> load_device_file(const std::string& path) {
  return catch_config_error([&] { return parse(load_yaml_file(path), path); });
}

Expected<DeviceConfig> parse_device_text(const std::string& text, const std::string& name) {
  return catch_config_error([&] { return parse(load_yaml_text(text, name), name); });
}

}  // namespace qservo::host
