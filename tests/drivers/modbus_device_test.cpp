// drivers::ModbusDevice on its own: what create() refuses before contact (the wire limit,
// blocks too large for one request), the timing it derives, and what configure() says about a
// port that is closed, a serial port already taken (TIOCEXCL) or one without RS-485 mode.
#include <gtest/gtest.h>

#include <cmath>

#include "device_rigs.hpp"
#include "qservo/drivers/link_timing.hpp"

namespace qservo::test {
namespace {

host::DeviceConfig gimbal() {
  auto cfg = host::load_device_file(kGimbal3);
  EXPECT_TRUE(cfg);
  return *cfg;
}

TransportSpec rtu(const std::string& device, std::uint32_t baud = 115200) {
  TransportSpec t;
  t.kind = TransportKind::kModbusRtu;
  t.device = device;
  t.baud = baud;
  return t;
}

TEST(LinkTiming, TheWireLimitOfThreeAxesAt115200IsAbout97Hz) {
  const auto cfg = gimbal();
  // FC23: request 13 + 2·14 = 41 bytes, reply 5 + 2·16 = 37 bytes, 10 bits each at 115200 baud
  // (6.771 ms), plus two 1.75 ms gaps: 10.271 ms, 97.36 Hz (docs/reference/generic-register-map.md,
  // docs/reference/modbus-and-serial.md).
  auto lt = drivers::link_timing(cfg.registers, 3, rtu("/dev/null"), 50.0);
  ASSERT_TRUE(lt) << lt.error().what();
  EXPECT_EQ(lt->wire.request_bytes, 41u);
  EXPECT_EQ(lt->wire.reply_bytes, 37u);
  EXPECT_NEAR(lt->wire_limit_hz, 1.0 / (78 * 10 / 115200.0 + 3.5e-3), 1e-9);
  EXPECT_NEAR(lt->wire_limit_hz, 97.36, 0.01);
  // At 50 Hz the budget (0.9 of 20 ms) rules; the byte timeout is the 1 ms floor (8 characters
  // are 0.69 ms).
  EXPECT_EQ(lt->exchange.response_timeout, std::chrono::microseconds(18000));
  EXPECT_EQ(lt->exchange.byte_timeout, std::chrono::microseconds(1000));
  EXPECT_NEAR(lt->gap_s, 1.75e-3, 1e-12);
}

TEST(LinkTiming, ARateAboveTheWireLimitIsRefusedWithTheLimit) {
  const auto cfg = gimbal();
  auto lt = drivers::link_timing(cfg.registers, 3, rtu("/dev/null"), 100.0);
  ASSERT_FALSE(lt);
  EXPECT_EQ(lt.error().field, "rate_hz");
  EXPECT_EQ(lt.error().kind, ErrorKind::kInvalid);
  EXPECT_NE(lt.error().message.find("97.3 Hz"), std::string::npos) << lt.error().message;
  EXPECT_NE(lt.error().message.find("115200 8N1"), std::string::npos) << lt.error().message;
  // Just under the limit: accepted, and the timeout covers the reply's due time even though
  // 0.9 of the period would not.
  auto at = drivers::link_timing(cfg.registers, 3, rtu("/dev/null"), 97.0);
  ASSERT_TRUE(at);
  const double due = 41 * 10 / 115200.0 + 1.75e-3 + 37 * 10 / 115200.0 + drivers::kTurnaround;
  EXPECT_GE(std::chrono::duration<double>(at->exchange.response_timeout).count(), due);
  // A faster line carries it.
  EXPECT_TRUE(drivers::link_timing(cfg.registers, 3, rtu("/dev/null", 230400), 100.0));
}

TEST(LinkTiming, ADriveWithoutFc23CostsAboutAThirdMore) {
  auto cfg = gimbal();
  RegisterMap split = cfg.registers;
  split.fc23 = false;
  const auto a = drivers::link_timing(cfg.registers, 3, rtu("/dev/null"), 10.0);
  const auto b = drivers::link_timing(split, 3, rtu("/dev/null"), 10.0);
  ASSERT_TRUE(a && b);
  // FC16 37 + 8 bytes, FC03 8 + 37 bytes, four gaps.
  EXPECT_NEAR(1.0 / b->wire_limit_hz, (37 + 8 + 8 + 37) * 10 / 115200.0 + 4 * 1.75e-3, 1e-12);
  EXPECT_GT(b->wire.time_s / a->wire.time_s, 1.25);
  EXPECT_LT(b->wire.time_s / a->wire.time_s, 1.45);
  // The two requests share the cycle's budget.
  EXPECT_LE(b->exchange.response_timeout + b->read.response_timeout, std::chrono::microseconds(90000));
}

TEST(LinkTiming, TcpHasNoWireLimitAndNoByteTimeout) {
  const auto cfg = gimbal();
  TransportSpec t;
  t.kind = TransportKind::kModbusTcp;
  auto lt = drivers::link_timing(cfg.registers, 3, t, 1000.0);
  ASSERT_TRUE(lt);
  EXPECT_EQ(lt->wire_limit_hz, 0.0);
  EXPECT_EQ(lt->exchange.response_timeout, std::chrono::microseconds(900));
  EXPECT_EQ(lt->exchange.byte_timeout, std::chrono::microseconds(0));
}

TEST(ModbusDevice, CreateRefusesWhatNeedsNoContact) {
  auto cfg = gimbal();
  cfg.model.rate_hz = 200.0;
  auto d = drivers::ModbusDevice::create(cfg.model, rtu("/dev/ttyUSB9"), cfg.registers);
  ASSERT_FALSE(d);
  EXPECT_EQ(d.error().field, "rate_hz");
  TransportSpec sim;
  sim.kind = TransportKind::kSim;
  auto s = drivers::ModbusDevice::create(cfg.model, sim, cfg.registers);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().field, "transport.kind");
}

TEST(ModbusDevice, AClosedPortIsUnreachable) {
  auto cfg = gimbal();
  TransportSpec t;
  t.kind = TransportKind::kModbusTcp;
  t.port = 1;  // nothing listens on port 1 here
  auto d = drivers::ModbusDevice::create(cfg.model, t, cfg.registers);
  ASSERT_TRUE(d) << d.error().what();
  auto info = (*d)->configure({}, DeviceSettings{});
  ASSERT_FALSE(info);
  EXPECT_EQ(info.error().kind, ErrorKind::kUnreachable);
  EXPECT_NE(info.error().message.find("tcp:127.0.0.1:1"), std::string::npos) << info.error().message;
  EXPECT_EQ((*d)->link_counters().connect_failures, 1u);
  DeviceCommand c;
  DeviceFeedback fb;
  EXPECT_EQ((*d)->exchange({}, c, fb), IoResult::kLost);
}

TEST(ModbusDevice, ASerialPortIsOpenedExclusively) {
  Rig rig(RigKind::kSimRtu, {}, {}, kGimbal3);
  auto cfg = gimbal();
  cfg.model.rate_hz = 50.0;
  auto a = drivers::ModbusDevice::create(cfg.model, rtu(rig.link()), cfg.registers);
  auto b = drivers::ModbusDevice::create(cfg.model, rtu(rig.link()), cfg.registers);
  ASSERT_TRUE(a && b);
  auto first = (*a)->configure(rig.now(), DeviceSettings{0});
  ASSERT_TRUE(first) << first.error().what();
  auto second = (*b)->configure(rig.now(), DeviceSettings{0});
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().kind, ErrorKind::kUnreachable);
  EXPECT_NE(second.error().message.find("in use"), std::string::npos) << second.error().message;
}

TEST(ModbusDevice, Rs485ModeOnAPortWithoutItIsRefusedAtConfigure) {
  Rig rig(RigKind::kSimRtu, {}, {}, kGimbal3);
  auto cfg = gimbal();
  cfg.model.rate_hz = 50.0;
  TransportSpec t = rtu(rig.link());
  t.rs485 = true;
  auto d = drivers::ModbusDevice::create(cfg.model, t, cfg.registers);
  ASSERT_TRUE(d) << d.error().what();
  auto info = (*d)->configure(rig.now(), DeviceSettings{0});
  ASSERT_FALSE(info);
  EXPECT_EQ(info.error().field, "transport.rs485");
  EXPECT_NE(info.error().message.find("RS-485"), std::string::npos) << info.error().message;
  // Without it the same port works.
  t.rs485 = false;
  auto ok = drivers::ModbusDevice::create(cfg.model, t, cfg.registers);
  ASSERT_TRUE(ok);
  auto good = (*ok)->configure(rig.now(), DeviceSettings{0});
  EXPECT_TRUE(good) << good.error().what();
}

}  // namespace
}  // namespace qservo::test
