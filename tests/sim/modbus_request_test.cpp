// The server's request parsing and access rules, on PDUs written out byte by byte from the
// Modbus application protocol spec.
#include "qservo/sim/modbus_request.hpp"

#include <gtest/gtest.h>

#include <array>
#include <vector>

namespace qservo::sim {
namespace {

// The parsed request points into the PDU: keep the bytes alive for as long as it is used.
using Pdu = std::vector<std::uint8_t>;
ParsedRequest parse(const Pdu& pdu) { return parse_request(pdu); }

TEST(ModbusRequest, ParsesTheServedFunctions) {
  const Pdu b03{0x03, 0x00, 0x20, 0x00, 0x10}, b06{0x06, 0x00, 0x40, 0x01, 0x2C},
      b16{0x10, 0x00, 0x00, 0x00, 0x02, 0x04, 0x00, 0x01, 0xAB, 0xCD},
      b23{0x17, 0x00, 0x20, 0x00, 0x04, 0x00, 0x00, 0x00, 0x01, 0x02, 0x00, 0x05};
  const auto fc03 = parse(b03);
  EXPECT_EQ(fc03.error, ModbusException::kNone);
  EXPECT_EQ(fc03.request.read.start, 32);
  EXPECT_EQ(fc03.request.read.count, 16);
  EXPECT_EQ(fc03.request.write.count, 0);
  const auto fc06 = parse(b06);
  EXPECT_EQ(fc06.request.write.start, 64);
  EXPECT_EQ(fc06.request.value(0), 300);
  const auto fc16 = parse(b16);
  EXPECT_EQ(fc16.error, ModbusException::kNone);
  EXPECT_EQ(fc16.request.write.count, 2);
  EXPECT_EQ(fc16.request.value(1), 0xABCD);
  const auto fc23 = parse(b23);
  EXPECT_EQ(fc23.error, ModbusException::kNone);
  EXPECT_EQ(fc23.request.read.start, 32);
  EXPECT_EQ(fc23.request.read.count, 4);
  EXPECT_EQ(fc23.request.write.start, 0);
  EXPECT_EQ(fc23.request.value(0), 5);
}

TEST(ModbusRequest, MalformedRequestsAreIllegalValuesOrFunctions) {
  EXPECT_EQ(parse({0x01, 0x00, 0x00, 0x00, 0x01}).error, ModbusException::kIllegalFunction);  // coils
  EXPECT_EQ(parse({0x2B, 0x0E}).error, ModbusException::kIllegalFunction);
  EXPECT_EQ(parse({0x03, 0x00, 0x00, 0x00, 0x00}).error, ModbusException::kIllegalDataValue);  // zero count
  EXPECT_EQ(parse({0x03, 0x00, 0x00, 0x00, 0x7E}).error, ModbusException::kIllegalDataValue);  // 126 > 125
  EXPECT_EQ(parse({0x10, 0x00, 0x00, 0x00, 0x02, 0x03, 0, 1, 2}).error, ModbusException::kIllegalDataValue);
  EXPECT_EQ(parse({0x17, 0x00, 0x20, 0x00, 0x04, 0x00, 0x00, 0x00, 0x7A, 0xF4}).error,
            ModbusException::kIllegalDataValue);
  EXPECT_EQ(parse({}).error, ModbusException::kIllegalDataValue);
}

// MBAP frames written out from the Messaging on TCP/IP Implementation Guide V1.0b §3.1.3.
Pdu adu(std::uint16_t protocol, std::uint16_t length, const Pdu& pdu) {
  Pdu b{0x12,
        0x34,
        static_cast<std::uint8_t>(protocol >> 8),
        static_cast<std::uint8_t>(protocol & 0xFF),
        static_cast<std::uint8_t>(length >> 8),
        static_cast<std::uint8_t>(length & 0xFF),
        0x01};
  b.insert(b.end(), pdu.begin(), pdu.end());
  return b;
}

TEST(ModbusTcpFraming, AWellFormedFrameIsFramedByItsLengthField) {
  const Pdu fc03 = adu(0, 6, {0x03, 0x00, 0x20, 0x00, 0x04});
  for (std::size_t n = 0; n < fc03.size(); ++n) {
    SCOPED_TRACE(n);
    EXPECT_EQ(frame_tcp(std::span(fc03).first(n)).status, FrameStatus::kIncomplete) << "a valid prefix waits";
  }
  Pdu two = fc03;
  two.insert(two.end(), fc03.begin(), fc03.end());
  const TcpFrame f = frame_tcp(two);
  EXPECT_EQ(f.status, FrameStatus::kFrame);
  EXPECT_EQ(f.size, 12u) << "only the first of two pipelined requests";
  EXPECT_EQ(f.transaction, 0x1234);
  EXPECT_EQ(f.unit, 1);
  // Unserved functions are framed by the length field alone (and answered with exception 1).
  EXPECT_EQ(frame_tcp(adu(0, 6, {0x41, 1, 2, 3, 4})).size, 12u);
  EXPECT_EQ(frame_tcp(adu(0, 2, {0x81})).size, 8u);
  EXPECT_EQ(frame_tcp(adu(0, 9, {0x10, 0x00, 0x40, 0x00, 0x01, 0x02, 0x00, 0xC8})).status, FrameStatus::kFrame);
  const TcpFrame fc23 =
      frame_tcp(adu(0, 14, {0x17, 0x00, 0x20, 0x00, 0x01, 0x00, 0x40, 0x00, 0x01, 0x02, 0x00, 0xC8, 0x00}));
  EXPECT_EQ(fc23.status, FrameStatus::kMalformed) << "FC23 with 2 data bytes is 12 bytes, not 13";
}

TEST(ModbusTcpFraming, MalformedFramingIsRefusedAsEarlyAsTheBytesTell) {
  EXPECT_EQ(frame_tcp(Pdu{0, 0, 0, 1}).status, FrameStatus::kMalformed) << "protocol id after 4 bytes";
  EXPECT_EQ(frame_tcp(Pdu{0, 0, 0x80, 0}).status, FrameStatus::kMalformed);
  EXPECT_EQ(frame_tcp(Pdu{0, 0, 0, 0, 0, 1}).status, FrameStatus::kMalformed) << "length 1";
  EXPECT_EQ(frame_tcp(Pdu{0, 0, 0, 0, 0, 0}).status, FrameStatus::kMalformed) << "length 0";
  EXPECT_EQ(frame_tcp(Pdu{0, 0, 0, 0, 0, 255}).status, FrameStatus::kMalformed) << "length 255";
  EXPECT_EQ(frame_tcp(Pdu{0, 0, 0, 0, 0xFF, 0xFF}).status, FrameStatus::kMalformed);
  EXPECT_EQ(frame_tcp(Pdu{0, 0, 0, 0, 0, 254}).status, FrameStatus::kIncomplete) << "254 is the largest";
  EXPECT_EQ(frame_tcp(adu(0, 8, {0x03})).status, FrameStatus::kMalformed) << "FC03 is 5 bytes: known from its code";
  EXPECT_EQ(frame_tcp(adu(0, 5, {0x03, 0, 0, 0})).status, FrameStatus::kMalformed);
  EXPECT_EQ(frame_tcp(adu(0, 12, {0x10, 0x00, 0x40, 0x00, 0x01})).status, FrameStatus::kIncomplete)
      << "FC16's size is known once its byte count came";
  EXPECT_EQ(frame_tcp(adu(0, 12, {0x10, 0x00, 0x40, 0x00, 0x01, 0x02})).status, FrameStatus::kMalformed);
  EXPECT_EQ(frame_tcp(adu(0, 9, {0x10, 0x00, 0x40})).status, FrameStatus::kIncomplete);
  EXPECT_EQ(frame_tcp(adu(0, 4, {0x10, 0x00, 0x40, 0x00, 0x01, 0x02})).status, FrameStatus::kMalformed)
      << "a length too short to hold FC16's byte count";
}

TEST(ModbusRequest, AccessFollowsTheRegisterMap) {
  const RegisterAccess access(RegisterMap{}, 3);
  EXPECT_EQ(access.size(), 66u);
  auto check = [&](const Pdu& pdu) {
    const auto p = parse(pdu);
    return p.error != ModbusException::kNone ? p.error : access.check(p.request);
  };
  EXPECT_EQ(check({0x03, 0x00, 0x00, 0x00, 0x0E}), ModbusException::kNone);                // command block
  EXPECT_EQ(check({0x03, 0x00, 0x20, 0x00, 0x10}), ModbusException::kNone);                // feedback block
  EXPECT_EQ(check({0x03, 0x00, 0x40, 0x00, 0x02}), ModbusException::kNone);                // watchdog, version
  EXPECT_EQ(check({0x03, 0x00, 0x00, 0x00, 0x0F}), ModbusException::kIllegalDataAddress);  // runs into 14
  EXPECT_EQ(check({0x03, 0x00, 0x42, 0x00, 0x01}), ModbusException::kIllegalDataAddress);  // past the map
  EXPECT_EQ(check({0x04, 0x00, 0x20, 0x00, 0x10}), ModbusException::kNone);                // FC04 feedback
  EXPECT_EQ(check({0x04, 0x00, 0x41, 0x00, 0x01}), ModbusException::kNone);                // FC04 map version
  EXPECT_EQ(check({0x04, 0x00, 0x00, 0x00, 0x01}), ModbusException::kIllegalDataAddress);  // control is no input
  EXPECT_EQ(check({0x06, 0x00, 0x20, 0x00, 0x00}), ModbusException::kIllegalDataAddress);  // status is read-only
  EXPECT_EQ(check({0x06, 0x00, 0x00, 0x00, 0x07}), ModbusException::kNone);
  EXPECT_EQ(check({0x06, 0x00, 0x00, 0x00, 0x08}), ModbusException::kIllegalDataValue);  // undefined control bit
  EXPECT_EQ(check({0x10, 0x00, 0x00, 0x00, 0x01, 0x02, 0x80, 0x01}), ModbusException::kIllegalDataValue);
  EXPECT_EQ(check({0x17, 0x00, 0x20, 0x00, 0x04, 0x00, 0x20, 0x00, 0x01, 0x02, 0x00, 0x05}),
            ModbusException::kIllegalDataAddress);  // FC23 writing status
}

TEST(ModbusRequest, GapsInsideTheCycleBlocksBelongToThem) {
  RegisterMap m;
  m.axis_stride = 6;  // axis i at 2 + 6i: registers 6, 7 of each command stride are gaps
  m.status = 40;
  m.fault_code = 41;
  m.heartbeat_echo = 42;
  m.axis_count = 43;
  m.actual_pos = 44;
  m.actual_vel = 46;
  const RegisterAccess access(m, 2);
  auto check = [&](const Pdu& pdu) {
    const auto p = parse(pdu);
    return p.error != ModbusException::kNone ? p.error : access.check(p.request);
  };
  EXPECT_EQ(check({0x03, 0x00, 0x28, 0x00, 0x0C}), ModbusException::kNone);                // 40..51, gap 48, 49
  EXPECT_EQ(check({0x06, 0x00, 0x06, 0x00, 0x01}), ModbusException::kNone);                // command gap: ignored write
  EXPECT_EQ(check({0x06, 0x00, 0x30, 0x00, 0x01}), ModbusException::kIllegalDataAddress);  // feedback gap: read-only
  EXPECT_EQ(check({0x03, 0x00, 0x0E, 0x00, 0x01}), ModbusException::kIllegalDataAddress);  // between the blocks
}

// ---- RTU framing and reply rendering ----

Pdu with_crc(Pdu b) {
  const std::uint16_t c = crc16(b);
  b.push_back(static_cast<std::uint8_t>(c & 0xFF));
  b.push_back(static_cast<std::uint8_t>(c >> 8));
  return b;
}

TEST(RtuFraming, CrcGoldenValue) {
  // Modbus over serial line V1.02 and every Modbus tool: 01 03 00 00 00 0A -> C5 CD on the wire.
  const Pdu read10{0x01, 0x03, 0x00, 0x00, 0x00, 0x0A};
  EXPECT_EQ(crc16(read10), 0xCDC5);
  const Pdu framed = with_crc(read10);
  EXPECT_EQ(framed[6], 0xC5);
  EXPECT_EQ(framed[7], 0xCD);
  // CRC-16/MODBUS check value of "123456789".
  const Pdu check{'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(crc16(check), 0x4B37);
}

TEST(RtuFraming, FramesByTheImpliedLengthWithoutWaitingForSilence) {
  const Pdu fc03 = with_crc({0x02, 0x03, 0x60, 0x41, 0x00, 0x2D});
  const RtuFrame f = frame_rtu(fc03, false);
  ASSERT_EQ(f.status, RtuStatus::kFrame);
  EXPECT_EQ(f.size, 8u);
  EXPECT_EQ(f.unit, 2);
  const auto pdu = f.pdu(fc03);
  ASSERT_EQ(pdu.size(), 5u);
  EXPECT_EQ(pdu[0], 0x03);
  // FC16 and FC23 from their byte counts; a second frame behind the first stays for later.
  Pdu two = with_crc({0x03, 0x10, 0x60, 0x7A, 0x00, 0x02, 0x04, 0x00, 0x00, 0x01, 0x00});
  const std::size_t first = two.size();
  const Pdu next = with_crc({0x01, 0x17, 0x60, 0x41, 0x00, 0x2D, 0x60, 0x7A, 0x00, 0x02, 0x04, 0, 0, 0, 1});
  two.insert(two.end(), next.begin(), next.end());
  const RtuFrame a = frame_rtu(two, false);
  ASSERT_EQ(a.status, RtuStatus::kFrame);
  EXPECT_EQ(a.size, first);
  EXPECT_EQ(a.unit, 3);
  const RtuFrame b = frame_rtu(std::span<const std::uint8_t>(two).subspan(first), false);
  ASSERT_EQ(b.status, RtuStatus::kFrame);
  EXPECT_EQ(b.size, next.size());
  EXPECT_EQ(b.unit, 1);
}

TEST(RtuFraming, WaitsForTheRestThenCallsATornFrameAtTheSilence) {
  const Pdu fc16 = with_crc({0x01, 0x10, 0x60, 0x7A, 0x00, 0x02, 0x04, 0x00, 0x00, 0x01, 0x00});
  for (std::size_t n = 0; n < fc16.size(); ++n) {
    const std::span<const std::uint8_t> part(fc16.data(), n);
    EXPECT_EQ(frame_rtu(part, false).status, RtuStatus::kIncomplete) << n << " bytes";
    if (n > 0) {
      EXPECT_EQ(frame_rtu(part, true).status, RtuStatus::kDiscard) << n << " bytes, then silence";
    }
  }
  EXPECT_EQ(frame_rtu(fc16, false).status, RtuStatus::kFrame);
}

TEST(RtuFraming, ABadCrcIsDiscardedWhole) {
  Pdu fc03 = with_crc({0x01, 0x03, 0x00, 0x00, 0x00, 0x0A});
  fc03[7] ^= 0x01;
  const RtuFrame f = frame_rtu(fc03, false);
  EXPECT_EQ(f.status, RtuStatus::kDiscard);
  EXPECT_EQ(f.size, fc03.size());
  EXPECT_STREQ(f.why, "a bad CRC");
  // A flipped data bit is caught the same way.
  Pdu flipped = with_crc({0x01, 0x03, 0x00, 0x00, 0x00, 0x0A});
  flipped[3] ^= 0x10;
  EXPECT_EQ(frame_rtu(flipped, false).status, RtuStatus::kDiscard);
}

TEST(RtuFraming, AnUnservedFunctionEndsAtTheSilence) {
  // FC01 (read coils) implies no length here: the frame is what came before the silence, so
  // the device can answer it with exception 1.
  const Pdu fc01 = with_crc({0x05, 0x01, 0x00, 0x00, 0x00, 0x08});
  EXPECT_EQ(frame_rtu(fc01, false).status, RtuStatus::kIncomplete);
  const RtuFrame f = frame_rtu(fc01, true);
  ASSERT_EQ(f.status, RtuStatus::kFrame);
  EXPECT_EQ(f.unit, 5);
  EXPECT_EQ(f.pdu(fc01)[0], 0x01);
  const Pdu garbage{0x05, 0x01, 0x00};
  EXPECT_EQ(frame_rtu(garbage, true).status, RtuStatus::kDiscard);
  const Pdu oversized(300, 0x41);
  EXPECT_EQ(frame_rtu(oversized, true).status, RtuStatus::kDiscard);
}

TEST(ReplyRendering, PdusAndTheirWireWrappings) {
  const Pdu b03{0x03, 0x60, 0x41, 0x00, 0x02};
  const ParsedRequest r03 = parse(b03);
  const std::uint16_t values[] = {0x0237, 0xFFFE};
  std::array<std::uint8_t, kMaxPduBytes> out{};
  ASSERT_EQ(render_reply(r03.request, values, out), 6u);
  EXPECT_EQ(Pdu(out.begin(), out.begin() + 6), (Pdu{0x03, 0x04, 0x02, 0x37, 0xFF, 0xFE}));
  const Pdu b06{0x06, 0x60, 0x40, 0x00, 0x0F};
  ASSERT_EQ(render_reply(parse(b06).request, {}, out), 5u);
  EXPECT_EQ(Pdu(out.begin(), out.begin() + 5), b06) << "FC06 echoes the request";
  const Pdu b16{0x10, 0x60, 0x7A, 0x00, 0x02, 0x04, 0x00, 0x00, 0x01, 0x00};
  ASSERT_EQ(render_reply(parse(b16).request, {}, out), 5u);
  EXPECT_EQ(Pdu(out.begin(), out.begin() + 5), (Pdu{0x10, 0x60, 0x7A, 0x00, 0x02}));
  ASSERT_EQ(render_exception(0x06, ModbusException::kIllegalDataAddress, out), 2u);
  EXPECT_EQ(out[0], 0x86);
  EXPECT_EQ(out[1], 0x02);
  ASSERT_EQ(render_exception(0x81, ModbusException::kIllegalFunction, out), 2u);
  EXPECT_EQ(out[0], 0x81) << "a reserved code keeps its high bit";

  const Pdu ex{0x83, 0x0B};
  std::array<std::uint8_t, kMaxTcpAduBytes> adu{};
  ASSERT_EQ(wrap_tcp(0x1234, 7, ex, adu), 9u);
  EXPECT_EQ(Pdu(adu.begin(), adu.begin() + 9), (Pdu{0x12, 0x34, 0x00, 0x00, 0x00, 0x03, 0x07, 0x83, 0x0B}));
  const Pdu req{0x03, 0x00, 0x00, 0x00, 0x0A};
  ASSERT_EQ(wrap_rtu(1, req, adu), 8u);
  EXPECT_EQ(Pdu(adu.begin(), adu.begin() + 8), (Pdu{0x01, 0x03, 0x00, 0x00, 0x00, 0x0A, 0xC5, 0xCD}));
  std::array<std::uint8_t, 4> small{};
  EXPECT_EQ(wrap_rtu(1, req, small), 0u) << "no room";
}

}  // namespace
}  // namespace qservo::sim
