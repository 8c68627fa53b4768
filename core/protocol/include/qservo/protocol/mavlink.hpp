#pragma once
// MAVLink 2 for gimbal devices (Gimbal Protocol v2): the frame, its CRC, an incremental parser,
// the six messages qservo's driver and simulated gimbal exchange, the FLU <-> FRD conversion
// and the device file's `mavlink:` settings. Pure: no I/O, no clock.
//
// Facts, each from MAVLink's published definitions (mavlink/mavlink
// message_definitions/v1.0/minimal.xml and common.xml; the serialization guide,
// mavlink.io/en/guide/serialization.html):
//  - Frame: 0xFD, len, incompat_flags, compat_flags, seq, sysid, compid, msgid (24 bits, low
//    byte first), payload[len], checksum (low byte first), then a 13-byte signature when
//    incompat_flags has MAVLINK_IFLAG_SIGNED (0x01). Multi-byte fields are little endian.
//  - Checksum: CRC-16/MCRF4XX (poly 0x1021 reflected, init 0xFFFF, no final XOR) over every
//    byte after the 0xFD up to the payload's end, then the message's CRC_EXTRA byte.
//  - CRC_EXTRA: the same CRC over "NAME " then, for each base field in wire order, "type name "
//    and for an array its length as one byte; the low byte XOR the high byte. Extension
//    fields do not count.
//  - Payload: base fields sorted by their element size, largest first (stable), then the
//    extension fields in the XML's order. On send trailing zero bytes are cut (the first byte
//    always stays, as MAVLink's C library does); on receive a short payload is zero-extended.
//  - MAVLink 1 frames (0xFE, len, seq, sysid, compid, msgid, payload, checksum) are skipped.
//
// Parser conventions: bytes come in any chunks; a frame is reported once whole and checked.
// Whatever fails (bad checksum, unknown message, unknown incompat flag, a signed frame this
// code cannot verify: it holds no key) is reported and the parser resynchronises on the next
// start byte after the failed one, so a frame hidden behind garbage is still found.
//
// Frames (qservo FLU, MAVLink FRD): qservo's world and body are x forward, y left, z up;
// MAVLink's vehicle frame and the gimbal's body are x forward, y right, z down. The two differ
// by a half turn about x, so a rotation q = (w, x, y, z) in FLU is (w, x, -y, -z) in FRD and a
// vector (x, y, z) is (x, -y, -z). A camera pointing up: qservo pitch negative (positive points
// down, config/devices/gimbal3.yaml), MAVLink pitch positive.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "qservo/base/expected.hpp"
#include "qservo/device/device_model.hpp"
#include "qservo/rotation/quaternion.hpp"

