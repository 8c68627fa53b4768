#include "pelco_d_section.hpp"

#include <cstdio>
#include <utility>

#include "qservo/base/units.hpp"
#include "qservo/config/yaml_fields.hpp"

namespace qservo::host::detail {

std::optional<pelco_d::HeadSettings> parse_pelco_d(const YAML::Node& root, const std::string& file,
                                                   const std::optional<YAML::Node>& section, const DeviceConfig& cfg) {
  const bool pelco = cfg.transport.kind == TransportKind::kPelcoD;
  if (!pelco) {
    if (section)
      fail_at_node(
          *section, file, "pelco_d",
          std::string("the pelco_d section belongs to transport kind pelco_d, not ") + to_string(cfg.transport.kind));
    return std::nullopt;
  }
  if (!section)
    fail_at_node(root, file, "pelco_d",
                 "a Pelco-D head needs a pelco_d section with its directions: pelco_d: {pan_positive: right|left, "
                 "tilt_positive: up|down} (see docs/devices/pelco_d.md)");
  if (cfg.model.kinematics != Kinematics::kPanTilt)
    fail_at_node(std::as_const(root)["kinematics"], file, "kinematics",
                 std::string("a Pelco-D head is a pan-tilt head: kinematics must be pan_tilt, not ") +
                     to_string(cfg.model.kinematics));
  FieldReader r(*section, file, "pelco_d");
  pelco_d::HeadSettings s;
  const std::string pan = r.text("pan_positive");
  if (pan == "right")
    s.pan_positive = pelco_d::PanPositive::kRight;
  else if (pan == "left")
    s.pan_positive = pelco_d::PanPositive::kLeft;
  else
    r.fail_at("pan_positive", "must be right or left (the way the head's pan value grows), got '" + pan + "'");
  const std::string tilt = r.text("tilt_positive");
  if (tilt == "up")
    s.tilt_positive = pelco_d::TiltPositive::kUp;
  else if (tilt == "down")
    s.tilt_positive = pelco_d::TiltPositive::kDown;
  else
    r.fail_at("tilt_positive", "must be up or down (the way the head's tilt value grows), got '" + tilt + "'");
  s.zero_pan_deg = r.number_or("zero_pan_deg", s.zero_pan_deg);
  s.zero_tilt_deg = r.number_or("zero_tilt_deg", s.zero_tilt_deg);
  s.max_speed_dps = r.number_or("max_speed_dps", s.max_speed_dps);
  r.finish();
  auto valid = pelco_d::validate(s);
  if (!valid) r.fail_at(valid.error().field, valid.error().message);
  // The head moves at its own speed: a plan faster than the head could never be followed.
  for (std::size_t i = 0; i < cfg.model.axes.size(); ++i) {
    const double v = cfg.model.axes[i].max_vel_rad_s * kDegPerRad;
    if (v > s.max_speed_dps + 1e-9) {
      char text[200];
      std::snprintf(text, sizeof text, "%g deg/s is above the head's top speed of %g deg/s (pelco_d.max_speed_dps)", v,
                    s.max_speed_dps);
      fail_located(root, file, Error{text, "axes[" + std::to_string(i) + "].max_vel_dps", ErrorKind::kInvalid});
    }
  }
  // Checked before any contact: a rate the line cannot carry would only ever miss replies.
  if (auto rate = pelco_d::check_rate(cfg.transport, cfg.model.rate_hz); !rate) fail_located(root, file, rate.error());
  return *valid;
}

}  // namespace qservo::host::detail
