// The Modbus server in process, on an inline register map with the low word first: the map
// comes from the device, not from the generic layout. A libmodbus master on 127.0.0.1.
#include "qservo/sim/modbus_server.hpp"

#include <errno.h>
#include <gtest/gtest.h>
#include <modbus.h>

#include <thread>

#include "qservo/base/units.hpp"
#include "sim/sim_fixtures.hpp"

namespace qservo::sim {
namespace {
using namespace qservo::test;

TEST(ModbusServerInProcess, ServesAnInlineLowWordFirstMap) {
  DeviceModel m = pan_tilt_model();
  ServerOptions opt;
  RegisterMap& r = opt.registers;
  r.name = "inline";
  r.control = 100;
  r.heartbeat = 101;
  r.target_pos = 102;  // axis i: 102 + 8i
  r.target_vel = 104;
  r.axis_stride = 8;
  r.status = 200;
  r.fault_code = 201;
  r.heartbeat_echo = 202;
  r.axis_count = 203;
  r.actual_pos = 204;
  r.actual_vel = 206;
  r.watchdog_ms = 300;
  r.map_version = 301;
  r.word_order = WordOrder::kLowFirst;
  opt.port = 0;
  auto server = ModbusServer::create(m, SimParams{}, opt);
  ASSERT_TRUE(server) << server.error().what();
  std::atomic<bool> stop{false};
  std::thread serving([&] { (*server)->serve(stop); });
  struct Join {  // stops the server however the test leaves
    std::atomic<bool>& stop;
    std::thread& t;
    ~Join() {
      stop = true;
      t.join();
    }
  } join{stop, serving};

  modbus_t* ctx = modbus_new_tcp("127.0.0.1", (*server)->port());
  modbus_set_response_timeout(ctx, 2, 0);
  ASSERT_EQ(modbus_connect(ctx), 0);
  std::uint16_t v[16] = {};
  EXPECT_EQ(modbus_read_registers(ctx, 300, 2, v), 2);
  EXPECT_EQ(v[0], 200) << "watchdog default";
  EXPECT_EQ(v[1], 1) << "map version";
  EXPECT_EQ(modbus_write_register(ctx, 300, 0), 1);
  EXPECT_EQ(modbus_read_registers(ctx, 32, 1, v), -1) << "the generic address is not part of this map";
  EXPECT_EQ(errno, EMBXILADD);
  // Tilt target -10° = -10000 mdeg = 0xFFFFD8F0, low word first at 110, 111.
  const std::uint16_t targets[] = {0xD8F0, 0xFFFF};
  EXPECT_EQ(modbus_write_registers(ctx, 110, 2, targets), 2);
  const std::uint16_t enable[] = {1, 5};
  std::uint16_t fb[4 + 8 + 4] = {};
  bool settled = false;
  for (int k = 0; k < 200 && !settled; ++k) {
    ASSERT_EQ(modbus_write_and_read_registers(ctx, 100, 2, enable, 200, 16, fb), 16);
    settled = (fb[0] & bits(StatusBit::kEnabled)) && !(fb[0] & bits(StatusBit::kMoving));
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_TRUE(settled);
  EXPECT_EQ(fb[2], 5) << "echo";
  EXPECT_EQ(fb[3], 2) << "axis count";
  const std::int32_t tilt = codec::join_i32({fb[12], fb[13]}, WordOrder::kLowFirst);  // 204 + 8
  EXPECT_NEAR(tilt, -10000, 2);
  EXPECT_NEAR((*server)->feedback().position_rad[1], -10 * kRadPerDeg, 0.0015 * kRadPerDeg);
  EXPECT_EQ(fb[8], 0) << "a gap inside the feedback block reads as 0";
  modbus_close(ctx);
  modbus_free(ctx);
}

}  // namespace
}  // namespace qservo::sim
