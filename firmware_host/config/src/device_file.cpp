#include "qservo/config/device_file.hpp"

#include <numbers>
#include <optional>

#include "qservo/base/units.hpp"
#include "qservo/config/yaml_fields.hpp"
#include "qservo/joints/kinematics.hpp"

namespace qservo::host {
namespace {

Kinematics parse_kinematics(FieldReader& r) {
  const std::string k = r.text("kinematics");
  if (k == "pan_tilt") return Kinematics::kPanTilt;
  if (k == "gimbal3") return Kinematics::kGimbal3;
  if (k == "wrist3") return Kinematics::kWrist3;
  r.fail_at("kinematics", "unknown kinematics '" + k + "' (known: pan_tilt, gimbal3, wrist3)");
}

AxisSpec parse_axis(const YAML::Node& node, const std::string& file, const std::string& path) {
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
  r.finish();
  return a;
}

template <typename Int>
Int bounded_integer(FieldReader& r, const std::string& key, long long lo, long long hi, Int fallback) {
  const long long v = r.integer_or(key, fallback);
  if (v < lo || v > hi) r.fail_at(key, "must be in " + std::to_string(lo) + ".." + std::to_string(hi));
  return static_cast<Int>(v);
}

TransportSpec parse_transport(const YAML::Node& node, const std::string& file) {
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
  } else if (kind == "sim") {
    t.kind = TransportKind::kSim;
  } else {
    r.fail_at("kind", "unknown transport '" + kind + "' (known: modbus_tcp, modbus_rtu, sim)");
  }
  t.unit_id = bounded_integer<std::uint8_t>(r, "unit_id", 1, 247, t.unit_id);
  r.finish();
  // The rules themselves (standard bauds, unit ids) live once, in protocol's validate().
  auto valid = validate(t);
  if (!valid) r.fail_at(valid.error().field, valid.error().message);
  return *valid;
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
  const std::string order = r.text_or("word_order", "high_first");
  if (order == "high_first")
    m.word_order = WordOrder::kHighFirst;
  else if (order == "low_first")
    m.word_order = WordOrder::kLowFirst;
  else
    r.fail_at("word_order", "must be high_first or low_first");
  m.position_units_per_deg = r.number_or("position_units_per_deg", m.position_units_per_deg);
  m.velocity_units_per_dps = r.number_or("velocity_units_per_dps", m.velocity_units_per_dps);
  m.fc23 = r.flag_or("fc23", m.fc23);
  r.finish();
  return m;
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

DeviceConfig parse(const YAML::Node& root, const std::string& path) {
  FieldReader r(root, path, "");
  DeviceConfig cfg;
  cfg.path = path;
  DeviceModel& m = cfg.model;
  m.name = r.text_or("name", "");
  m.kinematics = parse_kinematics(r);
  const YAML::Node axes = r.node("axes");
  if (!axes.IsSequence()) r.fail_at("axes", "expected a list of axes");
  for (std::size_t i = 0; i < axes.size(); ++i)
    m.axes.push_back(parse_axis(axes[i], path, "axes[" + std::to_string(i) + "]"));
  if (m.axes.size() != axis_count(m.kinematics))
    r.fail_at("axes", std::string(to_string(m.kinematics)) + " needs " + std::to_string(axis_count(m.kinematics)) +
                          " axes, found " + std::to_string(m.axes.size()));
  m.rate_hz = r.number_or("rate_hz", m.rate_hz);
  if (!(m.rate_hz > 0.0) || m.rate_hz > 10000.0) r.fail_at("rate_hz", "must be in (0, 10000] Hz");
  if (r.has("transport")) cfg.transport = parse_transport(r.node("transport"), path);
  if (r.has("registers")) cfg.registers = parse_registers(r.node("registers"), path);
  std::optional<YAML::Node> sim_node;
  if (r.has("sim")) sim_node = r.node("sim");
  r.finish();
  // Cross-field findings name the field they concern ("axes[1].axis"): point at it.
  auto valid = validate(m);
  if (!valid) fail_located(root, path, valid.error());
  m = *valid;
  if (auto chain = KinematicChain::build(m); !chain) fail_located(root, path, chain.error());
  if (auto regs = validate(cfg.registers, m.axes.size()); !regs)
    fail_located(root, path, regs.error().within("registers"));
  // Checked before any contact: a rate the wire cannot carry would only ever time out.
  if (auto rate = check_rate(cfg.registers, m.axes.size(), cfg.transport, m.rate_hz); !rate)
    fail_located(root, path, rate.error());
  if (sim_node) {
    cfg.sim = parse_sim(*sim_node, path, m);
  } else {
    auto defaults = sim::validate(sim::SimParams{}, m);
    if (!defaults) r.fail_here(defaults.error().within("sim").what());
    cfg.sim = *defaults;
  }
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
