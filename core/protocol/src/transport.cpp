#include "qservo/protocol/transport.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

#include "qservo/protocol/register_codec.hpp"

namespace qservo {

const char* to_string(TransportKind k) noexcept {
  switch (k) {
    case TransportKind::kModbusTcp: return "modbus_tcp";
    case TransportKind::kModbusRtu: return "modbus_rtu";
    case TransportKind::kSim: return "sim";
    case TransportKind::kSimpleBgc: return "simplebgc";
    case TransportKind::kMavlinkGimbal: return "mavlink_gimbal";
    case TransportKind::kPelcoD: return "pelco_d";
  }
  return "?";
}

namespace {

// The rates termios knows (Linux), and so libmodbus; it silently turns any other into 9600.
constexpr std::array<std::uint32_t, 23> kStandardBauds{
    300,    600,    1200,   2400,    4800,    9600,    19200,   38400,   57600,   115200,  230400, 460800,
    500000, 576000, 921600, 1000000, 1152000, 1500000, 2000000, 2500000, 3000000, 3500000, 4000000};

// Every register the map occupies for n axes, with its field name, to detect overlaps.
std::vector<std::pair<int, std::string>> occupied(const RegisterMap& m, std::size_t n) {
  std::vector<std::pair<int, std::string>> r;
  auto one = [&](int a, const char* f) { r.emplace_back(a, f); };
  auto two = [&](int a, const std::string& f) {
    r.emplace_back(a, f);
    r.emplace_back(a + 1, f);
  };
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

std::span<const std::uint32_t> standard_bauds() noexcept { return kStandardBauds; }

bool is_standard_baud(std::uint32_t baud) noexcept {
  return std::find(kStandardBauds.begin(), kStandardBauds.end(), baud) != kStandardBauds.end();
}

bool is_serial(const TransportSpec& t) noexcept {
  switch (t.kind) {
    case TransportKind::kModbusRtu:
    case TransportKind::kSimpleBgc:
    case TransportKind::kPelcoD: return true;
    case TransportKind::kMavlinkGimbal: return !t.udp;
    case TransportKind::kModbusTcp:
    case TransportKind::kSim: return false;
  }
  return false;
}

namespace {

Expected<bool> check_baud(std::uint32_t baud) {
  if (is_standard_baud(baud)) return true;
  std::string list;
  for (const std::uint32_t b : kStandardBauds) list += (list.empty() ? "" : ", ") + std::to_string(b);
  return fail_at("baud", std::to_string(baud) + " is not a standard serial rate (" + list + ")");
}

}  // namespace

Expected<TransportSpec> validate(TransportSpec t) {
  if (t.unit_id < 1 || t.unit_id > 247) return fail_at("unit_id", "must be 1..247");
  if (t.kind == TransportKind::kModbusTcp && t.port == 0) return fail_at("port", "must be 1..65535");
  if (t.kind == TransportKind::kModbusRtu) {
    if (t.device.empty()) return fail_at("device", "a serial device path is required for modbus_rtu");
    if (auto b = check_baud(t.baud); !b) return b.error();
    if (t.parity != 'N' && t.parity != 'E' && t.parity != 'O') return fail_at("parity", "must be N, E or O");
    if (t.data_bits != 7 && t.data_bits != 8) return fail_at("data_bits", "must be 7 or 8");
    if (t.stop_bits != 1 && t.stop_bits != 2) return fail_at("stop_bits", "must be 1 or 2");
  }
  const bool byte_serial = is_serial(t) && t.kind != TransportKind::kModbusRtu;
  if (byte_serial) {
    if (t.device.empty())
      return fail_at("device", std::string("a serial device path is required for ") + to_string(t.kind));
    if (auto b = check_baud(t.baud); !b) return b.error();
    if (t.parity != 'N' || t.data_bits != 8 || t.stop_bits != 1)
      return fail_at("baud", std::string(to_string(t.kind)) + " speaks 8N1 only");
  }
  if (t.kind == TransportKind::kMavlinkGimbal && t.udp && t.port == 0)
    return fail_at("udp", "the port must be 1..65535");
  if (t.kind == TransportKind::kPelcoD && t.address == 0) return fail_at("address", "must be 1..255");
  return t;
}

Expected<RegisterMap> validate(RegisterMap map, std::size_t axes) {
  if (map.axis_stride < 4) return fail_at("axis_stride", "must be at least 4 (two 32-bit values per block)");
  if (!(map.position_units_per_deg > 0.0) || map.position_units_per_deg > 1e6)
    return fail_at("position_units_per_deg", "must be in (0, 1e6] register units per degree");
  if (!(map.velocity_units_per_dps > 0.0) || map.velocity_units_per_dps > 1e6)
    return fail_at("velocity_units_per_dps", "must be in (0, 1e6] register units per degree per second");
  auto regs = occupied(map, axes);
  std::sort(regs.begin(), regs.end());
  for (std::size_t i = 1; i < regs.size(); ++i)
    if (regs[i].first == regs[i - 1].first)
      return fail(regs[i - 1].second + " and " + regs[i].second + " share register " + std::to_string(regs[i].first));
  if (regs.back().first > 65535) return fail("the map runs past register 65535");
  return map;
}

double wire_limit_hz(const RegisterMap& map, std::size_t axes, const TransportSpec& transport) noexcept {
  if (transport.kind != TransportKind::kModbusRtu) return 0.0;
  return codec::wire_limit_hz(map, axes, codec::char_format(transport));
}

Expected<double> check_rate(const RegisterMap& map, std::size_t axes, const TransportSpec& transport, double rate_hz) {
  const double limit = wire_limit_hz(map, axes, transport);
  if (limit <= 0.0 || rate_hz <= limit) return rate_hz;
  char text[200];
  // Rounded down, so the figure given is always a rate the wire carries.
  std::snprintf(text, sizeof text, "%g Hz is above the wire limit of %.1f Hz (%zu axes, %s at %u %u%c%u)", rate_hz,
                std::floor(limit * 10.0) / 10.0, axes, map.fc23 ? "FC23" : "FC16 + FC03", transport.baud,
                static_cast<unsigned>(transport.data_bits), transport.parity,
                static_cast<unsigned>(transport.stop_bits));
  return fail_at("rate_hz", text);
}

}  // namespace qservo
