#pragma once
// How long the Modbus driver waits, derived once from the control period, the register map
// and the transport (pure arithmetic; the driver applies it to libmodbus).
//
// Conventions:
//  - The wire limit is the rate at which one cycle (FC23, or FC16 then FC03 for a drive
//    without FC23) fills the serial line: frames plus a 3.5-character gap after each
//    (register_codec.hpp, docs/reference/generic-register-map.md). TCP has no wire limit here (0 = none).
//  - The response timeout of a request counts from the call, and libmodbus's write() returns
//    before the request is on the wire (docs/reference/modbus-and-serial.md), so it covers the request's transmission,
//    the gap, the device's turnaround and the reply's transmission. It is the larger of
//    kPeriodBudget of the period (the call returns inside its cycle) and the time the reply is
//    due plus kTurnaround (a rate just under the wire limit still gets its replies).
//    With FC16 + FC03 the cycle's budget is split between the two requests in proportion
//    to their time on the wire.
//  - The byte timeout bounds silence inside one reply: a few characters on a serial line
//    (the spec's t1.5 is 0.75 ms above 19200 baud; operating systems and USB adapters add
//    more, so never below kMinByteTimeout), never longer than the response timeout. On TCP
//    it is off (0): the whole reply must arrive within the response timeout (with the
//    default 500 ms a partial reply stalled a call for 501 ms, docs/reference/modbus-and-serial.md).
#include <chrono>
#include <cstddef>

#include "qservo/base/expected.hpp"
#include "qservo/protocol/register_codec.hpp"
#include "qservo/protocol/transport.hpp"

namespace qservo::drivers {

/// Share of the period one cycle's requests may take before they time out.
inline constexpr double kPeriodBudget = 0.9;
/// What a drive (and the operating systems on both ends) may take between the end of a request
/// and the start of its reply [s]. Drives answer within a few hundred µs to a few ms; a loaded
/// host adds its wake-up latency.
inline constexpr double kTurnaround = 1.0e-3;
/// Floor of the inter-byte timeout on a serial line [s].
inline constexpr double kMinByteTimeout = 1.0e-3;
/// Characters of silence inside a reply the byte timeout allows.
inline constexpr double kByteTimeoutChars = 8.0;

struct RequestTiming {
  std::chrono::microseconds response_timeout{0};  ///< per request, from the call
  std::chrono::microseconds byte_timeout{0};      ///< between bytes of a reply; 0 = off
};

struct LinkTiming {
  double period_s = 0.0;       ///< 1 / rate_hz [s]
  codec::WireCycle wire{};     ///< one cycle on the serial line (zero on TCP)
  double wire_limit_hz = 0.0;  ///< the highest rate the line carries; 0 = no limit (TCP)
  double gap_s = 0.0;          ///< silence the master keeps between frames [s] (0 on TCP)
  RequestTiming exchange{};    ///< FC23, or the FC16 of a split cycle
  RequestTiming read{};        ///< the FC03 of a split cycle
};

/// The timing of one control cycle, or an error (kInvalid, field "rate_hz") when the rate is
/// above the wire limit: the message gives the limit. Also refuses blocks that do not fit one
/// request (field "registers").
[[nodiscard]] Expected<LinkTiming> link_timing(const RegisterMap& map, std::size_t axes, const TransportSpec& transport,
                                               double rate_hz);

}  // namespace qservo::drivers
