#pragma once
// BaseCam SimpleBGC serial API (protocol v2): the frame, its CRC, an incremental parser, the
// payloads qservo speaks (BOARD_INFO, MOTORS_ON/OFF, CMD_CONTROL in MODE_SPEED_ANGLE,
// CMD_GET_ANGLES, CMD_CONFIRM, CMD_ERROR), the controller-axis to joint mapping of a device
// file's `simplebgc:` section and the wire budget of one cycle. Pure: no I/O, no clock; shared
// by the driver (drivers/) and the simulated controller (sim/). docs/devices/simplebgc.md.
//
// Conventions (facts from BaseCam's serial API, basecamelectronics/sbgc32-serial-api:
// serialAPI/core/core.h and lowLayer.c, modules/gimbalControl/gimbalControl.h,
// modules/realtime/realtime.h, modules/service/service.h):
//  - Frame: '$' (0x24), command id, payload size, header checksum (id + size) mod 256, payload
//    (0..255 bytes), CRC16 over id, size, header checksum and payload, low byte first. A header
//    whose checksum is wrong, or whose id is 0, is not a frame.
//  - CRC16: polynomial 0x8005, initial 0, each byte taken least significant bit first, the
//    register not reflected at the end, no final XOR ("123456789" -> 0xBCDD).
//  - Multi-byte fields are little endian. Controller axes are ordered ROLL, PITCH, YAW.
//  - Angles: int16 in units of 360/16384 degree (0.02197265625°, so ±720° fit); speeds: int16
//    in 0.1220740379 °/s, or 0.001 °/s when the axis's mode byte has CONTROL_FLAG_HIGH_RES_SPEED
//    (bit 7). The mode byte is the mode in bits 0..3 and flags in bits 4..7, one per axis.
//  - Id 67 is CMD_CONTROL from the host and CMD_CONFIRM from the controller: the direction
//    tells them apart. CMD_CONFIRM and CMD_ERROR start with the id of the command they answer.
//  - Mapping: controller angle = sign × joint angle (device angle, zero offset included), per
//    controller axis; qservo's joint convention holds (positive pitch points the camera down),
//    so the sign says whether the controller counts that axis the other way.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "qservo/base/expected.hpp"
#include "qservo/device/device_model.hpp"
#include "qservo/protocol/transport.hpp"

namespace qservo::simplebgc {

// ---- Command ids (core.h) ----
inline constexpr std::uint8_t kCmdControl = 67;        ///< host -> controller: CMD_CONTROL
inline constexpr std::uint8_t kCmdConfirm = 67;        ///< controller -> host: CMD_CONFIRM
inline constexpr std::uint8_t kCmdGetAngles = 73;      ///< request and reply
inline constexpr std::uint8_t kCmdMotorsOn = 77;       ///< no payload; confirmed
inline constexpr std::uint8_t kCmdBoardInfo = 86;      ///< request (2 bytes) and reply (18 bytes)
inline constexpr std::uint8_t kCmdControlConfig = 90;  ///< not sent by qservo (confirmations stay on)
inline constexpr std::uint8_t kCmdMotorsOff = 109;     ///< 1 byte: mode; confirmed
inline constexpr std::uint8_t kCmdError = 255;         ///< controller -> host: the command failed

// ---- Framing ----
inline constexpr std::uint8_t kStart = 0x24;  ///< '$': protocol v2 ('>' is v1, not spoken)
inline constexpr std::size_t kHeaderBytes = 4;
inline constexpr std::size_t kCrcBytes = 2;
inline constexpr std::size_t kMaxPayload = 255;
inline constexpr std::size_t kMaxFrame = kHeaderBytes + kMaxPayload + kCrcBytes;
/// Bytes on the wire of a frame with `payload` bytes.
[[nodiscard]] constexpr std::size_t frame_bytes(std::size_t payload) noexcept {
  return kHeaderBytes + payload + kCrcBytes;
}

/// The protocol's CRC16 (see the conventions).
[[nodiscard]] std::uint16_t crc16(std::span<const std::uint8_t> bytes) noexcept;

/// Writes the frame of `cmd` with `payload` into `out` and returns its size, or 0 when the
/// payload is over 255 bytes or `out` is too small.
[[nodiscard]] std::size_t encode_frame(std::uint8_t cmd, std::span<const std::uint8_t> payload,
                                       std::span<std::uint8_t> out) noexcept;

/// One received frame.
struct Frame {
  std::uint8_t cmd = 0;
  std::uint8_t size = 0;
  std::array<std::uint8_t, kMaxPayload> payload{};
  [[nodiscard]] std::span<const std::uint8_t> data() const noexcept { return {payload.data(), size}; }
};

/// An incremental frame parser: bytes in any chunks, frames out. Between frames it skips
/// whatever is not a '$'; a candidate whose header checksum or CRC is wrong is dropped from its
/// '$' only, and the bytes after it are searched again, so a real frame that began inside the
/// garbage is still found. Holds at most one frame's bytes; noexcept and allocation-free.
class Parser {
 public:
  /// Takes one byte; call next() until it returns false afterwards.
  void push(std::uint8_t b) noexcept;
  /// The next valid frame among the bytes pushed, if one is complete.
  [[nodiscard]] bool next(Frame& out) noexcept;
  /// Pushes every byte and hands each frame to `on_frame`.
  template <typename OnFrame>
  void feed(std::span<const std::uint8_t> bytes, OnFrame&& on_frame) {
    for (const std::uint8_t b : bytes) {
      push(b);
      while (next(frame_)) on_frame(static_cast<const Frame&>(frame_));
    }
  }
  /// Forgets a partial frame (after a timeout, so its tail is not joined to a new reply).
  void reset() noexcept { len_ = 0; }

