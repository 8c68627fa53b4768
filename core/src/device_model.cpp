#include "qservo/core/device_model.hpp"

#include "qservo/core/kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace qservo {

const char* to_string(Kinematics k) noexcept {
  switch (k) {
    case Kinematics::kPanTilt: return "pan_tilt";
    case Kinematics::kGimbal3: return "gimbal3";
    case Kinematics::kWrist3: return "wrist3";
  }
  return "?";
}

std::size_t axis_count(Kinematics k) noexcept { return k == Kinematics::kPanTilt ? 2 : 3; }

const char* to_string(TransportKind k) noexcept {
  switch (k) {
    case TransportKind::kModbusTcp: return "modbus_tcp";
    case TransportKind::kModbusRtu: return "modbus_rtu";
    case TransportKind::kSim: return "sim";
  }
  return "?";
}

namespace {

// Every register the map occupies for n axes, with its field name, to detect overlaps.
std::vector<std::pair<int, std::string>> occupied(const RegisterMap& m, std::size_t n) {
  std::vector<std::pair<int, std::string>> r;
  auto one = [&](int a, const char* f) { r.emplace_back(a, f); };
  auto two = [&](int a, const std::string& f) { r.emplace_back(a, f); r.emplace_back(a + 1, f); };
  one(m.control, "control");
  one(m.heartbeat, "heartbeat");
  one(m.status, "status");
  one(m.fault_code, "fault_code");
  one(m.heartbeat_echo, "heartbeat_echo");
  one(m.axis_count, "axis_count");
  one(m.watchdog_ms, "watchdog_ms");
  one(m.map_version, "map_version");
  for (std::size_t i = 0; i < n; ++i) {
    const int s = m.axis_stride * static_cast<int>(i);
    const std::string idx = "[" + std::to_string(i) + "]";
    two(m.target_pos + s, "target_pos" + idx);
    two(m.target_vel + s, "target_vel" + idx);
    two(m.actual_pos + s, "actual_pos" + idx);
    two(m.actual_vel + s, "actual_vel" + idx);
  }
  return r;
}

}  // namespace

Expected<DeviceModel> validate(DeviceModel model) {
  const std::size_t want = axis_count(model.kinematics);
  if (model.axes.size() != want)
    return fail(std::string("axes: ") + to_string(model.kinematics) + " needs " + std::to_string(want) +
                " axes, got " + std::to_string(model.axes.size()));
  for (std::size_t i = 0; i < model.axes.size(); ++i) {
    AxisSpec& a = model.axes[i];
    const std::string f = "axes[" + std::to_string(i) + "]";
    if (a.name.empty()) return fail(f + ".name: must not be empty");
    for (std::size_t j = 0; j < i; ++j)
      if (model.axes[j].name == a.name) return fail(f + ".name: '" + a.name + "' is used by another axis");
    const double n = a.axis.norm();
    if (!a.axis.allFinite() || n < 1e-9) return fail(f + ".axis: must be a non-zero vector");
    a.axis /= n;
    if (!a.continuous && !(a.min_rad < a.max_rad)) return fail(f + ": min_deg must be below max_deg");
    if (!(a.max_vel_rad_s > 0.0)) return fail(f + ".max_vel_dps: must be positive");
    if (!(a.max_acc_rad_s2 > 0.0)) return fail(f + ".max_acc_dps2: must be positive");
  }
  // The chain geometry the closed-form kinematics needs (consecutive axes perpendicular).
  if (auto chain = KinematicChain::build(model); !chain) return chain.error();
  if (!(model.rate_hz > 0.0) || model.rate_hz > 10000.0) return fail("rate_hz: must be in (0, 10000]");
  const auto& t = model.transport;
  if (t.unit_id < 1 || t.unit_id > 247) return fail("transport.unit_id: must be 1..247");
  if (t.kind == TransportKind::kModbusRtu) {
    if (t.device.empty()) return fail("transport.device: a serial device path is required for modbus_rtu");
    if (t.parity != 'N' && t.parity != 'E' && t.parity != 'O') return fail("transport.parity: must be N, E or O");
    if (t.data_bits != 7 && t.data_bits != 8) return fail("transport.data_bits: must be 7 or 8");
    if (t.stop_bits != 1 && t.stop_bits != 2) return fail("transport.stop_bits: must be 1 or 2");
    if (t.baud < 300) return fail("transport.baud: must be at least 300");
  }
  auto regs = occupied(model.registers, model.axes.size());
  std::sort(regs.begin(), regs.end());
  for (std::size_t i = 1; i < regs.size(); ++i)
    if (regs[i].first == regs[i - 1].first)
      return fail("registers: " + regs[i - 1].second + " and " + regs[i].second + " share register " +
                  std::to_string(regs[i].first));
  if (regs.back().first > 65535) return fail("registers: the map runs past register 65535");
  return model;
}

}  // namespace qservo
