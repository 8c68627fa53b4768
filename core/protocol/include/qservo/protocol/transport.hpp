#pragma once
// How the host reaches a device and where its registers are: the transport (Modbus TCP,
// Modbus RTU, or the in-process simulator) and the register map. Value types plus the one
// place their rules live (validate), shared by the device file loader, the driver and the
// simulator, so a rule such as the baud range is written once.
//
// Conventions:
//  - Register addresses are 0-based holding registers (docs/reference/generic-register-map.md, map `generic` version
//  1).
//  - Serial rates are the standard ones libmodbus knows (a rate it does not know silently
//    becomes 9600: docs/reference/modbus-and-serial.md), so any other rate is refused here, before contact.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "qservo/base/expected.hpp"

namespace qservo {

/// Register word order for 32-bit values.
enum class WordOrder : std::uint8_t {
  kHighFirst = 0,  ///< high word at the lower address (Modbus convention, the default)
  kLowFirst = 1,   ///< low word first
};

/// Register addresses (0-based holding registers) of a device's map. The `generic` map
/// (version 1, docs/reference/generic-register-map.md) is the default; an inline map in the device file may move any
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
  bool fc23 = true;                        ///< the drive has FC23 (write and read in one request); else FC16 then FC03
  double position_units_per_deg = 1000.0;  ///< register units per degree of position (1000: mdeg)
  double velocity_units_per_dps = 1000.0;  ///< register units per degree per second (1000: mdeg/s)
};

/// The version `map_version` reports for the map `generic` (and an inline map modelled on it).
inline constexpr std::uint16_t kGenericMapVersion = 1;

/// How the host reaches the device.
enum class TransportKind : std::uint8_t {
  kModbusTcp = 0,      ///< host:port
  kModbusRtu = 1,      ///< serial device at baud/parity/data/stop bits
  kSim = 2,            ///< in-process simulated device
  kSimpleBgc = 3,      ///< a SimpleBGC gimbal controller (BaseCam serial API v2) on a serial device, 8N1
  kMavlinkGimbal = 4,  ///< a MAVLink gimbal device (Gimbal Protocol v2) over UDP (host:port) or a serial device
  kPelcoD = 5,         ///< a Pelco-D pan-tilt head on RS-485 (serial device, 8N1, address)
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
  bool rs485 = false;              ///< RTU: put the port in the kernel's RS-485 mode (TIOCSRS485)
  /// mavlink_gimbal: true when the gimbal is reached over UDP at host:port, false for the
  /// serial `device` at `baud` (8N1).
  bool udp = false;
  std::uint8_t address = 1;  ///< pelco_d: the head's address, 1..255
};

/// Whether the transport is a byte stream on a serial device (Modbus RTU, SimpleBGC, Pelco-D,
/// MAVLink over serial), whose rate the wire limits.
[[nodiscard]] bool is_serial(const TransportSpec& transport) noexcept;

/// The serial rates a device file, qservo-sim and the driver accept (those termios and
/// libmodbus 3.1.6 know) [baud].
[[nodiscard]] std::span<const std::uint32_t> standard_bauds() noexcept;
[[nodiscard]] bool is_standard_baud(std::uint32_t baud) noexcept;

/// Checks a transport: unit id 1..247; for RTU a device path, a standard baud, parity N/E/O,
/// 7 or 8 data bits, 1 or 2 stop bits; for the other serial kinds a device path and a standard
/// baud (8N1: their protocols define no other format); for UDP a port. Field paths are
/// relative ("baud").
[[nodiscard]] Expected<TransportSpec> validate(TransportSpec transport);

/// The highest control rate [Hz] the transport carries for this map and axis count (the wire
/// limit of docs/reference/generic-register-map.md: on RTU one cycle, FC23 or FC16 + FC03, plus two 3.5-character
/// gaps); 0 = no limit (Modbus TCP, the in-process simulator).
[[nodiscard]] double wire_limit_hz(const RegisterMap& map, std::size_t axes, const TransportSpec& transport) noexcept;
/// The rate if the wire carries it, else an error on field "rate_hz" whose message gives the
/// limit and what it was computed for.
[[nodiscard]] Expected<double> check_rate(const RegisterMap& map, std::size_t axes, const TransportSpec& transport,
                                          double rate_hz);

/// Checks that a register map for `axes` axes has no two fields on one register, stays
/// within the 16-bit address space and has positive, finite scales (at most 1e6 per degree).
/// Field paths are relative ("axis_stride").
[[nodiscard]] Expected<RegisterMap> validate(RegisterMap map, std::size_t axes);

}  // namespace qservo
