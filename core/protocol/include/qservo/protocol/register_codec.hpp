#pragma once
// The register codec: pure functions between the Device port's value types and Modbus
// registers, plus the frame arithmetic of Modbus RTU (sizes, time on the wire, wire limit).
// No I/O; the Modbus driver and the simulated device's server share it.
//
// Conventions:
//  - Angles travel as int32 millidegrees, velocities as int32 millidegrees per second
//    (docs/reference/generic-register-map.md, map `generic` version 1); an inline map may scale them otherwise
//    (RegisterMap::position_units_per_deg, velocity_units_per_dps: encoder counts, 0.01°).
//    Encoding rounds to the nearest unit (half away from zero) and saturates at the int32
//    range; NaN encodes as 0.
//  - A 32-bit value spans two registers; WordOrder::kHighFirst puts the high word at the lower
//    address. Packing is done here on unsigned words: libmodbus 3.1.6's MODBUS_GET_INT32_FROM_INT16
//    is undefined behaviour for negative values (docs/reference/modbus-and-serial.md).
//  - A RegisterImage is a span of registers whose first element has address `first`. Encoders
//    and decoders return false, touching nothing, when a field lies outside the image.
//  - RTU frames count the unit id, the PDU and the 2-byte CRC (Modbus over serial line V1.02,
//    §2.5.1). A character is start + data + parity + stop bits: 10 for 8N1, 11 for 8E1 or 8N2.
//    Frames are separated by 3.5 characters of silence, fixed at 1.75 ms above 19200 baud
//    (§2.5.1.1). One cycle is request + gap + reply + gap.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <span>

#include "qservo/device/device.hpp"
#include "qservo/protocol/transport.hpp"

namespace qservo::codec {

inline constexpr double kMdegPerRad = 180000.0 / std::numbers::pi;

/// [rad] → [mdeg] (or [rad/s] → [mdeg/s]), rounded and saturated.
[[nodiscard]] inline std::int32_t rad_to_mdeg(double rad) noexcept {
  if (std::isnan(rad)) return 0;
  const double m = std::round(rad * kMdegPerRad);
  if (m >= static_cast<double>(std::numeric_limits<std::int32_t>::max()))
    return std::numeric_limits<std::int32_t>::max();
  if (m <= static_cast<double>(std::numeric_limits<std::int32_t>::min()))
    return std::numeric_limits<std::int32_t>::min();
  return static_cast<std::int32_t>(m);
}
[[nodiscard]] constexpr double mdeg_to_rad(std::int32_t mdeg) noexcept {
  return static_cast<double>(mdeg) / kMdegPerRad;
}

/// Register units per radian for a scale in units per degree (1000 gives kMdegPerRad exactly).
[[nodiscard]] constexpr double units_per_rad(double units_per_deg) noexcept {
  return units_per_deg * 180.0 / std::numbers::pi;
}
/// [rad] → register units, rounded and saturated.
[[nodiscard]] inline std::int32_t rad_to_units(double rad, double units_per_deg) noexcept {
  if (std::isnan(rad)) return 0;
  const double m = std::round(rad * units_per_rad(units_per_deg));
  if (m >= static_cast<double>(std::numeric_limits<std::int32_t>::max()))
    return std::numeric_limits<std::int32_t>::max();
  if (m <= static_cast<double>(std::numeric_limits<std::int32_t>::min()))
    return std::numeric_limits<std::int32_t>::min();
  return static_cast<std::int32_t>(m);
}
[[nodiscard]] constexpr double units_to_rad(std::int32_t u, double units_per_deg) noexcept {
  return static_cast<double>(u) / units_per_rad(units_per_deg);
}

/// The two registers of a 32-bit value, in address order.
struct WordPair {
  std::uint16_t first;   ///< register at the lower address
  std::uint16_t second;  ///< register at the higher address
};

[[nodiscard]] constexpr WordPair split_i32(std::int32_t v, WordOrder order) noexcept {
  const auto u = static_cast<std::uint32_t>(v);  // modular conversion: well defined
  const auto hi = static_cast<std::uint16_t>(u >> 16);
  const auto lo = static_cast<std::uint16_t>(u & 0xFFFFu);
  return order == WordOrder::kHighFirst ? WordPair{hi, lo} : WordPair{lo, hi};
}

[[nodiscard]] constexpr std::int32_t join_i32(WordPair w, WordOrder order) noexcept {
  const std::uint16_t hi = order == WordOrder::kHighFirst ? w.first : w.second;
  const std::uint16_t lo = order == WordOrder::kHighFirst ? w.second : w.first;
  const std::uint32_t u = (static_cast<std::uint32_t>(hi) << 16) | lo;
  return static_cast<std::int32_t>(u);  // C++20: modular, well defined for u >= 2^31
}

/// A contiguous run of registers.
struct Block {
  std::uint16_t start = 0;
  std::uint16_t count = 0;
  [[nodiscard]] constexpr std::uint32_t end() const noexcept { return std::uint32_t{start} + count; }
  [[nodiscard]] constexpr bool contains(std::uint32_t address) const noexcept {
    return address >= start && address < end();
  }
};

/// The host → device block one cycle writes: control, heartbeat and every axis's targets.
[[nodiscard]] constexpr Block command_block(const RegisterMap& m, std::size_t axes) noexcept {
  const std::uint32_t last_axis =
      axes == 0 ? 0 : static_cast<std::uint32_t>(m.axis_stride) * static_cast<std::uint32_t>(axes - 1);
  std::uint32_t lo = std::min<std::uint32_t>({m.control, m.heartbeat, m.target_pos, m.target_vel});
  std::uint32_t hi = std::max<std::uint32_t>({m.control + 1u, m.heartbeat + 1u});
  if (axes > 0) hi = std::max<std::uint32_t>({hi, m.target_pos + last_axis + 2u, m.target_vel + last_axis + 2u});
  return Block{static_cast<std::uint16_t>(lo), static_cast<std::uint16_t>(hi - lo)};
}

/// The device → host block one cycle reads: status, fault code, echo, axis count, feedback.
[[nodiscard]] constexpr Block feedback_block(const RegisterMap& m, std::size_t axes) noexcept {
  const std::uint32_t last_axis =
      axes == 0 ? 0 : static_cast<std::uint32_t>(m.axis_stride) * static_cast<std::uint32_t>(axes - 1);
  std::uint32_t lo =
      std::min<std::uint32_t>({m.status, m.fault_code, m.heartbeat_echo, m.axis_count, m.actual_pos, m.actual_vel});
  std::uint32_t hi =
      std::max<std::uint32_t>({m.status + 1u, m.fault_code + 1u, m.heartbeat_echo + 1u, m.axis_count + 1u});
  if (axes > 0) hi = std::max<std::uint32_t>({hi, m.actual_pos + last_axis + 2u, m.actual_vel + last_axis + 2u});
  return Block{static_cast<std::uint16_t>(lo), static_cast<std::uint16_t>(hi - lo)};
}

/// Registers whose first element has address `first`.
template <typename Word>
struct BasicImage {
  std::span<Word> regs;
  std::uint16_t first = 0;

