// The emulated line: exchanges take request + gap + reply + gap, and an impatient master is
// held back rather than rewarded.
#include "qservo/sim/wire_timing.hpp"

#include <gtest/gtest.h>

#include "sim/sim_fixtures.hpp"

namespace qservo::sim {
namespace {
using namespace qservo::test;

TEST(WireLine, OneExchangeTakesItsWireTime) {
  WireLine line({115200, 'N', 8, 1}, true);
  // 41-byte FC23 request: 410 bits = 3.559 ms, then the 1.75 ms gap.
  const DeviceTime exec = line.request_executes_at(10ms, 41);
  EXPECT_EQ(exec, 10ms + DeviceTime(3559028 + 1750000));
  const DeviceTime arrives = line.reply_arrives_at(exec, 37);  // 3.212 ms
  EXPECT_EQ(arrives, exec + DeviceTime(3211806));
  line.frame_ended(arrives);
  // A master that sends at once is held until the gap after the reply has passed.
  const DeviceTime next = line.request_executes_at(arrives, 41);
  EXPECT_EQ(next, arrives + DeviceTime(1750000 + 3559028 + 1750000));
  // One cycle: 78 bytes and two gaps = 10.2708 ms, the wire limit's period.
  EXPECT_NEAR(static_cast<double>((next - exec).count()), 10270833.0, 2.0);
}

TEST(WireLine, LateRequestsStartWhenTheyArrive) {
  WireLine line({9600, 'E', 8, 1}, true);
  line.frame_ended(0ms);
  const DeviceTime exec = line.request_executes_at(1s, 8);
  // 8 bytes × 11 bits at 9600 = 9.1667 ms, gap 3.5 × 11 / 9600 = 4.0104 ms.
  EXPECT_NEAR(static_cast<double>((exec - 1s).count()), 9166667.0 + 4010417.0, 2.0);
}

TEST(WireLine, DisabledMeansInstant) {
  WireLine line({115200, 'N', 8, 1}, false);
  EXPECT_EQ(line.request_executes_at(5ms, 41), 5ms);
  EXPECT_EQ(line.reply_arrives_at(5ms, 37), 5ms);
}

}  // namespace
}  // namespace qservo::sim
