#pragma once
// The device file's `simplebgc:` section (docs/devices/simplebgc.md): which joint each
// controller axis drives and its sign. Internal to the loader (device_file.cpp calls it).
#include <yaml-cpp/yaml.h>

#include <string>

#include "qservo/device/device_model.hpp"
#include "qservo/protocol/simplebgc.hpp"

namespace qservo::host {

/// Reads and validates `simplebgc: {roll: J, pitch: J, yaw: J, signs: {roll: ±1, ...}}` against
/// the model (joint names that exist, each mapped once, signs ±1, no continuous joint, travel
/// and speed the protocol holds). Throws a located ConfigError naming the field.
[[nodiscard]] simplebgc::Mapping parse_simplebgc(const YAML::Node& root, const YAML::Node& node,
                                                 const std::string& file, const DeviceModel& model);

}  // namespace qservo::host
