// drivers::ModbusDevice against qservo-sim's fault flags, over real TCP and a real pty: late,
// slow, dropped and corrupted replies, a drive fault, frozen feedback. What is checked is what
// a safe loop relies on: no reply is accepted unless it answers this cycle's command, every
// failure is classified and counted, and the device reports a fault when it has one. Counts
// and bounds, never latencies (the machine stalls up to ~120 ms).
//
// QSERVO_CRC_SECONDS (default 8) sets the length of the corrupted-CRC stream; the "Done when"
// run of issue 10 is QSERVO_CRC_SECONDS=60 (ctest -L long runs it).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <set>

#include "device_rigs.hpp"
#include "qservo/base/units.hpp"

namespace qservo::test {
namespace {

struct Tally {
  int ok = 0, hold = 0, missed = 0, lost = 0;
  std::set<std::uint16_t> accepted;  ///< heartbeats whose reply was accepted
};

/// One rig's cycle stream: the command it sends, the feedback last accepted and the heartbeat
/// count. run() checks that every accepted reply answers its own cycle.
struct Stream {
  Rig& rig;
  DeviceCommand cmd{};
  DeviceFeedback fb{};
  std::uint16_t hb = 0;

  /// Streams `n` cycles with a fresh heartbeat each.
  Tally run(int n) {
    Tally t;
    DeviceTime next = rig.now();
    for (int i = 0; i < n; ++i) {
      cmd.heartbeat = ++hb;
      rig.wait_until(next);
      next += rig.period();
      if (rig.now() > next + rig.period()) next = rig.now() + rig.period();
      DeviceFeedback got = fb;
      const IoResult r = rig.device()->exchange(rig.now(), cmd, got);
      switch (r) {
        case IoResult::kOk: ++t.ok; break;
        case IoResult::kHold: ++t.hold; break;
        case IoResult::kMissed: ++t.missed; break;
        case IoResult::kLost: ++t.lost; break;
      }
      if (r == IoResult::kOk || r == IoResult::kHold) {
        EXPECT_EQ(got.heartbeat_echo, cmd.heartbeat) << "accepted a reply to another cycle";
        t.accepted.insert(cmd.heartbeat);
        fb = got;
      }
    }
    return t;
  }
  /// Streams for `d` of the rig's cycles.
  Tally run_for(std::chrono::milliseconds d) {
    return run(static_cast<int>(std::chrono::nanoseconds(d) / rig.period()));
  }
  /// A few cycles to learn where the axes are, then enables the drive holding them there.
  void enable_where_it_stands() {
    (void)run(3);
    cmd.control = bits(ControlBit::kEnable);
    cmd.position_rad = fb.position_rad;
  }
};

bool configure(Rig& rig, std::uint16_t watchdog_ms = 0) {
  if (!rig.device()) return false;
  auto info = rig.device()->configure(rig.now(), DeviceSettings{watchdog_ms});
  EXPECT_TRUE(info) << (info ? "" : info.error().what());
  return info && rig.device()->activate(rig.now()) == IoResult::kOk;
}

class ModbusFaults : public ::testing::TestWithParam<RigKind> {};

TEST_P(ModbusFaults, RepliesSlowerThanTheTimeoutAreNeverAccepted) {
  // 100 Hz: the cycle's response timeout is 9 ms; every reply leaves 25 ms late, two or three
  // cycles on. configure() waits longer (kConfigureTimeout), so contact is made.
  Rig rig(GetParam(), {"--delay-replies", "25"});
  ASSERT_TRUE(configure(rig));
  Stream stream{rig};
  const Tally t = stream.run_for(1000ms);
  const LinkCounters c = rig.device()->link_counters();
  EXPECT_EQ(t.ok + t.hold, 0) << "a reply to an earlier cycle was accepted";
  EXPECT_EQ(t.lost, 0);
  EXPECT_GT(c.count(LinkOutcome::kTimeout), 0u);
  EXPECT_GT(c.flushes, 0u);
}

TEST_P(ModbusFaults, LateRepliesArrivingInTheNextCycleAreRejected) {
  // TCP: 12 ms late against a 9 ms timeout in 10 ms cycles: each reply lands in the next cycle,
  // where TCP sees the wrong transaction id and RTU (no transaction id) the wrong echo.
  // RTU runs at 50 Hz (18 ms timeout) and adds about 8 ms of wire: 15 ms late lands there.
  Rig rig(GetParam(), {"--delay-replies", GetParam() == RigKind::kSimRtu ? "15" : "12"});
  ASSERT_TRUE(configure(rig));
  Stream stream{rig};
  const Tally t = stream.run_for(1000ms);
  const LinkCounters c = rig.device()->link_counters();
  EXPECT_EQ(t.ok + t.hold, 0) << "a reply to an earlier cycle was accepted";
  EXPECT_GT(c.count(LinkOutcome::kTimeout), 0u);
  EXPECT_GT(c.count(LinkOutcome::kFraming) + c.count(LinkOutcome::kStaleEcho) + c.flushes, 0u);
}

TEST_P(ModbusFaults, DroppedRepliesAreCountedAndTheStreamGoesOn) {
  Rig rig(GetParam(), {"--drop-replies", "10", "--seed", "7"});
  ASSERT_TRUE(configure(rig) || configure(rig));  // configure itself may lose a reply
  Stream stream{rig};
  const Tally t = stream.run_for(2000ms);
  const LinkCounters c = rig.device()->link_counters();
  EXPECT_GT(t.missed, 0);
  EXPECT_GT(t.ok, t.missed) << "about one in ten replies is dropped";
  EXPECT_EQ(t.lost, 0);
  // A dropped reply is a timeout; the next request may then meet the late-but-flushed remains
  // as framing or stale-echo errors, never as an accepted reply.
  EXPECT_GE(c.count(LinkOutcome::kTimeout), static_cast<std::uint64_t>(t.missed) / 2);
  EXPECT_EQ(c.count(LinkOutcome::kOk) >= static_cast<std::uint64_t>(t.ok), true);
}

TEST_P(ModbusFaults, ADriveFaultIsReportedAsHold) {
  Rig rig(GetParam(), {"--drive-fault-at", "1.0"});
  ASSERT_TRUE(configure(rig));
  Stream stream{rig};
  stream.enable_where_it_stands();
  const Tally t = stream.run_for(2500ms);
  EXPECT_GT(t.hold, 0);
  EXPECT_EQ(stream.fb.fault, FaultCode::kDriveFault);
  EXPECT_TRUE(stream.fb.has(StatusBit::kFault));
}

TEST_P(ModbusFaults, FrozenFeedbackPassesThroughWithAFreshEcho) {
  // The link cannot tell frozen positions from a drive at rest: the echo is live, so the reply
  // is accepted and the loop's tracking check must catch it. The driver must not hide it.
  Rig rig(GetParam(), {"--freeze-feedback-at", "0.5"});
  ASSERT_TRUE(configure(rig));
  Stream stream{rig};
  stream.enable_where_it_stands();
  (void)stream.run_for(800ms);  // past the freeze
  const double frozen = stream.fb.position_rad[0];
  stream.cmd.position_rad[0] += 5.0 * kRadPerDeg;
  const Tally t = stream.run_for(1000ms);
  EXPECT_GT(t.ok, 0);
  EXPECT_EQ(stream.fb.position_rad[0], frozen) << "positions kept moving after the freeze";
}

INSTANTIATE_TEST_SUITE_P(QservoSim, ModbusFaults, ::testing::Values(RigKind::kSimTcp, RigKind::kSimRtu),
                         [](const ::testing::TestParamInfo<RigKind>& p) { return std::string(rig_name(p.param)); });

// 1 % of RTU replies with a broken CRC: none is accepted (checked against the heartbeats
// whose replies qservo-sim logged as corrupted), and the driver's CRC counter matches the
// simulator's count, less those a host stall turned into timeouts first.
TEST(ModbusCorruptCrc, NoCorruptReplyIsAcceptedAndEachIsCounted) {
  const char* env = std::getenv("QSERVO_CRC_SECONDS");
  const int seconds = env ? std::max(1, std::atoi(env)) : 8;
  Rig rig(RigKind::kSimRtu, {"--corrupt-crc", "1", "--seed", "11"});
  ASSERT_TRUE(configure(rig) || configure(rig));
  const std::uint64_t crc_before = rig.device()->link_counters().count(LinkOutcome::kCrc);
  Stream stream{rig};
  const Tally t = stream.run_for(std::chrono::milliseconds(1000 * seconds));
  const LinkCounters c = rig.device()->link_counters();
  rig.kill_peer(SIGTERM);  // flushes its log

  std::set<std::uint16_t> corrupted;
  std::ifstream log(rig.peer_log());
  const std::regex line("corrupted the CRC of the reply to heartbeat ([0-9]+)");
  std::uint64_t logged = 0;
  for (std::string s; std::getline(log, s);) {
    std::smatch m;
    if (std::regex_search(s, m, line)) {
      ++logged;
      corrupted.insert(static_cast<std::uint16_t>(std::stoi(m[1])));
    }
  }
  for (const std::uint16_t h : corrupted)
    EXPECT_EQ(t.accepted.count(h), 0u) << "accepted the corrupted reply to heartbeat " << h;
  const std::uint64_t crc = c.count(LinkOutcome::kCrc);
  std::printf(
      "corrupt-crc run: %d s, %d cycles, %d ok, %d missed, %d lost; simulator corrupted %llu replies, driver counted "
      "%llu crc (+%llu in configure), %llu timeouts, %llu stale, %llu framing\n",
      seconds, t.ok + t.hold + t.missed + t.lost, t.ok, t.missed, t.lost, static_cast<unsigned long long>(logged),
      static_cast<unsigned long long>(crc - crc_before), static_cast<unsigned long long>(crc_before),
      static_cast<unsigned long long>(c.count(LinkOutcome::kTimeout)),
      static_cast<unsigned long long>(c.count(LinkOutcome::kStaleEcho)),
      static_cast<unsigned long long>(c.count(LinkOutcome::kFraming)));
  EXPECT_GT(logged, 0u) << "the simulator corrupted nothing: is the log line still there?";
  EXPECT_LE(crc, logged);
  EXPECT_GE(crc + c.count(LinkOutcome::kTimeout), logged) << "a corrupted reply went uncounted";
  EXPECT_EQ(t.lost, 0);
}

}  // namespace
}  // namespace qservo::test
