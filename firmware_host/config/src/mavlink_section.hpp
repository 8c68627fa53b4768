#pragma once
// The device file's `mavlink:` section (docs/devices/mavlink_gimbal.md): read here so
// device_file.cpp only calls it. Internal to the config library.
#include <yaml-cpp/yaml.h>

#include <string>

#include "qservo/device/device_model.hpp"
#include "qservo/protocol/mavlink.hpp"
#include "qservo/protocol/transport.hpp"

namespace qservo::host::detail {

/// Reads `mavlink: {target_system, target_component, system, component, yaw_frame}` (every
/// field optional, defaults from mavlink::GimbalSettings); throws ConfigError located at the
/// field for an unknown key, an id outside 1..255, an unknown yaw frame, or qservod and the
/// gimbal given the same ids.
[[nodiscard]] mavlink::GimbalSettings parse_mavlink(const YAML::Node& node, const std::string& file);

/// The checks that need the rest of the file: the section only with kind mavlink_gimbal;
/// over serial, the rate within the line's limit. `root` locates the findings.
void check_mavlink(const YAML::Node& root, const std::string& file, const TransportSpec& transport,
                   const DeviceModel& model, bool has_section);

}  // namespace qservo::host::detail