  [[nodiscard]] constexpr bool covers(std::uint32_t address, std::uint32_t count) const noexcept {
    return address >= first && address + count <= first + regs.size();
  }
  [[nodiscard]] constexpr Word& at(std::uint32_t address) const noexcept { return regs[address - first]; }
};
using RegisterImage = BasicImage<std::uint16_t>;
using ConstRegisterImage = BasicImage<const std::uint16_t>;

namespace detail {
constexpr void put(const RegisterImage& img, std::uint32_t a, std::int32_t v, WordOrder o) noexcept {
  const WordPair w = split_i32(v, o);
  img.at(a) = w.first;
  img.at(a + 1) = w.second;
}
constexpr std::int32_t get(const ConstRegisterImage& img, std::uint32_t a, WordOrder o) noexcept {
  return join_i32(WordPair{img.at(a), img.at(a + 1)}, o);
}
template <typename Image>
constexpr bool covers_axes(const Image& img, const RegisterMap& m, std::uint16_t pos, std::uint16_t vel,
                           std::size_t axes) noexcept {
  for (std::size_t i = 0; i < axes; ++i) {
    const std::uint32_t s = static_cast<std::uint32_t>(m.axis_stride) * static_cast<std::uint32_t>(i);
    if (!img.covers(pos + s, 2) || !img.covers(vel + s, 2)) return false;
  }
  return true;
}
using AxisValues = std::array<double, kMaxDeviceAxes>;
/// Every axis's position and velocity, at pos and vel plus the axis stride.
inline void put_axes(const RegisterImage& img, const RegisterMap& m, std::uint16_t pos, std::uint16_t vel,
                     std::size_t axes, const AxisValues& position_rad, const AxisValues& velocity_rad_s) noexcept {
  for (std::size_t i = 0; i < axes; ++i) {
    const std::uint32_t s = static_cast<std::uint32_t>(m.axis_stride) * static_cast<std::uint32_t>(i);
    put(img, pos + s, rad_to_units(position_rad[i], m.position_units_per_deg), m.word_order);
    put(img, vel + s, rad_to_units(velocity_rad_s[i], m.velocity_units_per_dps), m.word_order);
  }
}
inline void get_axes(const ConstRegisterImage& img, const RegisterMap& m, std::uint16_t pos, std::uint16_t vel,
                     std::size_t axes, AxisValues& position_rad, AxisValues& velocity_rad_s) noexcept {
  for (std::size_t i = 0; i < axes; ++i) {
    const std::uint32_t s = static_cast<std::uint32_t>(m.axis_stride) * static_cast<std::uint32_t>(i);
    position_rad[i] = units_to_rad(get(img, pos + s, m.word_order), m.position_units_per_deg);
    velocity_rad_s[i] = units_to_rad(get(img, vel + s, m.word_order), m.velocity_units_per_dps);
  }
}
}  // namespace detail

/// Writes a command's fields into `img`. Precondition: axes <= kMaxDeviceAxes.
[[nodiscard]] inline bool encode_command(const RegisterMap& m, std::size_t axes, const DeviceCommand& c,
                                         const RegisterImage& img) noexcept {
  if (axes > kMaxDeviceAxes || !img.covers(m.control, 1) || !img.covers(m.heartbeat, 1) ||
      !detail::covers_axes(img, m, m.target_pos, m.target_vel, axes))
    return false;
  img.at(m.control) = c.control;
  img.at(m.heartbeat) = c.heartbeat;
  detail::put_axes(img, m, m.target_pos, m.target_vel, axes, c.position_rad, c.velocity_rad_s);
  return true;
}

[[nodiscard]] inline bool decode_command(const RegisterMap& m, std::size_t axes, const ConstRegisterImage& img,
                                         DeviceCommand& c) noexcept {
  if (axes > kMaxDeviceAxes || !img.covers(m.control, 1) || !img.covers(m.heartbeat, 1) ||
      !detail::covers_axes(img, m, m.target_pos, m.target_vel, axes))
    return false;
  c.control = img.at(m.control);
  c.heartbeat = img.at(m.heartbeat);
  detail::get_axes(img, m, m.target_pos, m.target_vel, axes, c.position_rad, c.velocity_rad_s);
  return true;
}

/// Writes a state's fields into `img` (axis_count is taken from the state).
[[nodiscard]] inline bool encode_state(const RegisterMap& m, std::size_t axes, const DeviceFeedback& st,
                                       const RegisterImage& img) noexcept {
  if (axes > kMaxDeviceAxes || !img.covers(m.status, 1) || !img.covers(m.fault_code, 1) ||
      !img.covers(m.heartbeat_echo, 1) || !img.covers(m.axis_count, 1) ||
      !detail::covers_axes(img, m, m.actual_pos, m.actual_vel, axes))
    return false;
  img.at(m.status) = st.status;
  img.at(m.fault_code) = static_cast<std::uint16_t>(st.fault);
  img.at(m.heartbeat_echo) = st.heartbeat_echo;
  img.at(m.axis_count) = st.axis_count;
  detail::put_axes(img, m, m.actual_pos, m.actual_vel, axes, st.position_rad, st.velocity_rad_s);
  return true;
}

[[nodiscard]] inline bool decode_state(const RegisterMap& m, std::size_t axes, const ConstRegisterImage& img,
                                       DeviceFeedback& st) noexcept {
  if (axes > kMaxDeviceAxes || !img.covers(m.status, 1) || !img.covers(m.fault_code, 1) ||
      !img.covers(m.heartbeat_echo, 1) || !img.covers(m.axis_count, 1) ||
      !detail::covers_axes(img, m, m.actual_pos, m.actual_vel, axes))
    return false;
  st.status = img.at(m.status);
  st.fault = static_cast<FaultCode>(img.at(m.fault_code));
  st.heartbeat_echo = img.at(m.heartbeat_echo);
  st.axis_count = img.at(m.axis_count);
  detail::get_axes(img, m, m.actual_pos, m.actual_vel, axes, st.position_rad, st.velocity_rad_s);
  return true;
}

// ---- RTU frame sizes [bytes]: unit id + PDU + CRC (Modbus application protocol V1.1b3 §6) ----
inline constexpr std::size_t kRtuOverheadBytes = 3;  ///< unit id + 2 CRC bytes
[[nodiscard]] constexpr std::size_t fc03_request_bytes() noexcept { return kRtuOverheadBytes + 5; }
[[nodiscard]] constexpr std::size_t fc03_reply_bytes(std::size_t regs) noexcept {
  return kRtuOverheadBytes + 2 + 2 * regs;
}
[[nodiscard]] constexpr std::size_t fc06_request_bytes() noexcept { return kRtuOverheadBytes + 5; }
[[nodiscard]] constexpr std::size_t fc06_reply_bytes() noexcept { return kRtuOverheadBytes + 5; }
[[nodiscard]] constexpr std::size_t fc16_request_bytes(std::size_t regs) noexcept {
  return kRtuOverheadBytes + 6 + 2 * regs;
}
[[nodiscard]] constexpr std::size_t fc16_reply_bytes() noexcept { return kRtuOverheadBytes + 5; }
[[nodiscard]] constexpr std::size_t fc23_request_bytes(std::size_t written) noexcept {
  return kRtuOverheadBytes + 10 + 2 * written;
}
[[nodiscard]] constexpr std::size_t fc23_reply_bytes(std::size_t read) noexcept {
  return kRtuOverheadBytes + 2 + 2 * read;
}
[[nodiscard]] constexpr std::size_t exception_reply_bytes() noexcept { return kRtuOverheadBytes + 2; }

/// Per-request register limits of the protocol.
inline constexpr std::size_t kMaxReadRegisters = 125;   ///< FC03, FC04, FC23 read part
inline constexpr std::size_t kMaxWriteRegisters = 123;  ///< FC16
inline constexpr std::size_t kMaxFc23WriteRegisters = 121;

/// How characters are framed on a serial line.
struct CharFormat {
  std::uint32_t baud = 115200;  ///< [bit/s]
  char parity = 'N';            ///< 'N', 'E' or 'O'
  std::uint8_t data_bits = 8;   ///< 7 or 8
  std::uint8_t stop_bits = 1;   ///< 1 or 2
};
[[nodiscard]] constexpr CharFormat char_format(const TransportSpec& t) noexcept {
  return CharFormat{t.baud, t.parity, t.data_bits, t.stop_bits};
}

/// Start bit + data bits + parity bit (if any) + stop bits.
[[nodiscard]] constexpr unsigned bits_per_char(const CharFormat& f) noexcept {
  return 1u + f.data_bits + (f.parity == 'N' ? 0u : 1u) + f.stop_bits;
}
/// Time one frame of `bytes` takes on the wire [s].
[[nodiscard]] constexpr double frame_time_s(std::size_t bytes, const CharFormat& f) noexcept {
  return static_cast<double>(bytes) * bits_per_char(f) / static_cast<double>(f.baud);
}
/// Baud above which the spec fixes the inter-frame gap instead of scaling it.
inline constexpr std::uint32_t kFixedGapAboveBaud = 19200;
inline constexpr double kFixedGapS = 1.75e-3;
/// The 3.5-character silence between frames [s].
[[nodiscard]] constexpr double inter_frame_gap_s(const CharFormat& f) noexcept {
  return f.baud > kFixedGapAboveBaud ? kFixedGapS : 3.5 * bits_per_char(f) / static_cast<double>(f.baud);
}

/// One request/reply exchange on the wire.
struct WireCycle {
  std::size_t request_bytes = 0;
  std::size_t reply_bytes = 0;
  double time_s = 0.0;  ///< request + gap + reply + gap [s]
  [[nodiscard]] constexpr double rate_hz() const noexcept { return time_s > 0.0 ? 1.0 / time_s : 0.0; }
};
[[nodiscard]] constexpr WireCycle exchange(std::size_t request_bytes, std::size_t reply_bytes,
                                           const CharFormat& f) noexcept {
  return WireCycle{request_bytes, reply_bytes,
                   frame_time_s(request_bytes, f) + frame_time_s(reply_bytes, f) + 2.0 * inter_frame_gap_s(f)};
}

/// One control cycle as a single FC23 (write the command block, read the feedback block).
[[nodiscard]] constexpr WireCycle fc23_cycle(const RegisterMap& m, std::size_t axes, const CharFormat& f) noexcept {
  return exchange(fc23_request_bytes(command_block(m, axes).count), fc23_reply_bytes(feedback_block(m, axes).count), f);
}
/// One control cycle as FC16 then FC03, for devices without FC23 (two exchanges).
[[nodiscard]] constexpr WireCycle split_cycle(const RegisterMap& m, std::size_t axes, const CharFormat& f) noexcept {
  const WireCycle w = exchange(fc16_request_bytes(command_block(m, axes).count), fc16_reply_bytes(), f);
  const WireCycle r = exchange(fc03_request_bytes(), fc03_reply_bytes(feedback_block(m, axes).count), f);
  return WireCycle{w.request_bytes + r.request_bytes, w.reply_bytes + r.reply_bytes, w.time_s + r.time_s};
}
/// One control cycle as the map's drive is driven: FC23 if it has it, else FC16 then FC03.
[[nodiscard]] constexpr WireCycle cycle(const RegisterMap& m, std::size_t axes, const CharFormat& f) noexcept {
  return m.fc23 ? fc23_cycle(m, axes, f) : split_cycle(m, axes, f);
}
/// The highest control rate the line carries [Hz] (one cycle() per period).
[[nodiscard]] constexpr double wire_limit_hz(const RegisterMap& m, std::size_t axes, const CharFormat& f) noexcept {
  return cycle(m, axes, f).rate_hz();
}

}  // namespace qservo::codec