namespace qservo::mavlink {

// ---- Framing ----
inline constexpr std::uint8_t kStx2 = 0xFD;      ///< MAVLink 2 start byte
inline constexpr std::uint8_t kStx1 = 0xFE;      ///< MAVLink 1 start byte (skipped)
inline constexpr std::size_t kHeaderBytes = 10;  ///< STX through msgid
inline constexpr std::size_t kChecksumBytes = 2;
inline constexpr std::size_t kSignatureBytes = 13;
inline constexpr std::size_t kMaxPayload = 255;
inline constexpr std::size_t kMaxFrame = kHeaderBytes + kMaxPayload + kChecksumBytes + kSignatureBytes;  // 280
inline constexpr std::uint8_t kIflagSigned = 0x01;  ///< incompat flag: a signature follows
inline constexpr std::uint8_t kMavlinkVersion = 3;  ///< HEARTBEAT.mavlink_version (MAVLink 2 libraries send 3)

// ---- Message ids and CRC_EXTRA (common.xml, minimal.xml) ----
enum class MsgId : std::uint32_t {
  kHeartbeat = 0,
  kCommandLong = 76,
  kCommandAck = 77,
  kGimbalDeviceInformation = 283,
  kGimbalDeviceSetAttitude = 284,
  kGimbalDeviceAttitudeStatus = 285,
};
[[nodiscard]] constexpr std::uint32_t id(MsgId m) noexcept { return static_cast<std::uint32_t>(m); }

/// What this code knows of a message: its CRC_EXTRA and its payload length with extensions.
struct MessageInfo {
  MsgId id;
  const char* name;
  std::uint8_t crc_extra;
  std::uint8_t base_length;  ///< without extension fields
  std::uint8_t length;       ///< with them
};
/// The six messages, in id order.
[[nodiscard]] std::span<const MessageInfo> messages() noexcept;
/// The message with this id, or nullptr when this code does not know it.
[[nodiscard]] const MessageInfo* find(std::uint32_t msgid) noexcept;

// ---- Enums (values from the XML) ----
/// MAV_TYPE: what a component is.
enum class MavType : std::uint8_t {
  kGcs = 6,                 ///< MAV_TYPE_GCS: an operator control unit (what qservod is to the gimbal)
  kOnboardController = 18,  ///< MAV_TYPE_ONBOARD_CONTROLLER: a companion computer
  kGimbal = 26,             ///< MAV_TYPE_GIMBAL
};
/// MAV_AUTOPILOT_INVALID: not a flight controller (every component but the autopilot).
inline constexpr std::uint8_t kAutopilotInvalid = 8;
/// MAV_STATE values a heartbeat sends.
enum class MavState : std::uint8_t {
  kStandby = 3,  ///< MAV_STATE_STANDBY
  kActive = 4,   ///< MAV_STATE_ACTIVE
};
/// MAV_CMD values used here.
enum class MavCmd : std::uint16_t {
  kSetMessageInterval = 511,  ///< param1 message id, param2 interval [µs] (-1 off, 0 default)
  kRequestMessage = 512,      ///< param1 message id
};
/// MAV_RESULT.
enum class MavResult : std::uint8_t {
  kAccepted = 0,
  kTemporarilyRejected = 1,
  kDenied = 2,
  kUnsupported = 3,
  kFailed = 4,
  kInProgress = 5,
  kCancelled = 6,
};
[[nodiscard]] const char* to_string(MavResult r) noexcept;
/// MAV_COMPONENT ids the defaults use.
inline constexpr std::uint8_t kCompIdGimbal = 154;           ///< MAV_COMP_ID_GIMBAL
inline constexpr std::uint8_t kCompIdOnboardComputer = 191;  ///< MAV_COMP_ID_ONBOARD_COMPUTER

/// GIMBAL_DEVICE_FLAGS (SET_ATTITUDE and ATTITUDE_STATUS .flags).
namespace device_flags {
inline constexpr std::uint16_t kRetract = 1;
inline constexpr std::uint16_t kNeutral = 2;
inline constexpr std::uint16_t kRollLock = 4;
inline constexpr std::uint16_t kPitchLock = 8;
inline constexpr std::uint16_t kYawLock = 16;
inline constexpr std::uint16_t kYawInVehicleFrame = 32;
inline constexpr std::uint16_t kYawInEarthFrame = 64;
inline constexpr std::uint16_t kAcceptsYawInEarthFrame = 128;
}  // namespace device_flags

/// GIMBAL_DEVICE_CAP_FLAGS (INFORMATION.cap_flags).
namespace cap_flags {
inline constexpr std::uint32_t kHasRetract = 1;
inline constexpr std::uint32_t kHasNeutral = 2;
inline constexpr std::uint32_t kHasRollAxis = 4;
inline constexpr std::uint32_t kHasRollFollow = 8;
inline constexpr std::uint32_t kHasRollLock = 16;
inline constexpr std::uint32_t kHasPitchAxis = 32;
inline constexpr std::uint32_t kHasPitchFollow = 64;
inline constexpr std::uint32_t kHasPitchLock = 128;
inline constexpr std::uint32_t kHasYawAxis = 256;
inline constexpr std::uint32_t kHasYawFollow = 512;
inline constexpr std::uint32_t kHasYawLock = 1024;
inline constexpr std::uint32_t kSupportsInfiniteYaw = 2048;
inline constexpr std::uint32_t kSupportsYawInEarthFrame = 4096;
inline constexpr std::uint32_t kHasRcInputs = 8192;
}  // namespace cap_flags
/// "roll axis, pitch axis, ..." for the cap flags set, written into `out` (NUL-terminated,
/// truncated to fit); returns `out.data()`.
const char* describe_caps(std::uint32_t caps, std::span<char> out) noexcept;

/// GIMBAL_DEVICE_ERROR_FLAGS (ATTITUDE_STATUS.failure_flags).
namespace error_flags {
inline constexpr std::uint32_t kAtRollLimit = 1;
inline constexpr std::uint32_t kAtPitchLimit = 2;
inline constexpr std::uint32_t kAtYawLimit = 4;
inline constexpr std::uint32_t kEncoderError = 8;
inline constexpr std::uint32_t kPowerError = 16;
inline constexpr std::uint32_t kMotorError = 32;
inline constexpr std::uint32_t kSoftwareError = 64;
inline constexpr std::uint32_t kCommsError = 128;
inline constexpr std::uint32_t kCalibrationRunning = 256;
inline constexpr std::uint32_t kNoManager = 512;
/// The failures qservo treats as a fault that holds (docs/devices/mavlink_gimbal.md).
inline constexpr std::uint32_t kFaults = kEncoderError | kPowerError | kMotorError | kSoftwareError | kCommsError;
inline constexpr std::uint32_t kAtLimit = kAtRollLimit | kAtPitchLimit | kAtYawLimit;
}  // namespace error_flags
/// The name of the first fault flag set ("motor error"), or nullptr.
[[nodiscard]] const char* first_fault(std::uint32_t failure_flags) noexcept;

// ---- CRC ----
/// CRC-16/MCRF4XX of `bytes`, continuing from `crc` (0xFFFF to start).
[[nodiscard]] std::uint16_t crc16(std::span<const std::uint8_t> bytes, std::uint16_t crc = 0xFFFF) noexcept;
[[nodiscard]] std::uint16_t crc16(std::uint8_t byte, std::uint16_t crc) noexcept;

// ---- Frames ----
/// One decoded frame; the payload is zero-extended to kMaxPayload whatever arrived.
struct Frame {
  std::uint8_t incompat_flags = 0;
  std::uint8_t compat_flags = 0;
  std::uint8_t seq = 0;
  std::uint8_t sysid = 0;
  std::uint8_t compid = 0;
  std::uint32_t msgid = 0;
  std::uint8_t len = 0;  ///< as received (after the sender's truncation)
  std::array<std::uint8_t, kMaxPayload> payload{};
};

/// Who sends: the sender's ids and its sequence counter (incremented per frame).
struct Sender {
  std::uint8_t sysid = 1;
  std::uint8_t compid = kCompIdOnboardComputer;
  std::uint8_t seq = 0;
};

/// Writes one unsigned MAVLink 2 frame of message `msgid` carrying `payload` (its full
/// length; trailing zeros are cut) into `out` and returns its length, or 0 when the message
/// is unknown (no CRC_EXTRA) or `out` is too small. Increments the sender's seq.
[[nodiscard]] std::size_t encode(Sender& sender, std::uint32_t msgid, std::span<const std::uint8_t> payload,
                                 std::span<std::uint8_t> out) noexcept;

/// What the parser made of the bytes so far.
enum class ParseEvent : std::uint8_t {
  kNone = 0,            ///< nothing complete yet
  kFrame = 1,           ///< a good frame: frame() has it
  kBadChecksum = 2,     ///< a frame whose checksum did not match: dropped
  kUnknownMessage = 3,  ///< a message id without a known CRC_EXTRA: cannot be checked, dropped
  kSigned = 4,          ///< a signed frame: its signature cannot be checked here, dropped
  kBadFlags = 5,        ///< an incompat flag this code does not know: dropped (its length is unknown)
  kMavlink1 = 6,        ///< a MAVLink 1 frame: skipped
};
[[nodiscard]] const char* to_string(ParseEvent e) noexcept;

/// Incremental parser. noexcept and allocation-free.
class Parser {
 public:
  /// Feeds one byte; returns the event it completes (kFrame at most once per byte, with the
  /// frame valid until the next call).
  ParseEvent push(std::uint8_t byte) noexcept;
  /// Scans what is still buffered after an event (a failed candidate may hide a whole frame
  /// behind it); kNone when nothing more is complete. Call it until kNone after each event.
  ParseEvent next() noexcept;
  /// Feeds bytes and calls on_frame(const Frame&) for each good frame; every other event is
  /// counted (counts()).
  template <typename OnFrame>
  void feed(std::span<const std::uint8_t> bytes, OnFrame&& on_frame) {
    for (const std::uint8_t b : bytes)
      for (ParseEvent e = push(b); e != ParseEvent::kNone; e = next())
        if (e == ParseEvent::kFrame) on_frame(frame_);
  }
  [[nodiscard]] const Frame& frame() const noexcept { return frame_; }
  /// Forgets any partial frame.
  void reset() noexcept { size_ = 0; }

