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

#include "qservo/core/device_model.hpp"
#include "qservo/core/register_codec.hpp"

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
  codec::Block read{};                ///< registers read (FC03, FC04, FC23)
  codec::Block write{};               ///< registers written (FC06, FC16, FC23)
  std::span<const std::uint8_t> values; ///< the written values, big-endian, 2 bytes each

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
