// Golden values for the register codec: packing, frame sizes and the wire limit, worked out by
// hand from the Modbus specs (numbers in the comments), not from the code under test.
#include "qservo/protocol/register_codec.hpp"

#include <gtest/gtest.h>

#include <array>
#include <limits>
#include <numbers>

#include "qservo/base/units.hpp"

namespace qservo::codec {
namespace {

TEST(RegisterCodec, PacksInt32InBothWordOrders) {
  // 30000 = 0x00007530, -10000 = 0xFFFFD8F0, 123456789 = 0x075BCD15, INT32_MIN = 0x80000000.
  static_assert(split_i32(30000, WordOrder::kHighFirst).first == 0x0000);
  EXPECT_EQ(split_i32(30000, WordOrder::kHighFirst).second, 0x7530);
  EXPECT_EQ(split_i32(-10000, WordOrder::kHighFirst).first, 0xFFFF);
  EXPECT_EQ(split_i32(-10000, WordOrder::kHighFirst).second, 0xD8F0);
  EXPECT_EQ(split_i32(-10000, WordOrder::kLowFirst).first, 0xD8F0);
  EXPECT_EQ(split_i32(-10000, WordOrder::kLowFirst).second, 0xFFFF);
  EXPECT_EQ(split_i32(123456789, WordOrder::kHighFirst).first, 0x075B);
  EXPECT_EQ(split_i32(123456789, WordOrder::kHighFirst).second, 0xCD15);
  EXPECT_EQ(split_i32(std::numeric_limits<std::int32_t>::min(), WordOrder::kHighFirst).first, 0x8000);
  EXPECT_EQ(join_i32({0xFFFF, 0xFFFF}, WordOrder::kHighFirst), -1);
  EXPECT_EQ(join_i32({0xD8F0, 0xFFFF}, WordOrder::kLowFirst), -10000);
  EXPECT_EQ(join_i32({0x8000, 0x0000}, WordOrder::kHighFirst), std::numeric_limits<std::int32_t>::min());
  EXPECT_EQ(join_i32({0x7FFF, 0xFFFF}, WordOrder::kHighFirst), std::numeric_limits<std::int32_t>::max());
  for (const std::int32_t v : {0, 1, -1, 65535, 65536, -65536, -123456789})
    for (const WordOrder o : {WordOrder::kHighFirst, WordOrder::kLowFirst}) EXPECT_EQ(join_i32(split_i32(v, o), o), v);
}

TEST(RegisterCodec, MillidegreesRoundAndSaturate) {
  EXPECT_EQ(rad_to_mdeg(std::numbers::pi / 2), 90000);
  EXPECT_EQ(rad_to_mdeg(-std::numbers::pi), -180000);
  EXPECT_EQ(rad_to_mdeg(0.0004 * kRadPerDeg), 0);  // 0.4 mdeg
  EXPECT_EQ(rad_to_mdeg(0.0006 * kRadPerDeg), 1);  // 0.6 mdeg
  EXPECT_EQ(rad_to_mdeg(-0.0006 * kRadPerDeg), -1);
  EXPECT_EQ(rad_to_mdeg(1e10), std::numeric_limits<std::int32_t>::max());
  EXPECT_EQ(rad_to_mdeg(-1e10), std::numeric_limits<std::int32_t>::min());
  EXPECT_EQ(rad_to_mdeg(std::numeric_limits<double>::quiet_NaN()), 0);
  EXPECT_DOUBLE_EQ(mdeg_to_rad(180000), std::numbers::pi);
}

TEST(RegisterCodec, CycleBlocksOfTheGenericMap) {
  const RegisterMap m;  // generic
  // docs/reference/generic-register-map.md: write 0..1+4n, read 32..35+4n.
  EXPECT_EQ(command_block(m, 3).start, 0);
  EXPECT_EQ(command_block(m, 3).count, 14);
  EXPECT_EQ(feedback_block(m, 3).start, 32);
  EXPECT_EQ(feedback_block(m, 3).count, 16);
  EXPECT_EQ(command_block(m, 2).count, 10);
  EXPECT_EQ(feedback_block(m, 2).count, 12);
}

TEST(RegisterCodec, EncodesCommandsAndStatesAtTheirAddresses) {
  RegisterMap m;
  m.word_order = WordOrder::kLowFirst;
  std::array<std::uint16_t, 70> regs{};
  const RegisterImage img{regs, 0};
  DeviceCommand c;
  c.control = 5;
  c.heartbeat = 0xBEEF;
  c.position_rad[1] = -10.0 * kRadPerDeg;  // -10000 mdeg at 6,7
  c.velocity_rad_s[2] = 1.0 * kRadPerDeg;  // 1000 mdeg/s at 12,13
  ASSERT_TRUE(encode_command(m, 3, c, img));
  EXPECT_EQ(regs[0], 5);
  EXPECT_EQ(regs[1], 0xBEEF);
  EXPECT_EQ(regs[6], 0xD8F0);
  EXPECT_EQ(regs[7], 0xFFFF);
  EXPECT_EQ(regs[12], 1000);
  EXPECT_EQ(regs[13], 0);
  DeviceCommand back;
  ASSERT_TRUE(decode_command(m, 3, ConstRegisterImage{regs, 0}, back));
  EXPECT_EQ(back.heartbeat, 0xBEEF);
  EXPECT_DOUBLE_EQ(back.position_rad[1], c.position_rad[1]);

  DeviceFeedback s;
  s.status = 0x11;
  s.fault = FaultCode::kLimit;
  s.heartbeat_echo = 7;
  s.axis_count = 3;
  s.position_rad[0] = std::numbers::pi / 2;  // 90000 = 0x00015F90 at 36,37 (low first)
  ASSERT_TRUE(encode_state(m, 3, s, img));
  EXPECT_EQ(regs[32], 0x11);
  EXPECT_EQ(regs[33], 3);
  EXPECT_EQ(regs[34], 7);
  EXPECT_EQ(regs[35], 3);
  EXPECT_EQ(regs[36], 0x5F90);
  EXPECT_EQ(regs[37], 0x0001);
  DeviceFeedback st;
  ASSERT_TRUE(decode_state(m, 3, ConstRegisterImage{regs, 0}, st));
  EXPECT_EQ(st.fault, FaultCode::kLimit);
  EXPECT_DOUBLE_EQ(st.position_rad[0], std::numbers::pi / 2);
}

TEST(RegisterCodec, RefusesImagesThatMissAField) {
  const RegisterMap m;
  std::array<std::uint16_t, 16> block{};
  DeviceFeedback s;
  // The feedback block alone, addressed from 32, holds a 3-axis state but not a 4-axis one.
  EXPECT_TRUE(encode_state(m, 3, s, RegisterImage{block, 32}));
  EXPECT_FALSE(encode_state(m, 4, s, RegisterImage{block, 32}));
  EXPECT_FALSE(decode_state(m, 3, ConstRegisterImage{block, 33}, s));
  DeviceCommand c;
  EXPECT_FALSE(encode_command(m, 3, c, RegisterImage{block, 32}));
}

TEST(RegisterCodec, RtuFrameSizes) {
  // unit + fc + fields + 2 CRC bytes (Modbus application protocol §6.3, .6, .12, .17).
  EXPECT_EQ(fc03_request_bytes(), 8u);
  EXPECT_EQ(fc03_reply_bytes(16), 37u);
  EXPECT_EQ(fc06_request_bytes(), 8u);
  EXPECT_EQ(fc16_request_bytes(14), 37u);
  EXPECT_EQ(fc16_reply_bytes(), 8u);
  // docs/reference/generic-register-map.md: FC23 request 13 + 2(2 + 4n), reply 5 + 2(4 + 4n); n = 3: 41 and 37.
  EXPECT_EQ(fc23_request_bytes(14), 41u);
  EXPECT_EQ(fc23_reply_bytes(16), 37u);
  EXPECT_EQ(exception_reply_bytes(), 5u);
}

TEST(RegisterCodec, CharactersAndGaps) {
  EXPECT_EQ(bits_per_char({115200, 'N', 8, 1}), 10u);
  EXPECT_EQ(bits_per_char({115200, 'E', 8, 1}), 11u);
  EXPECT_EQ(bits_per_char({115200, 'N', 8, 2}), 11u);
  EXPECT_EQ(bits_per_char({115200, 'O', 7, 1}), 10u);
  EXPECT_DOUBLE_EQ(inter_frame_gap_s({115200, 'N', 8, 1}), 1.75e-3);  // fixed above 19200
  EXPECT_DOUBLE_EQ(inter_frame_gap_s({38400, 'E', 8, 1}), 1.75e-3);
  EXPECT_NEAR(inter_frame_gap_s({19200, 'E', 8, 1}), 3.5 * 11 / 19200.0, 1e-15);  // 2.005 ms
  EXPECT_NEAR(inter_frame_gap_s({9600, 'N', 8, 1}), 3.5 * 10 / 9600.0, 1e-15);    // 3.646 ms
  EXPECT_NEAR(frame_time_s(78, {115200, 'N', 8, 1}), 6.7708333e-3, 1e-9);
}

TEST(RegisterCodec, WireLimitMatchesInterfacesMd) {
  const RegisterMap m;
  // docs/reference/modbus-and-serial.md: 3 axes at 115200 8N1: 78 bytes, 6.8 ms on the wire, 10.3 ms with the gaps,
  // ~97/s.
  const WireCycle c = fc23_cycle(m, 3, {115200, 'N', 8, 1});
  EXPECT_EQ(c.request_bytes + c.reply_bytes, 78u);
  EXPECT_NEAR(c.time_s, 6.7708333e-3 + 3.5e-3, 1e-9);
  EXPECT_NEAR(wire_limit_hz(m, 3, {115200, 'N', 8, 1}), 97.3631, 1e-3);
  // ... and about 234 at 1 Mbaud: 0.78 ms + 3.5 ms.
  EXPECT_NEAR(wire_limit_hz(m, 3, {1000000, 'N', 8, 1}), 1.0 / 4.28e-3, 1e-6);
  // 8E1 at 19200, 2 axes: 33 + 29 bytes × 11 bits, gaps 2 × 3.5 × 11 bits.
  EXPECT_NEAR(fc23_cycle(m, 2, {19200, 'E', 8, 1}).time_s, (62 * 11 + 77) / 19200.0, 1e-12);
  // Split FC16 + FC03: 37 + 8 + 8 + 37 bytes and four gaps.
  EXPECT_NEAR(split_cycle(m, 3, {115200, 'N', 8, 1}).time_s, 900 / 115200.0 + 4 * 1.75e-3, 1e-12);
}

TEST(RegisterCodec, AnInlineMapScalesEachQuantityAndOrdersItsWords) {
  // A drive that counts 0.01° and 0.1°/s, low word first (many PLCs and drives do).
  RegisterMap m;
  m.position_units_per_deg = 100.0;
  m.velocity_units_per_dps = 10.0;
  m.word_order = WordOrder::kLowFirst;
  DeviceCommand c;
  c.position_rad[0] = 12.34 * kRadPerDeg;   // 1234 units
  c.velocity_rad_s[0] = -0.5 * kRadPerDeg;  // -5 units = 0xFFFFFFFB
  std::array<std::uint16_t, 6> regs{};
  ASSERT_TRUE(encode_command(m, 1, c, RegisterImage{regs, 0}));
  EXPECT_EQ(regs[2], 1234);
  EXPECT_EQ(regs[3], 0);
  EXPECT_EQ(regs[4], 0xFFFB);
  EXPECT_EQ(regs[5], 0xFFFF);
  DeviceCommand back;
  ASSERT_TRUE(decode_command(m, 1, ConstRegisterImage{regs, 0}, back));
  EXPECT_NEAR(back.position_rad[0] * kDegPerRad, 12.34, 1e-12);
  EXPECT_NEAR(back.velocity_rad_s[0] * kDegPerRad, -0.5, 1e-12);
  // The generic scale is exactly the millidegree one.
  EXPECT_EQ(units_per_rad(1000.0), kMdegPerRad);
}

}  // namespace
}  // namespace qservo::codec