  /// Counters since construction.
  struct Counts {
    std::uint32_t frames = 0;
    std::uint32_t bad_checksum = 0;
    std::uint32_t unknown = 0;
    std::uint32_t signed_frames = 0;
    std::uint32_t bad_flags = 0;
    std::uint32_t mavlink1 = 0;
    std::uint32_t skipped_bytes = 0;  ///< bytes outside any frame
  };
  [[nodiscard]] const Counts& counts() const noexcept { return counts_; }

 private:
  /// Checks whether the buffered bytes start a complete frame; returns its event (kNone while
  /// incomplete). On failure the buffer is shifted to the next start byte.
  ParseEvent scan() noexcept;
  void resync() noexcept;
  void drop_frame(std::size_t length) noexcept;

  std::array<std::uint8_t, kMaxFrame> buffer_{};
  std::size_t size_ = 0;
  Frame frame_{};
  Counts counts_{};
};

// ---- Messages (fields in the XML's units; see common.xml for each field's meaning) ----
struct Heartbeat {
  std::uint8_t type = 0;  ///< MavType
  std::uint8_t autopilot = kAutopilotInvalid;
  std::uint8_t base_mode = 0;
  std::uint32_t custom_mode = 0;
  std::uint8_t system_status = 0;  ///< MavState
  std::uint8_t mavlink_version = kMavlinkVersion;
};
struct CommandLong {
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  std::uint16_t command = 0;  ///< MavCmd
  std::uint8_t confirmation = 0;
  std::array<float, 7> param{};  ///< param1..param7
};
struct CommandAck {
  std::uint16_t command = 0;
  std::uint8_t result = 0;  ///< MavResult
  std::uint8_t progress = 0;
  std::int32_t result_param2 = 0;
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
};
struct GimbalDeviceInformation {
  std::uint32_t time_boot_ms = 0;
  std::array<char, 32> vendor_name{};  ///< not NUL-terminated when all 32 are used
  std::array<char, 32> model_name{};
  std::array<char, 32> custom_name{};
  std::uint32_t firmware_version = 0;  ///< (dev << 24) | (patch << 16) | (minor << 8) | major
  std::uint32_t hardware_version = 0;
  std::uint64_t uid = 0;
  std::uint16_t cap_flags = 0;
  std::uint16_t custom_cap_flags = 0;
  float roll_min = 0, roll_max = 0;    ///< [rad] positive rolling right; NaN unknown
  float pitch_min = 0, pitch_max = 0;  ///< [rad] positive up
  float yaw_min = 0, yaw_max = 0;      ///< [rad] positive right
  std::uint8_t gimbal_device_id = 0;   ///< extension
  std::uint32_t cap_flags2 = 0;        ///< extension; 0 when the sender has none
  /// cap_flags2 when set, else cap_flags (the message's rule: prefer cap_flags2 if non-zero).
  [[nodiscard]] std::uint32_t caps() const noexcept { return cap_flags2 != 0 ? cap_flags2 : cap_flags; }
};
struct GimbalDeviceSetAttitude {
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  std::uint16_t flags = 0;         ///< device_flags
  std::array<float, 4> q{};        ///< w, x, y, z, FRD
  float angular_velocity_x = 0.f;  ///< [rad/s] in q's frame
  float angular_velocity_y = 0.f;
  float angular_velocity_z = 0.f;
};
struct GimbalDeviceAttitudeStatus {
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  std::uint32_t time_boot_ms = 0;
  std::uint16_t flags = 0;
  std::array<float, 4> q{};
  float angular_velocity_x = 0.f;
  float angular_velocity_y = 0.f;
  float angular_velocity_z = 0.f;
  std::uint32_t failure_flags = 0;  ///< error_flags
  float delta_yaw = 0.f;            ///< extension [rad]
  float delta_yaw_velocity = 0.f;   ///< extension [rad/s]
  std::uint8_t gimbal_device_id = 0;
};

/// Payload bytes (full length, before truncation) into `out`; returns the length written.
std::size_t pack(const Heartbeat& m, std::span<std::uint8_t, kMaxPayload> out) noexcept;
std::size_t pack(const CommandLong& m, std::span<std::uint8_t, kMaxPayload> out) noexcept;
std::size_t pack(const CommandAck& m, std::span<std::uint8_t, kMaxPayload> out) noexcept;
std::size_t pack(const GimbalDeviceInformation& m, std::span<std::uint8_t, kMaxPayload> out) noexcept;
std::size_t pack(const GimbalDeviceSetAttitude& m, std::span<std::uint8_t, kMaxPayload> out) noexcept;
std::size_t pack(const GimbalDeviceAttitudeStatus& m, std::span<std::uint8_t, kMaxPayload> out) noexcept;

/// The message out of a frame; precondition: frame.msgid is that message's id.
[[nodiscard]] Heartbeat unpack_heartbeat(const Frame& f) noexcept;
[[nodiscard]] CommandLong unpack_command_long(const Frame& f) noexcept;
[[nodiscard]] CommandAck unpack_command_ack(const Frame& f) noexcept;
[[nodiscard]] GimbalDeviceInformation unpack_information(const Frame& f) noexcept;
[[nodiscard]] GimbalDeviceSetAttitude unpack_set_attitude(const Frame& f) noexcept;
[[nodiscard]] GimbalDeviceAttitudeStatus unpack_attitude_status(const Frame& f) noexcept;

/// The message's id (so a template can encode any of them).
template <typename M>
constexpr MsgId msg_id() noexcept;
template <>
constexpr MsgId msg_id<Heartbeat>() noexcept {
  return MsgId::kHeartbeat;
}
template <>
constexpr MsgId msg_id<CommandLong>() noexcept {
  return MsgId::kCommandLong;
}
template <>
constexpr MsgId msg_id<CommandAck>() noexcept {
  return MsgId::kCommandAck;
}
template <>
constexpr MsgId msg_id<GimbalDeviceInformation>() noexcept {
  return MsgId::kGimbalDeviceInformation;
}
template <>
constexpr MsgId msg_id<GimbalDeviceSetAttitude>() noexcept {
  return MsgId::kGimbalDeviceSetAttitude;
}
template <>
constexpr MsgId msg_id<GimbalDeviceAttitudeStatus>() noexcept {
  return MsgId::kGimbalDeviceAttitudeStatus;
}

/// Packs and frames a message in one call; returns the frame's length (0: `out` too small).
template <typename M>
[[nodiscard]] std::size_t encode_message(Sender& sender, const M& m, std::span<std::uint8_t> out) noexcept {
  std::array<std::uint8_t, kMaxPayload> payload{};
  const std::size_t n = pack(m, payload);
  return encode(sender, id(msg_id<M>()), std::span<const std::uint8_t>(payload.data(), n), out);
}

/// A 32-byte char field as text (up to its first NUL).
[[nodiscard]] std::string_view text(const std::array<char, 32>& field) noexcept;
/// Copies text into a char field (truncated to 32, NUL-padded).
void set_text(std::array<char, 32>& field, std::string_view text) noexcept;

// ---- Frames: qservo FLU <-> MAVLink FRD ----
/// q_world_body in FLU to q_vehicle_gimbal in FRD (a half turn about x on both sides):
/// (w, x, y, z) -> (w, x, -y, -z). Its own inverse.
[[nodiscard]] Quat flu_to_frd(const Quat& q) noexcept;
[[nodiscard]] inline Quat frd_to_flu(const Quat& q) noexcept { return flu_to_frd(q); }
/// A vector (angular velocity) between FLU and FRD: (x, y, z) -> (x, -y, -z).
[[nodiscard]] Vec3 flu_to_frd(const Vec3& v) noexcept;
[[nodiscard]] inline Vec3 frd_to_flu(const Vec3& v) noexcept { return flu_to_frd(v); }
/// Tait-Bryan angles of an FRD quaternion as MAVLink reports them (yaw, then pitch, then roll,
/// intrinsic) [rad]: x roll, y pitch (positive up), z yaw (positive right).
[[nodiscard]] Vec3 frd_euler_rpy(const Quat& q_frd) noexcept;

// ---- Joints <-> MAVLink's roll, pitch and yaw ----
/// The gimbal axis a joint turns about, as GIMBAL_DEVICE_INFORMATION names its limits.
enum class GimbalAxis : std::uint8_t { kRoll = 0, kPitch = 1, kYaw = 2 };
[[nodiscard]] const char* to_string(GimbalAxis a) noexcept;
/// How one joint appears to MAVLink: the axis it turns about and the sign relating the angles,
/// MAVLink angle = sign × model angle (the joint's device angle less its zero offset). A joint
/// about FLU +x is roll (+1: both right-hand about forward), about +y pitch (-1: qservo's
/// positive pitch points down, MAVLink's up), about +z yaw (-1: z up vs z down); a joint whose
/// axis is the negative coordinate axis flips the sign again.
struct JointAxis {
  GimbalAxis axis = GimbalAxis::kRoll;
  double sign = 1.0;
};
/// The joint's axis, or an error when it is not along a coordinate axis (MAVLink's limits
/// would not apply to it).
[[nodiscard]] Expected<JointAxis> joint_axis(const AxisSpec& spec);
/// A joint's travel in MAVLink's angles [rad]: [lo, hi], lo <= hi.
struct Travel {
  double lo_rad = 0.0;
  double hi_rad = 0.0;
};
[[nodiscard]] Travel mavlink_travel(const AxisSpec& spec, const JointAxis& axis) noexcept;

// ---- The device file's `mavlink:` section ----
/// Which frame the gimbal's yaw is held in.
enum class YawFrame : std::uint8_t {
  kVehicle = 0,  ///< relative to the vehicle's (or the rig's) heading: YAW_IN_VEHICLE_FRAME
  kEarth = 1,    ///< relative to North: YAW_IN_EARTH_FRAME (the gimbal must support it)
};
[[nodiscard]] const char* to_string(YawFrame f) noexcept;

/// `mavlink: {target_system, target_component, system, component, yaw_frame}`.
struct GimbalSettings {
  std::uint8_t target_system = 1;                   ///< the gimbal's system id, 1..255
  std::uint8_t target_component = kCompIdGimbal;    ///< the gimbal's component id, 1..255 (154)
  std::uint8_t system = 1;                          ///< qservod's system id, 1..255
  std::uint8_t component = kCompIdOnboardComputer;  ///< qservod's component id, 1..255 (191)
  YawFrame yaw_frame = YawFrame::kVehicle;
};
/// Checks the ids (1..255: 0 is MAVLink's broadcast address, never a sender or a gimbal), and
/// that qservod and the gimbal are not the same component. Field paths are relative.
[[nodiscard]] Expected<GimbalSettings> validate(GimbalSettings s);

/// The flags of every SET_ATTITUDE qservo sends: roll and pitch locked to the horizon (the
/// attitude is absolute, not following the vehicle) and the yaw frame stated explicitly, as
/// the message asks new implementations to do.
[[nodiscard]] std::uint16_t set_attitude_flags(YawFrame f) noexcept;

// ---- Serial wire budget ----
/// Bytes one control cycle puts on a serial line: one SET_ATTITUDE to the gimbal and one
/// ATTITUDE_STATUS back (full-length frames, the worst case), plus the 1 Hz heartbeats' share.
[[nodiscard]] double cycle_bytes(double rate_hz) noexcept;
/// The highest control rate a serial line at `baud` (8N1, 10 bits a byte) carries [Hz].
[[nodiscard]] double wire_limit_hz(std::uint32_t baud) noexcept;

}  // namespace qservo::mavlink
