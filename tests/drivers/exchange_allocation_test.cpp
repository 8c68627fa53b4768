// ModbusDevice::exchange never touches the heap after create(): a stream of exchanges with a
// real qservo-sim over Modbus TCP and over Modbus RTU on a pty, including replies the
// simulator withholds (the timeout and flush path), a killed peer (the lost path and the
// reconnect attempts exchange() makes on its backoff), and the reconnection to a new peer.
// The driver's sources are compiled into this executable under the counting allocator and
// Eigen's malloc guard (tests/CMakeLists.txt, qservo_allocation_test). libmodbus is C: its own
// malloc calls are outside what this counts, and it makes them only in modbus_new_*.
#include <gtest/gtest.h>

#include "drivers/device_rigs.hpp"
#include "support/counting_allocator.hpp"

namespace qservo {
namespace {
using test::Rig;
using test::RigKind;

class ExchangeAllocation : public ::testing::TestWithParam<RigKind> {};

TEST_P(ExchangeAllocation, NoneOverAStreamWithMissedRepliesALostPeerAndAReconnect) {
  Rig rig(GetParam(), {"--drop-replies", "5", "--seed", "3"});
  Device* dev = rig.device();
  ASSERT_NE(dev, nullptr);
  auto info = dev->configure(rig.now(), DeviceSettings{1000});
  ASSERT_TRUE(info) << info.error().what();
  ASSERT_EQ(dev->activate(rig.now()), IoResult::kOk);

  DeviceCommand command;
  DeviceFeedback feedback;
  int outcomes[4] = {};
  DeviceTime next = rig.now();
  auto stream = [&](int n) {
    for (int i = 0; i < n; ++i) {
      ++command.heartbeat;
      rig.wait_until(next);
      const IoResult r = dev->exchange(rig.now(), command, feedback);
      ++outcomes[static_cast<int>(r)];
      next += rig.period();
      if (rig.now() > next + rig.period()) next = rig.now() + rig.period();
    }
  };
  stream(20);  // not watched: the first exchanges after activate

  test::AllocationCount count = test::allocations_in([&] { stream(200); });
  EXPECT_EQ(count.operator_new, 0) << "streaming";
  EXPECT_EQ(count.eigen, 0);
  EXPECT_GT(outcomes[static_cast<int>(IoResult::kOk)], 100);
  EXPECT_GT(outcomes[static_cast<int>(IoResult::kMissed)], 0) << "5 % of the replies withheld";

  rig.kill_peer();
  count = test::allocations_in([&] { stream(60); });
  EXPECT_EQ(count.operator_new, 0) << "after the peer died (lost, reconnect attempts)";
  EXPECT_EQ(count.eigen, 0);
  EXPECT_GT(outcomes[static_cast<int>(IoResult::kLost)], 0);

  ASSERT_TRUE(rig.restart_peer());
  // configure() reconnects (off the cycle: it may allocate, it builds messages).
  info = dev->configure(rig.now(), DeviceSettings{1000});
  ASSERT_TRUE(info) << info.error().what();
  ASSERT_EQ(dev->activate(rig.now()), IoResult::kOk);
  const int ok_before = outcomes[static_cast<int>(IoResult::kOk)];
  count = test::allocations_in([&] { stream(100); });
  EXPECT_EQ(count.operator_new, 0) << "after the reconnect";
  EXPECT_EQ(count.eigen, 0);
  EXPECT_GT(outcomes[static_cast<int>(IoResult::kOk)], ok_before + 50);
}

INSTANTIATE_TEST_SUITE_P(Wires, ExchangeAllocation, ::testing::Values(RigKind::kSimTcp, RigKind::kSimRtu),
                         [](const auto& p) { return std::string(test::rig_name(p.param)); });

}  // namespace
}  // namespace qservo
