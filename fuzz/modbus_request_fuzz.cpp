// Fuzz target: the simulated device's Modbus request path on bytes a TCP client sends: the
// MBAP framer over a stream of pipelined requests, then the PDU parser and the register map's
// access rules on each framed request; the same bytes as an RTU line (frame_rtu, with the line
// silent after the last byte), each good frame's PDU through the parser and its reply
// rendered and wrapped back; and the PDU parser alone on arbitrary bytes.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz_check.hpp"
#include "qservo/sim/modbus_request.hpp"

namespace {

using qservo::sim::FrameStatus;
using qservo::sim::ModbusException;

void check_request(std::span<const std::uint8_t> pdu) {
  static const qservo::sim::RegisterAccess access(qservo::RegisterMap{}, 3);
  const qservo::sim::ParsedRequest p = qservo::sim::parse_request(pdu);
  if (p.error != ModbusException::kNone) return;
  const auto& r = p.request;
  QSERVO_FUZZ_CHECK(r.values.size() == 2u * r.write.count);
  QSERVO_FUZZ_CHECK(r.values.empty() ||
                    (r.values.data() >= pdu.data() && r.values.data() + r.values.size() <= pdu.data() + pdu.size()));
  unsigned sum = 0;
  for (std::size_t i = 0; i < r.write.count; ++i) sum += r.value(i);
  (void)sum;
  const ModbusException e = access.check(r);
  if (e == ModbusException::kNone) {
    // What the server then touches must lie inside the register image it sized from the map.
    QSERVO_FUZZ_CHECK(r.read.count == 0 || r.read.end() <= access.size());
    QSERVO_FUZZ_CHECK(r.write.count == 0 || r.write.end() <= access.size());
  }
}

// The bytes as received on an RTU line, the line silent after the last: frames one after
// another, a discarded prefix dropped as the server does after a silence (here: at once).
void check_rtu(std::span<const std::uint8_t> line) {
  std::span<const std::uint8_t> rest = line;
  while (!rest.empty()) {
    const qservo::sim::RtuFrame f = qservo::sim::frame_rtu(rest, true);
    QSERVO_FUZZ_CHECK(f.status != qservo::sim::RtuStatus::kIncomplete);  // silent: nothing to wait for
    if (f.status == qservo::sim::RtuStatus::kDiscard) {
      QSERVO_FUZZ_CHECK(*f.why != '\0');
      break;
    }
    QSERVO_FUZZ_CHECK(f.size >= qservo::sim::kRtuMinFrameBytes && f.size <= qservo::sim::kRtuMaxFrameBytes &&
                      f.size <= rest.size());
    QSERVO_FUZZ_CHECK(qservo::sim::crc16(rest.first(f.size)) == 0);  // a good CRC leaves a zero remainder
    const auto pdu = f.pdu(rest);
    check_request(pdu);
    // The reply path: an exception for the function, wrapped for the line, fits its buffer.
    std::array<std::uint8_t, qservo::sim::kRtuMaxFrameBytes> out{};
    std::array<std::uint8_t, 8> ex{};
    const std::size_t n =
        qservo::sim::render_exception(pdu.empty() ? 0 : pdu[0], ModbusException::kIllegalFunction, ex);
    QSERVO_FUZZ_CHECK(n == 2);
    const std::size_t w = qservo::sim::wrap_rtu(f.unit, std::span<const std::uint8_t>(ex.data(), n), out);
    QSERVO_FUZZ_CHECK(w == n + 3 && qservo::sim::crc16(std::span<const std::uint8_t>(out.data(), w)) == 0);
    rest = rest.subspan(f.size);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> all(data, size);
  std::span<const std::uint8_t> stream = all;
  while (!stream.empty()) {
    const qservo::sim::TcpFrame f = qservo::sim::frame_tcp(stream);
    if (f.status != FrameStatus::kFrame) {
      QSERVO_FUZZ_CHECK(f.status == FrameStatus::kIncomplete ? stream.size() < qservo::sim::kMaxTcpAduBytes
                                                             : *f.why != '\0');
      break;
    }
    QSERVO_FUZZ_CHECK(f.size > qservo::sim::kMbapBytes && f.size <= qservo::sim::kMaxTcpAduBytes &&
                      f.size <= stream.size());
    const auto pdu = stream.subspan(qservo::sim::kMbapBytes, f.size - qservo::sim::kMbapBytes);
    // A served function's framed PDU has exactly the size it gives itself.
    const int implied = qservo::sim::implied_pdu_size(pdu);
    QSERVO_FUZZ_CHECK(implied == 0 || implied == static_cast<int>(pdu.size()));
    check_request(pdu);
    stream = stream.subspan(f.size);
  }
  check_request(all);
  check_rtu(all);
  return 0;
}
