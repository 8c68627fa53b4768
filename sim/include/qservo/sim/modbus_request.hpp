#pragma once
// Modbus requests as the simulated device's server sees them: a pure parser of the PDU and
// the per-register access rules of a register map, which together decide the exception reply
// a real drive would give (Modbus application protocol V1.1b3 §7 and figures 16-22: function
// code, then quantity, then address, then value).
//
// Conventions:
//  - The PDU starts at the function code and excludes the CRC / MBAP header.
//  - Host → device registers (control, heartbeat, targets, watchdog_ms) are read-write;
//    device → host registers (status, fault code, echo, axis count, feedback, map version)
//    are read-only and are also served as input registers (FC04). Gaps inside the command
//    and feedback blocks (inline maps with a wide stride) belong to their block, so one FC23
//    always carries a cycle. Any other address is not part of the device: reading or writing
//    it is an illegal data address.
//  - The control word accepts only its defined bits; others are an illegal data value.
#include <cstdint>
#include <span>
#include <vector>

#include "qservo/device/device_model.hpp"
#include "qservo/protocol/register_codec.hpp"

namespace qservo::sim {

/// The function codes the device serves.
enum class FunctionCode : std::uint8_t {
  kReadHolding = 0x03,    ///< FC03
  kReadInput = 0x04,      ///< FC04
  kWriteSingle = 0x06,    ///< FC06
  kWriteMultiple = 0x10,  ///< FC16
  kReadWrite = 0x17,      ///< FC23: write first, then read
};

/// Exception codes (the spec's numbering).
enum class ModbusException : std::uint8_t {
  kNone = 0x00,                 ///< no exception: execute and reply normally
  kIllegalFunction = 0x01,      ///< function code not served
  kIllegalDataAddress = 0x02,   ///< a register outside the device's map, or a write to a read-only one
  kIllegalDataValue = 0x03,     ///< malformed quantity or byte count, or a value the register refuses
  kGatewayTargetFailed = 0x0B,  ///< Modbus TCP: the unit id names no device behind this address
};

struct ModbusRequest {
  std::uint8_t function = 0;
  codec::Block read{};                   ///< registers read (FC03, FC04, FC23)
  codec::Block write{};                  ///< registers written (FC06, FC16, FC23)
  std::span<const std::uint8_t> values;  ///< the written values, big-endian, 2 bytes each

