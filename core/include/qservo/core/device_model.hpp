#pragma once
// What a device is: its kinematic chain, each axis's limits, its control rate, how it is
// reached and where its registers are. Value types only; the device file loader
// (firmware_host) fills them and validate() checks them once.
//
// Conventions:
//  - Axes are listed in chain order, base first. Each axis's unit vector is expressed in the
//    previous link's frame at zero joint angles (for the base axis: the world frame).
//  - The body frame has the boresight on +x and +z up at zero joint angles (INTERFACES.md).
//  - Joint angles are radians internally; files and registers speak degrees and millidegrees.
//  - zero_offset_rad is added to the model's joint angle to get the device's angle:
//    device = model + offset. Limits are in the device's angles (what the motor sees).
//  - A continuous (slip-ring) axis has no travel limits; min/max are ignored for it.
#include <cstdint>
#include <string>
#include <vector>

#include "qservo/core/expected.hpp"
#include "qservo/core/quaternion.hpp"

namespace qservo {

/// Kinematic chain types.
enum class Kinematics : std::uint8_t {
  kPanTilt = 0,  ///< 2 axes: pan about world z, tilt about the panned y
  kGimbal3 = 1,  ///< 3 axes, e.g. yaw-roll-pitch (camera gimbals) or yaw-pitch-roll
  kWrist3 = 2,   ///< 3 axes, e.g. roll-pitch-roll
};
[[nodiscard]] const char* to_string(Kinematics k) noexcept;
/// Axis count a chain type requires.
[[nodiscard]] std::size_t axis_count(Kinematics k) noexcept;

struct AxisSpec {
  std::string name;             ///< used in CSV headers and messages
  Vec3 axis;                    ///< unit rotation axis in the previous link's frame
  double min_rad = 0.0;         ///< travel limit [rad], device angle
  double max_rad = 0.0;         ///< travel limit [rad], device angle
  double max_vel_rad_s = 0.0;   ///< |velocity| limit [rad/s], > 0
  double max_acc_rad_s2 = 0.0;  ///< |acceleration| limit [rad/s²], > 0
  double zero_offset_rad = 0.0; ///< device angle at the model's zero [rad]
  bool continuous = false;      ///< slip ring: no travel limits
};

/// Register word order for 32-bit values.
enum class WordOrder : std::uint8_t {
  kHighFirst = 0,  ///< high word at the lower address (Modbus convention, the default)
  kLowFirst = 1,   ///< low word first
};

/// Register addresses (0-based holding registers) of a device's map. The `generic` map
/// (version 1, INTERFACES.md) is the default; an inline map in the device file may move any
/// field. Per-axis blocks are at base + axis_stride * i.
struct RegisterMap {
  std::string name = "generic";
  std::uint16_t control = 0;
  std::uint16_t heartbeat = 1;
  std::uint16_t target_pos = 2;
  std::uint16_t target_vel = 4;
  std::uint16_t status = 32;
  std::uint16_t fault_code = 33;
  std::uint16_t heartbeat_echo = 34;
  std::uint16_t axis_count = 35;
  std::uint16_t actual_pos = 36;
  std::uint16_t actual_vel = 38;
  std::uint16_t axis_stride = 4;
  std::uint16_t watchdog_ms = 64;
  std::uint16_t map_version = 65;
  WordOrder word_order = WordOrder::kHighFirst;
};

/// How the host reaches the device.
enum class TransportKind : std::uint8_t {
  kModbusTcp = 0,  ///< host:port
  kModbusRtu = 1,  ///< serial device at baud/parity/data/stop bits
  kSim = 2,        ///< in-process simulated device
};
[[nodiscard]] const char* to_string(TransportKind k) noexcept;

struct TransportSpec {
  TransportKind kind = TransportKind::kSim;
  std::string host = "127.0.0.1";  ///< TCP
  std::uint16_t port = 1502;       ///< TCP
  std::string device;              ///< RTU: serial device path
  std::uint32_t baud = 115200;     ///< RTU
  char parity = 'N';               ///< RTU: 'N', 'E' or 'O'
  std::uint8_t data_bits = 8;      ///< RTU: 7 or 8
  std::uint8_t stop_bits = 1;      ///< RTU: 1 or 2
  std::uint8_t unit_id = 1;        ///< Modbus unit (slave) id, 1..247
};

struct DeviceModel {
  std::string name;
  Kinematics kinematics = Kinematics::kPanTilt;
  std::vector<AxisSpec> axes;  ///< chain order, base first
  double rate_hz = 100.0;      ///< control rate [Hz]
  TransportSpec transport;
  RegisterMap registers;
};

/// Checks the invariants every later stage trusts: axis count matches the kinematics, unit
/// axes (normalises them), min < max, positive velocity and acceleration limits, a positive
/// rate, a register map whose blocks do not overlap. The error names the field.
[[nodiscard]] Expected<DeviceModel> validate(DeviceModel model);

}  // namespace qservo
