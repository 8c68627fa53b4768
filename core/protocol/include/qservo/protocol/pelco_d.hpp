#pragma once
// Pelco-D pan-tilt heads (docs/devices/pelco_d.md): the 7-byte frame, the
// absolute position commands and queries qservo uses, an incremental parser for both ends, the
// head's settings of a device file's `pelco_d:` section, the mapping between joint angles and
// the head's own angles, and the wire budget of one cycle. Pure: no I/O, no clock.
//
// Conventions:
//  - A frame is `FF addr cmd1 cmd2 data1 data2 sum`: sync 0xFF, the head's address (1..255),
//    two command bytes, two data bytes (a 16-bit value high byte first), and the checksum, the
//    8-bit sum of the five bytes between sync and checksum (addr..data2).
//  - Positions on the wire are hundredths of a degree 0..35999 (a negative angle is sent as
//    36000 − |angle|: the mapping below takes every angle modulo 360°).
//  - A head may answer a command with a 4-byte "general response" `FF addr alarm sum` (sum =
//    addr + alarm, 8 bits); the host reads and ignores it. A prefix that could be either that or
//    the start of a position response (cmd1 0, cmd2 0x59/0x5B) waits for the longer frame.
//  - Head angles follow the head's own directions, from the device file: `pan_positive: right`
//    means the head's pan value grows as it turns right (clockwise seen from above), `left`
//    the opposite; `tilt_positive: up` means the tilt value grows as the camera points up,
//    `down` the opposite. qservo's joints turn pan positive counter-clockwise seen from above
//    (left: a right-handed turn about world z) and tilt positive down (about the panned +y:
//    config/devices/pan_tilt.yaml), so
//        head angle = (sign × joint angle + zero) mod 360,   sign = +1 for left / down,
//                                                            sign = −1 for right / up.
//  - Angles here are degrees (the device file's and the wire's unit); the driver converts.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "qservo/base/expected.hpp"
#include "qservo/protocol/transport.hpp"

