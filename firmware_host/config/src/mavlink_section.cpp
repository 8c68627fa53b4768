#include "mavlink_section.hpp"

#include <cmath>
#include <cstdio>
#include <utility>

#include "qservo/config/yaml_fields.hpp"

namespace qservo::host::detail {
namespace {

std::uint8_t id_field(FieldReader& r, const std::string& key, std::uint8_t fallback) {
  const long long v = r.integer_or(key, fallback);
  // 0 is MAVLink's broadcast address: neither a sender's id nor one gimbal's.
  if (v < 1 || v > 255) r.fail_at(key, "must be 1..255 (a MAVLink id; 0 is the broadcast address)");
  return static_cast<std::uint8_t>(v);
}

}  // namespace

mavlink::GimbalSettings parse_mavlink(const YAML::Node& node, const std::string& file) {
  FieldReader r(node, file, "mavlink");
  if (!node.IsMap()) r.fail_here("expected a mapping {target_system, target_component, system, component, yaw_frame}");
  mavlink::GimbalSettings s;
  s.target_system = id_field(r, "target_system", s.target_system);
  s.target_component = id_field(r, "target_component", s.target_component);
  s.system = id_field(r, "system", s.system);
  s.component = id_field(r, "component", s.component);
  const std::string yaw = r.text_or("yaw_frame", mavlink::to_string(s.yaw_frame));
  if (yaw == "vehicle")
    s.yaw_frame = mavlink::YawFrame::kVehicle;
  else if (yaw == "earth")
    s.yaw_frame = mavlink::YawFrame::kEarth;
  else
    r.fail_at("yaw_frame", "unknown yaw frame '" + yaw + "' (known: vehicle, earth)");
  r.finish();
  auto valid = mavlink::validate(s);
  if (!valid) r.fail_at(valid.error().field, valid.error().message);
  return *valid;
}

void check_mavlink(const YAML::Node& root, const std::string& file, const TransportSpec& transport,
                   const DeviceModel& model, bool has_section) {
  if (has_section && transport.kind != TransportKind::kMavlinkGimbal)
    fail_at_node(
        std::as_const(root)["mavlink"], file, "mavlink",
        std::string("a mavlink: section belongs to transport kind mavlink_gimbal, not ") + to_string(transport.kind));
  if (transport.kind != TransportKind::kMavlinkGimbal || transport.udp) return;
  const double limit = mavlink::wire_limit_hz(transport.baud);
  if (model.rate_hz <= limit) return;
  char text[200];
  // Rounded down, so the figure given is a rate the line carries.
  std::snprintf(text, sizeof text,
                "%g Hz is above the wire limit of %.1f Hz (one GIMBAL_DEVICE_ATTITUDE_STATUS back per cycle, %u "
                "baud 8N1)",
                model.rate_hz, std::floor(limit * 10.0) / 10.0, transport.baud);
  fail_located(root, file, fail_at("rate_hz", text));
}

}  // namespace qservo::host::detail