  [[nodiscard]] std::uint64_t bad_headers() const noexcept { return bad_headers_; }
  [[nodiscard]] std::uint64_t bad_crcs() const noexcept { return bad_crcs_; }
  [[nodiscard]] std::uint64_t skipped_bytes() const noexcept { return skipped_; }

 private:
  void drop(std::size_t n) noexcept;
  std::array<std::uint8_t, kMaxFrame> buf_{};
  std::size_t len_ = 0;
  Frame frame_{};
  std::uint64_t bad_headers_ = 0;
  std::uint64_t bad_crcs_ = 0;
  std::uint64_t skipped_ = 0;
};

// ---- Units ----
inline constexpr double kDegPerAngleUnit = 360.0 / 16384.0;         ///< 0.02197265625 °
inline constexpr double kDpsPerSpeedUnit = 0.1220740379;            ///< °/s
inline constexpr double kDpsPerHighResSpeedUnit = 0.001;            ///< °/s with kFlagHighResSpeed
inline constexpr double kMaxAngleDeg = 32767.0 * kDegPerAngleUnit;  ///< what an int16 angle holds (±719.98°)
inline constexpr double kMaxSpeedDps = 32767.0 * kDpsPerSpeedUnit;  ///< 4000 °/s

// ---- Controller axes ----
enum class Axis : std::uint8_t { kRoll = 0, kPitch = 1, kYaw = 2 };
inline constexpr std::size_t kAxes = 3;
[[nodiscard]] const char* to_string(Axis a) noexcept;

// ---- CMD_CONTROL (67) ----
enum class Mode : std::uint8_t {
  kNoControl = 0,   ///< back to the controller's own inputs
  kSpeed = 1,       ///< the speed only
  kAngle = 2,       ///< to the angle at a speed the controller chooses
  kSpeedAngle = 3,  ///< the given speed, the accumulated angle error corrected: qservo's mode
};
inline constexpr std::uint8_t kModeMask = 0x0F;
inline constexpr std::uint8_t kFlagHighResSpeed = 0x80;  ///< CONTROL_FLAG_HIGH_RES_SPEED (bit 7)
inline constexpr std::size_t kControlPayload = 15;       ///< 3 mode bytes + 3 × (speed, angle)

struct AxisControl {
  std::uint8_t mode = static_cast<std::uint8_t>(Mode::kSpeedAngle);  ///< mode | flags
  std::int16_t speed = 0;                                            ///< in the unit the mode's flag selects
  std::int16_t angle = 0;                                            ///< [360/16384 °]
};
struct Control {
  std::array<AxisControl, kAxes> axis{};  ///< ROLL, PITCH, YAW
};
void encode(const Control& c, std::span<std::uint8_t, kControlPayload> out) noexcept;
[[nodiscard]] Expected<Control> decode_control(std::span<const std::uint8_t> payload);
/// One axis in MODE_SPEED_ANGLE from degrees and degrees per second: the high-resolution unit
/// when the speed fits it, else the standard one. False, with `out` untouched, when the angle
/// or the speed does not fit an int16 (or is not finite).
[[nodiscard]] bool speed_angle(double angle_deg, double speed_dps, AxisControl& out) noexcept;
/// An axis's speed in °/s, whichever unit its flag selects.
[[nodiscard]] double speed_dps(const AxisControl& a) noexcept;

// ---- CMD_GET_ANGLES (73) reply ----
inline constexpr std::size_t kAnglesPayload = 18;
struct AxisAngles {
  std::int16_t imu_angle = 0;     ///< the camera's measured angle [360/16384 °]
  std::int16_t target_angle = 0;  ///< [360/16384 °]
  std::int16_t target_speed = 0;  ///< [0.1220740379 °/s]
};
struct Angles {
  std::array<AxisAngles, kAxes> axis{};
};
void encode(const Angles& a, std::span<std::uint8_t, kAnglesPayload> out) noexcept;
[[nodiscard]] Expected<Angles> decode_angles(std::span<const std::uint8_t> payload);

// ---- CMD_BOARD_INFO (86) ----
inline constexpr std::size_t kBoardInfoRequestPayload = 2;  ///< CFG, 0 on a wired UART or USB
inline constexpr std::size_t kBoardInfoPayload = 18;
/// STATE_FLAGS1 bits (highLayer.h, sbgcStateFlag_t).
inline constexpr std::uint8_t kStateDebugMode = 0x01;
inline constexpr std::uint8_t kStateFrameInverted = 0x02;
inline constexpr std::uint8_t kStateInitStep1Done = 0x04;
inline constexpr std::uint8_t kStateInitStep2Done = 0x08;
inline constexpr std::uint8_t kStateStartupAutoRoutineDone = 0x10;
struct BoardInfo {
  std::uint8_t board_version = 0;      ///< × 10 (30: 3.0)
  std::uint16_t firmware_version = 0;  ///< decimal digits X.XX.X (2730: 2.73b0)
  std::uint8_t state_flags = 0;        ///< kState* bits
  std::uint16_t board_features = 0;
  std::uint8_t connection_flag = 0;  ///< 1: connected over USB
  std::uint32_t firmware_extra_id = 0;
  std::uint16_t board_features_ext = 0;
};
void encode(const BoardInfo& b, std::span<std::uint8_t, kBoardInfoPayload> out) noexcept;
/// Needs the first 4 bytes (versions and state); older firmware's shorter replies leave the
/// rest 0.
[[nodiscard]] Expected<BoardInfo> decode_board_info(std::span<const std::uint8_t> payload);
/// "2.73b0" (firmware), into `out`; returns out.data().
const char* firmware_text(std::uint16_t version, std::span<char, 16> out) noexcept;
/// "3.0" (board), into `out`.
const char* board_text(std::uint8_t version, std::span<char, 16> out) noexcept;

// ---- CMD_MOTORS_OFF (109) ----
enum class MotorsOff : std::uint8_t { kNormal = 0, kBrake = 1, kSafeStop = 2 };

// ---- CMD_CONFIRM (67 from the controller) and CMD_ERROR (255) ----
struct Confirm {
  std::uint8_t cmd = 0;    ///< the command confirmed
  std::uint16_t data = 0;  ///< 0, 1 or 2 bytes of command-specific data
};
[[nodiscard]] Expected<Confirm> decode_confirm(std::span<const std::uint8_t> payload);
/// Error codes (highLayer.h, sbgcErrorCode_t).
enum class ErrorCode : std::uint8_t {
  kNone = 0,
  kCmdSize = 1,      ///< the payload size is wrong for the command
  kWrongParams = 2,  ///< a parameter is out of range
  kCrypto = 4,
  kUnknownCommand = 6,
  kWrongState = 8,  ///< the controller cannot do it in its present state
  kNotSupported = 9,
  kOperationFailed = 10,  ///< tried and failed (the simulator's answer to a drive fault)
  kTemporary = 11,
};
[[nodiscard]] const char* to_string(ErrorCode e) noexcept;
inline constexpr std::size_t kErrorPayload = 6;  ///< command id, code, 4 bytes of data
struct ErrorReply {
  std::uint8_t cmd = 0;   ///< the command that failed
  std::uint8_t code = 0;  ///< ErrorCode value (other values are passed on as they are)
  std::array<std::uint8_t, 4> data{};
};
void encode(const ErrorReply& e, std::span<std::uint8_t, kErrorPayload> out) noexcept;
[[nodiscard]] Expected<ErrorReply> decode_error(std::span<const std::uint8_t> payload);

// ---- The device file's mapping ----
/// Which joint each controller axis drives, and its sign.
struct Mapping {
  std::array<std::size_t, kAxes> joint{0, 1, 2};  ///< joint (axis index of the device file) per controller axis
  std::array<int, kAxes> sign{1, 1, 1};           ///< +1 or -1 per controller axis
};
/// Checks a mapping against the model: three joints, each mapped once, signs ±1, no
/// continuous joint (the controller's int16 angle covers ±720°, not endless turns), every
/// joint's travel within ±720° and its velocity limit within 4000 °/s. Fields are relative
/// to `simplebgc` ("signs.pitch", "yaw"), or the axis ("axes[0].continuous").
[[nodiscard]] Expected<Mapping> validate(const Mapping& m, const DeviceModel& model);

/// Joint angles and velocities [rad, rad/s, device angles] to one CMD_CONTROL; false (nothing
/// encoded) when a value does not fit the protocol.
[[nodiscard]] bool to_control(const Mapping& m, std::span<const double> joint_rad, std::span<const double> joint_rad_s,
                              Control& out) noexcept;
/// A GET_ANGLES reply to joint angles [rad] (the measured IMU angles) and velocities [rad/s]
/// (the controller's target speeds: it reports no measured speed).
void to_joints(const Mapping& m, const Angles& a, std::span<double> joint_rad, std::span<double> joint_rad_s) noexcept;
/// The inverse of to_control for the simulated controller: joint targets from a CMD_CONTROL.
void control_to_joints(const Mapping& m, const Control& c, std::span<double> joint_rad,
                       std::span<double> joint_rad_s) noexcept;
/// Joint angles [rad] to a GET_ANGLES reply (the simulated controller), each angle rounded to
/// the protocol's step.
void joints_to_angles(const Mapping& m, std::span<const double> joint_rad, std::span<const double> joint_rad_s,
                      Angles& out) noexcept;

// ---- The wire budget ----
/// What one controller may take between a request's end and its answer's start [s]: its serial
/// handling runs in its main loop; operating systems and USB adapters add to it.
inline constexpr double kTurnaroundS = 1.0e-3;
/// One steady cycle: CMD_CONTROL and its CMD_CONFIRM, CMD_GET_ANGLES and its reply.
struct WireCycle {
  std::size_t request_bytes = 0;
  std::size_t reply_bytes = 0;
  double time_s = 0.0;  ///< all bytes at 10 bits each, plus kTurnaroundS per request
};
[[nodiscard]] WireCycle cycle(std::uint32_t baud) noexcept;
/// The highest rate the line carries [Hz]; 0 when the transport is not simplebgc.
[[nodiscard]] double wire_limit_hz(const TransportSpec& transport) noexcept;
/// The rate if the wire carries it, else an error on "rate_hz" that gives the limit.
[[nodiscard]] Expected<double> check_rate(const TransportSpec& transport, double rate_hz);

}  // namespace qservo::simplebgc