namespace qservo::pelco_d {

inline constexpr std::uint8_t kSync = 0xFF;
inline constexpr std::size_t kFrameBytes = 7;
inline constexpr std::size_t kGeneralResponseBytes = 4;

// ---- cmd2 of the absolute-position extended commands (cmd1 is 0) ----
inline constexpr std::uint8_t kSetPanPosition = 0x4B;
inline constexpr std::uint8_t kSetTiltPosition = 0x4D;
inline constexpr std::uint8_t kQueryPanPosition = 0x51;
inline constexpr std::uint8_t kQueryTiltPosition = 0x53;
inline constexpr std::uint8_t kPanPositionResponse = 0x59;
inline constexpr std::uint8_t kTiltPositionResponse = 0x5B;

/// Hundredths of a degree in a full turn: positions are 0..kFullTurn − 1.
inline constexpr std::uint16_t kFullTurn = 36000;

/// The two axes of a head, in the order of a pan_tilt model's joints.
enum class Axis : std::uint8_t { kPan = 0, kTilt = 1 };

/// One 7-byte frame without its sync and checksum.
struct Frame {
  std::uint8_t address = 1;
  std::uint8_t cmd1 = 0;
  std::uint8_t cmd2 = 0;
  std::uint8_t data1 = 0;
  std::uint8_t data2 = 0;
  /// data1:data2 as one 16-bit value (high byte first).
  [[nodiscard]] constexpr std::uint16_t value() const noexcept {
    return static_cast<std::uint16_t>((data1 << 8) | data2);
  }
  friend constexpr bool operator==(const Frame&, const Frame&) = default;
};
using Bytes = std::array<std::uint8_t, kFrameBytes>;

/// The checksum of a frame: the 8-bit sum of address, cmd1, cmd2, data1, data2.
[[nodiscard]] constexpr std::uint8_t checksum(const Frame& f) noexcept {
  return static_cast<std::uint8_t>(f.address + f.cmd1 + f.cmd2 + f.data1 + f.data2);
}
/// The frame on the wire.
[[nodiscard]] constexpr Bytes encode(const Frame& f) noexcept {
  return {kSync, f.address, f.cmd1, f.cmd2, f.data1, f.data2, checksum(f)};
}
/// A frame whose cmd2 carries a 16-bit value (cmd1 0).
[[nodiscard]] constexpr Frame with_value(std::uint8_t address, std::uint8_t cmd2, std::uint16_t value) noexcept {
  return {address, 0, cmd2, static_cast<std::uint8_t>(value >> 8), static_cast<std::uint8_t>(value & 0xFF)};
}
/// Set pan or tilt position (0x4B / 0x4D) to `hundredths` (0..35999).
[[nodiscard]] constexpr Frame set_position(std::uint8_t address, Axis axis, std::uint16_t hundredths) noexcept {
  return with_value(address, axis == Axis::kPan ? kSetPanPosition : kSetTiltPosition, hundredths);
}
/// Query pan or tilt position (0x51 / 0x53).
[[nodiscard]] constexpr Frame query_position(std::uint8_t address, Axis axis) noexcept {
  return with_value(address, axis == Axis::kPan ? kQueryPanPosition : kQueryTiltPosition, 0);
}
/// The head's answer to a query (0x59 / 0x5B) with its position.
[[nodiscard]] constexpr Frame position_response(std::uint8_t address, Axis axis, std::uint16_t hundredths) noexcept {
  return with_value(address, axis == Axis::kPan ? kPanPositionResponse : kTiltPositionResponse, hundredths);
}

/// What a frame is, as far as qservo's use of the protocol goes.
enum class Kind : std::uint8_t {
  kOther = 0,             ///< any other command (a head ignores what it does not serve)
  kSetPosition = 1,       ///< 0x4B / 0x4D with a value 0..35999
  kQueryPosition = 2,     ///< 0x51 / 0x53
  kPositionResponse = 3,  ///< 0x59 / 0x5B with a value 0..35999
};
struct Meaning {
  Kind kind = Kind::kOther;
  Axis axis = Axis::kPan;
};
/// Classifies a frame; a position command or response whose value is 36000 or more is kOther.
[[nodiscard]] Meaning classify(const Frame& f) noexcept;

// ---- Angles ----

/// Hundredths of a degree for a head angle [deg], any value: rounded to the nearest
/// hundredth and taken modulo 360° (−10° → 35000, 359.996° → 0). NaN and infinities: 0
/// (callers check finiteness first).
[[nodiscard]] std::uint16_t to_hundredths(double head_deg) noexcept;
/// The head angle [deg] of a wire value (0..35999 → 0..359.99).
[[nodiscard]] constexpr double from_hundredths(std::uint16_t hundredths) noexcept { return hundredths / 100.0; }

/// The direction the head's pan value grows in.
enum class PanPositive : std::uint8_t { kRight = 0, kLeft = 1 };
/// The direction the head's tilt value grows in.
enum class TiltPositive : std::uint8_t { kUp = 0, kDown = 1 };
[[nodiscard]] const char* to_string(PanPositive p) noexcept;
[[nodiscard]] const char* to_string(TiltPositive p) noexcept;

/// The head's top speed when the device file gives none [deg/s]: a typical fast PTZ
/// positioning speed; heads sold for surveillance range from about 30 to 400°/s.
inline constexpr double kDefaultMaxSpeedDps = 100.0;

/// The `pelco_d:` section of a device file.
struct HeadSettings {
  PanPositive pan_positive = PanPositive::kRight;  ///< the most common head setting
  TiltPositive tilt_positive = TiltPositive::kUp;
  double zero_pan_deg = 0.0;                   ///< head pan angle at joint pan 0 [deg]
  double zero_tilt_deg = 0.0;                  ///< head tilt angle at joint tilt 0 [deg]
  double max_speed_dps = kDefaultMaxSpeedDps;  ///< the head's own top speed [deg/s]
};

/// Checks ranges: zeros finite in [0, 360) (the loader's message starts with the field),
/// max_speed_dps finite and in (0, 1000].
[[nodiscard]] Expected<HeadSettings> validate(HeadSettings settings);

/// +1 when the head's value grows with the joint angle, −1 when it shrinks.
[[nodiscard]] double sign(const HeadSettings& s, Axis axis) noexcept;
[[nodiscard]] double zero_deg(const HeadSettings& s, Axis axis) noexcept;
/// Head angle [deg, 0..360) of a joint angle [deg]: (sign × joint + zero) mod 360.
[[nodiscard]] double head_from_joint(const HeadSettings& s, Axis axis, double joint_deg) noexcept;
/// The joint angle [deg] of a head angle: of the angles the head angle stands for (a turn
/// apart), the one nearest `near_deg` (the last known joint angle; 0 when none), so a
/// continuous axis unwraps and a limited one reads back in its range.
[[nodiscard]] double joint_from_head(const HeadSettings& s, Axis axis, double head_deg, double near_deg = 0.0) noexcept;

// ---- The wire budget ----

/// The bytes of one cycle: set pan, set tilt, one query and its response.
inline constexpr std::size_t kCycleBytes = 4 * kFrameBytes;
/// Time left for the line to turn around twice per cycle (the host's driver after the query,
/// the head's after its answer) and for the head to answer [s]: the protocol gives no figure;
/// heads answer within a few milliseconds.
inline constexpr double kTurnaroundMarginS = 4e-3;
/// One cycle's time on a line at `baud` (8N1: 10 bits a byte) [s].
[[nodiscard]] constexpr double cycle_time_s(std::uint32_t baud) noexcept {
  return baud == 0 ? 0.0 : static_cast<double>(kCycleBytes) * 10.0 / static_cast<double>(baud) + kTurnaroundMarginS;
}
/// The highest control rate the line carries [Hz].
[[nodiscard]] constexpr double wire_limit_hz(std::uint32_t baud) noexcept {
  return baud == 0 ? 0.0 : 1.0 / cycle_time_s(baud);
}
/// The rate if the line carries it, else an error on "rate_hz" that gives the limit.
[[nodiscard]] Expected<double> check_rate(const TransportSpec& transport, double rate_hz);

// ---- Parsing ----

/// What the parser found next.
enum class Parsed : std::uint8_t {
  kNone = 0,             ///< nothing complete yet: feed more
  kFrame = 1,            ///< a 7-byte frame with a good checksum
  kGeneralResponse = 2,  ///< a 4-byte general response (only when accepted; the host ignores it)
};

/// An incremental parser for either end: bytes in any chunks, frames out. It resynchronises on
/// 0xFF: a candidate that fails its checksum gives up its first byte only, so a frame that
/// follows garbage, a torn frame or a 0xFF inside data is still found. Fixed capacity, noexcept,
/// allocation-free.
class Parser {
 public:
  /// `general_responses`: whether 4-byte general responses may come (the host's side; a head
  /// receives only 7-byte commands).
  explicit Parser(bool general_responses = false) noexcept : general_(general_responses) {}

  /// Takes as many of `bytes` as there is room for and returns how many; call next() until
  /// kNone, then feed the rest.
  [[nodiscard]] std::size_t feed(std::span<const std::uint8_t> bytes) noexcept;
  /// The next complete frame in what was fed (`out` set only for kFrame).
  [[nodiscard]] Parsed next(Frame& out) noexcept;
  /// Forgets what was fed.
  void reset() noexcept { used_ = 0; }
  /// Bytes dropped while resynchronising, since construction.
  [[nodiscard]] std::uint64_t discarded() const noexcept { return discarded_; }
  [[nodiscard]] std::size_t buffered() const noexcept { return used_; }

 private:
  void drop(std::size_t n) noexcept;

  std::array<std::uint8_t, 64> buf_{};
  std::size_t used_ = 0;
  std::uint64_t discarded_ = 0;
  bool general_;
};

}  // namespace qservo::pelco_d
