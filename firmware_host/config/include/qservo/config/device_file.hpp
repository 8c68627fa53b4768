#pragma once
// The device file (YAML, docs/reference/device-file.md): kinematics, axes with limits, rate, transport and
// register map, the simulated drive's parameters (`sim:`, config/README.md) and the HID jog
// device (`jog:`). Units in the
// file are degrees, degrees per second and per second squared; load_device_file converts to
// radians and validates once, so everything downstream trusts the model.
#include <optional>
#include <string>

#include "qservo/base/expected.hpp"
#include "qservo/device/device_model.hpp"
#include "qservo/jog/jog_settings.hpp"
#include "qservo/protocol/cia402.hpp"
#include "qservo/protocol/mavlink.hpp"
#include "qservo/protocol/pelco_d.hpp"
#include "qservo/protocol/simplebgc.hpp"
#include "qservo/protocol/transport.hpp"
#include "qservo/sim/sim_params.hpp"

namespace qservo::host {

/// Everything a device file describes.
struct DeviceConfig {
  DeviceModel model;
  /// How the device is reached (defaults: kind sim, unit id 1; with cia402 each drive has its
  /// own unit id and this one is unused).
  TransportSpec transport;
  RegisterMap registers;  ///< `generic` unless the file has an inline map (unused with cia402)
  /// `registers: {profile: cia402, ...}`: one CiA 402 drive per axis (unit ids and scales from
  /// the axes' rows), validated with its cycle layout and the line's rate; absent for `generic`.
  std::optional<cia402::Profile> cia402;
  /// `simplebgc: {roll: J, pitch: J, yaw: J, signs: {...}}`: the controller axis to joint
  /// mapping; required with transport kind simplebgc, refused with every other kind.
  std::optional<simplebgc::Mapping> simplebgc;
  /// `mavlink:` (transport kind mavlink_gimbal): the ids and the yaw frame; defaults when the
  /// section is absent from such a file, absent for every other kind.
  std::optional<mavlink::GimbalSettings> mavlink;
  sim::SimParams sim;    ///< the optional `sim:` section (defaults when absent), validated
  jog::JogSettings jog;  ///< the optional `jog:` section (defaults: first SpaceMouse), validated
  /// `pelco_d:` (transport kind pelco_d only, where it is required): the head's directions,
  /// zeros and top speed, validated with the rate and the axes' speeds.
  std::optional<pelco_d::HeadSettings> pelco_d;
  /// `link_timeout_ms`: how long the loop goes on without a valid reply before it declares the
  /// link lost (and holds, when moving) [s]. Default the larger of 100 ms and three periods; for
  /// kind mavlink_gimbal 1 s, the protocol's own silence rule. At least three periods.
  double link_timeout_s = 0.1;
  std::string path;  ///< the file it came from, for messages
};

/// Reads and validates a device file. Errors are `file:line:column: field: what is wrong`.
[[nodiscard]] Expected<DeviceConfig> load_device_file(const std::string& path);
/// The same, from text in memory (`name` stands for the file in messages and `path`).
[[nodiscard]] Expected<DeviceConfig> parse_device_text(const std::string& text, const std::string& name);

}  // namespace qservo::host
