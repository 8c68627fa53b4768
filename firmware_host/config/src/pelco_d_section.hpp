#pragma once
// The `pelco_d:` section of a device file (docs/devices/pelco_d.md): the head's
// directions, zeros and top speed, and the checks a Pelco-D file needs beyond the common ones
// (a pan-tilt model, axes no faster than the head, a rate the line carries). Internal to
// qservo::config (device_file.cpp calls it).
//
// Conventions:
//  - Required for transport kind pelco_d with pan_positive and tilt_positive in it (heads
//    differ, and a wrong guess mirrors every move); zero_pan_deg and zero_tilt_deg default to
//    0, max_speed_dps to pelco_d::kDefaultMaxSpeedDps. Refused for every other kind.
//  - Errors are located ConfigErrors (file:line:column: field: what), thrown.
#include <yaml-cpp/yaml.h>

#include <optional>
#include <string>

#include "qservo/config/device_file.hpp"
#include "qservo/protocol/pelco_d.hpp"

namespace qservo::host::detail {

/// Reads `pelco_d:` (absent: `section` is nullopt) and checks the file's Pelco-D rules against
/// the already parsed model and transport; nullopt for a file of another kind.
[[nodiscard]] std::optional<pelco_d::HeadSettings> parse_pelco_d(const YAML::Node& root, const std::string& file,
                                                                 const std::optional<YAML::Node>& section,
                                                                 const DeviceConfig& cfg);

}  // namespace qservo::host::detail