  [[nodiscard]] std::uint16_t value(std::size_t i) const noexcept {
    return static_cast<std::uint16_t>((values[2 * i] << 8) | values[2 * i + 1]);
  }
};

struct ParsedRequest {
  ModbusRequest request;
  ModbusException error = ModbusException::kNone;
};

/// Parses a PDU. Unknown function codes give kIllegalFunction; wrong lengths, quantities or
/// byte counts give kIllegalDataValue.
[[nodiscard]] ParsedRequest parse_request(std::span<const std::uint8_t> pdu) noexcept;

// ---- Modbus TCP framing ----
// The MBAP header (Modbus Messaging on TCP/IP Implementation Guide V1.0b §3.1.3): transaction
// id (2 bytes), protocol id (2, 0 = Modbus), length (2: the bytes that follow, unit id + PDU),
// unit id (1); all big-endian. A PDU is at most 253 bytes (application protocol §4.1), so the
// length field is 2..254. TCP has no other frame boundary than that length field: a frame whose
// length disagrees with what its own PDU says (the fixed size of FC03/04/06, the byte count of
// FC16/23), or whose header is not a Modbus header, leaves no trustworthy boundary for the next
// request, so it is malformed and the server closes the connection rather than guess.

inline constexpr std::size_t kMbapBytes = 7;
inline constexpr std::size_t kMaxPduBytes = 253;
inline constexpr std::size_t kMaxTcpAduBytes = kMbapBytes - 1 + 1 + kMaxPduBytes;  ///< 260

enum class FrameStatus : std::uint8_t {
  kIncomplete = 0,  ///< a valid prefix: wait for more bytes
  kFrame = 1,       ///< a complete, well-framed request of `size` bytes at the front
  kMalformed = 2,   ///< not a Modbus TCP frame (see `why`): close the connection
};

struct TcpFrame {
  FrameStatus status = FrameStatus::kIncomplete;
  std::size_t size = 0;           ///< kFrame: MBAP header + PDU bytes
  std::uint16_t transaction = 0;  ///< from the header, when at least 2 bytes came
  std::uint8_t unit = 0;          ///< kFrame: the unit id
  const char* why = "";           ///< kMalformed: what is wrong, for the log
};

/// Frames the first request of a TCP byte stream. Decides kMalformed as early as the bytes
/// allow (a bad protocol id after 4 bytes, a length out of range after 6, a length that
/// disagrees with the PDU as soon as the PDU says how long it is).
[[nodiscard]] TcpFrame frame_tcp(std::span<const std::uint8_t> stream) noexcept;

/// The PDU size a served function code implies from the PDU's first bytes: 0 when the function
/// is not served (its size is whatever the framing says), -1 while too few bytes came to tell.
[[nodiscard]] int implied_pdu_size(std::span<const std::uint8_t> pdu_prefix) noexcept;

// ---- Modbus RTU framing ----
// An RTU frame is unit id, PDU, CRC-16 (low byte first) with no length field (Modbus over
// serial line V1.02 §2.5.1). A served function code implies the PDU's length from its first
// bytes (implied_pdu_size), so several units' frames can be told apart on one line without
// libmodbus, whose RTU receive accepts one unit id only (docs/reference/modbus-and-serial.md). A frame whose function
// code implies no length (one the device does not serve) ends at the line's silence, as the
// spec's t3.5 rule says every frame does. A bad CRC or a torn frame leaves no boundary to trust:
// the caller discards everything until the line has been silent, then starts afresh.

inline constexpr std::size_t kRtuMinFrameBytes = 4;    ///< unit, function, CRC
inline constexpr std::size_t kRtuMaxFrameBytes = 256;  ///< unit + 253-byte PDU + CRC

/// The Modbus CRC-16 (polynomial 0xA001 reflected, initial 0xFFFF): sent low byte first.
[[nodiscard]] std::uint16_t crc16(std::span<const std::uint8_t> bytes) noexcept;

enum class RtuStatus : std::uint8_t {
  kIncomplete = 0,  ///< a plausible prefix and the line not yet silent: wait for more bytes
  kFrame = 1,       ///< a complete frame with a good CRC of `size` bytes at the front
  kDiscard = 2,     ///< bad CRC, too short or too long (see `why`): drop the bytes until silence
};

struct RtuFrame {
  RtuStatus status = RtuStatus::kIncomplete;
  std::size_t size = 0;  ///< kFrame: unit + PDU + CRC bytes
  std::uint8_t unit = 0;
  const char* why = "";  ///< kDiscard: what was wrong, for the log
  /// kFrame: the PDU inside `bytes` (function code onwards, without the CRC).
  [[nodiscard]] std::span<const std::uint8_t> pdu(std::span<const std::uint8_t> bytes) const noexcept {
    return size >= kRtuMinFrameBytes ? bytes.subspan(1, size - 3) : std::span<const std::uint8_t>{};
  }
};

/// Frames the first request in `bytes`, the bytes received since the line was last silent.
/// `silent` says the line has been quiet for 3.5 characters after the last of them: then an
/// incomplete frame is torn (kDiscard) and an unserved function's frame ends there.
[[nodiscard]] RtuFrame frame_rtu(std::span<const std::uint8_t> bytes, bool silent) noexcept;

// ---- Replies ----
// Replies are rendered into caller-owned buffers, allocation-free: the PDU first (by the
// register device), then wrapped for the wire (MBAP or unit + CRC).

/// The reply PDU of an executed request (function code, then per function: FC03/04/23 the byte
/// count and `read_values`, FC06 the request's echo, FC16 address and quantity). `read_values`
/// holds r.read.count registers. Returns the PDU size, 0 when `out` is too small.
[[nodiscard]] std::size_t render_reply(const ModbusRequest& r, std::span<const std::uint16_t> read_values,
                                       std::span<std::uint8_t> out) noexcept;
/// An exception reply PDU: the function code | 0x80 (also for codes 0x80..0xFF), the code.
[[nodiscard]] std::size_t render_exception(std::uint8_t function, ModbusException ex,
                                           std::span<std::uint8_t> out) noexcept;
/// MBAP header (transaction, protocol 0, length, unit) + PDU; returns the ADU size (0: no room).
[[nodiscard]] std::size_t wrap_tcp(std::uint16_t transaction, std::uint8_t unit, std::span<const std::uint8_t> pdu,
                                   std::span<std::uint8_t> out) noexcept;
/// Unit + PDU + CRC (low byte first); returns the ADU size (0: no room).
[[nodiscard]] std::size_t wrap_rtu(std::uint8_t unit, std::span<const std::uint8_t> pdu,
                                   std::span<std::uint8_t> out) noexcept;

/// Which registers of a map exist and who may write them.
class RegisterAccess {
 public:
  RegisterAccess(const RegisterMap& map, std::size_t axes);

  /// One past the highest address of the map: the size of a register image holding it all.
  [[nodiscard]] std::uint32_t size() const noexcept { return static_cast<std::uint32_t>(kind_.size()); }
  /// The exception a real drive gives for this request (kNone to execute it).
  [[nodiscard]] ModbusException check(const ModbusRequest& r) const noexcept;

 private:
  enum class Kind : std::uint8_t { kNone = 0, kReadOnly = 1, kReadWrite = 2 };
  [[nodiscard]] bool all(const codec::Block& b, bool need_write, bool input_only) const noexcept;

  std::vector<Kind> kind_;
  std::uint16_t control_ = 0;
};

}  // namespace qservo::sim
