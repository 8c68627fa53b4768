// The reliability rows of docs/reference/targets.md end to end: a real qservod process driving a real
// qservo-sim process over Modbus TCP on loopback or Modbus RTU on a pseudo-terminal, through
// the driver, with the simulator's fault injection standing in for a misbehaving drive.
// Timing is judged in control cycles from the daemon's own trace (one row per cycle), never by
// the wall clock: the machines stall for ~120 ms every few seconds.
#include <gtest/gtest.h>
#include <signal.h>

#include <cstdio>
#include <fstream>
#include <memory>

#include "daemon/wire_fixture.hpp"

namespace qservo {
namespace {
using nlohmann::json;
using test::Daemon;
using test::SimPeer;
using test::SimWire;
using namespace std::chrono_literals;

const std::string& kGimbal = test::kGimbalFile;
std::string program(const std::string& name) { return std::string(QSERVO_CONFIG_DIR) + "/programs/" + name; }
std::string over_tcp(const SimPeer& sim) { return test::gimbal_over_tcp(sim); }
std::string over_pty(const SimPeer& sim) { return test::gimbal_over_pty(sim); }

/// Polls status until `t` seconds into the program (playing).
void wait_program_time(Daemon& d, double t, std::chrono::seconds timeout = 30s) {
  test::SocketClient c(d.socket);
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    const json s = c.request({{"cmd", "status"}});
    if (s.value("state", "") == "playing" && s.value("t", 0.0) >= t) return;
    std::this_thread::sleep_for(5ms);
  }
  ADD_FAILURE() << "never reached t = " << t << " s";
}

/// Like wait_program_time, but a fault on the way (a stall of this shared machine costs three
/// replies in a row: "no reply") ends the wait with false rather than a failure.
bool reached_program_time(Daemon& d, double t, std::chrono::seconds timeout = 30s) {
  test::SocketClient c(d.socket);
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    const json s = c.request({{"cmd", "status"}});
    if (s.value("state", "") == "fault") {
      std::printf("faulted before t = %.1f s: %s\n", t, s.dump().c_str());
      return false;
    }
    if (s.value("state", "") == "playing" && s.value("t", 0.0) >= t) return true;
    std::this_thread::sleep_for(5ms);
  }
  return false;
}

void load_and_start(Daemon& d, const std::string& name) {
  const json load = d.ask({{"cmd", "load"}, {"path", program(name)}, {"retime", true}});
  ASSERT_TRUE(load.value("ok", false)) << load.dump();
  // A stall before the test begins may cost a "no reply" fault, which is reset and retried.
  const json start = test::ask_resetting_stalls(d, {{"cmd", "start"}});
  ASSERT_TRUE(start.value("ok", false)) << start.dump();
}

/// Sends `reset` until the daemon is idle again (a reconnect may still be under way).
json reset_to_idle(Daemon& d, std::chrono::seconds timeout = 20s) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  json s;
  while (std::chrono::steady_clock::now() < until) {
    (void)d.ask({{"cmd", "reset"}});
    s = d.wait_state("idle", 1);
    if (s.value("state", "") == "idle") return s;
  }
  return s;
}

/// After a fault: `reset` back to idle, play another program (it must get to playing), and
/// stop the daemon (SIGTERM, exit 0). `rows_before`: the trace's rows before the new start.
void reset_and_play_again(Daemon& d, std::size_t& rows_before) {
  json s = reset_to_idle(d);
  ASSERT_EQ(s.value("state", ""), "idle") << s.dump();
  rows_before = test::read_trace(d.trace).size();
  load_and_start(d, "zenith_pass.yaml");
  s = d.wait_state("playing", 30);
  EXPECT_EQ(s.value("state", ""), "playing") << s.dump();
  ASSERT_EQ(d.process->stop(SIGTERM, 30s), 0);
}

/// After a restart of play, the first approaching setpoint is the measured pose.
void expect_approach_from_measured(const test::Trace& tr, std::size_t from) {
  const std::size_t k = tr.first("approaching", from);
  ASSERT_LT(k, tr.size()) << "no approach after row " << from;
  ASSERT_GT(k, 0u);
  // Planned from the feedback of the row before; a drive that was disabled may still coast,
  // so allow for its own motion over that cycle.
  for (std::size_t i = 0; i < tr.cmd[k].size(); ++i)
    EXPECT_NEAR(tr.cmd[k][i], tr.fb[k - 1][i], 0.01 + std::abs(tr.fb[k][i] - tr.fb[k - 1][i]))
        << "row " << k << " axis " << i;
}

json summary_of(const Daemon& d) {
  std::ifstream in(d.summary);
  return json::parse(in, nullptr, false);
}

TEST(DaemonOverTcp, AKilledSimulatorHoldsWithinThreeCyclesAndPlayResumesOnlyOnCommand) {
  // The play must be under way when the simulator is killed: a trial that a host stall faulted
  // first is the machine's and is tried again, five times at most.
  std::unique_ptr<SimPeer> peer;
  std::unique_ptr<Daemon> daemon;  // declared after the peer: it stops first, as before
  for (int attempt = 1;; ++attempt) {
    daemon.reset();
    peer = std::make_unique<SimPeer>(SimWire::kTcp, kGimbal);
    daemon = std::make_unique<Daemon>(over_tcp(*peer));
    load_and_start(*daemon, "demo.yaml");
    if (HasFatalFailure()) return;
    if (reached_program_time(*daemon, 2.5)) break;
    ASSERT_LT(attempt, 5) << "every trial faulted or stalled before t = 2.5 s";
  }
  SimPeer& sim = *peer;
  Daemon& d = *daemon;
  sim.kill(SIGKILL);
  json s = d.wait_state("fault", 10);
  ASSERT_EQ(s.value("state", ""), "fault") << s.dump();
  EXPECT_NE(s.value("fault", "").find("link lost"), std::string::npos) << s.dump();

  // A new simulator on the same port: the daemon reconnects by itself but holds until told.
  ASSERT_TRUE(sim.start());
  std::this_thread::sleep_for(3s);  // several backoff rounds
  s = d.ask({{"cmd", "status"}});
  EXPECT_EQ(s.value("state", ""), "fault") << "resumed without a command: " << s.dump();
  // The link's counters say what happened: one connection lost, a second one made.
  EXPECT_GE(s["link"].value("disconnect", 0), 1) << s.dump();
  EXPECT_GE(s["link"].value("connects", 0), 2) << s.dump();
  std::size_t rows_before = 0;
  reset_and_play_again(d, rows_before);
  if (HasFatalFailure()) return;

  const test::Trace tr = test::read_trace(d.trace);
  const std::size_t fault = tr.first("fault");
  ASSERT_LT(fault, tr.size());
  std::size_t last_ok = fault;
  while (last_ok > 0 && tr.io[last_ok - 1] != "ok") --last_ok;
  ASSERT_GT(last_ok, 0u);
  // The rows after the last answered exchange up to the hold: at most three cycles (a reset
  // connection is seen at once; three missed replies in a row are a fault).
  EXPECT_LE(fault - (last_ok - 1), 3u) << "last ok at row " << last_ok - 1 << ", fault at row " << fault;
  // The hold brought the setpoint to rest (within the limits, checked below) and kept it there
  // until the reset: nothing moved while the link was down or before the new start.
  std::size_t held = fault;
  while (held + 1 < rows_before && tr.state[held + 1] == "fault") ++held;
  ASSERT_GT(held, fault + 10) << "the hold lasted until the reset";
  for (std::size_t i = 0; i < tr.cmd[held].size(); ++i)
    EXPECT_NEAR(tr.cmd[held][i], tr.cmd[held - 1][i], 1e-4) << "axis " << i << " still moving at row " << held;
  expect_approach_from_measured(tr, rows_before);
  test::expect_within_limits(tr, d.device.path());
}

TEST(DaemonOverTcp, RepliesLaterThanTheTimeoutAreNeverAcceptedAndAPersistentDelayHolds) {
  // Every reply 40 ms late: ten periods at 250 Hz, far past the cycle's response timeout,
  // but well inside the configure timeout, so the daemon connects and only the loop suffers.
  SimPeer sim(SimWire::kTcp, kGimbal, {"--delay-replies", "40"});
  Daemon d(over_tcp(sim));
  // At rest a silent device is not a fault: the link is reported lost (docs/reference/device-file.md,
  // "Link health") and every motion refused until replies come in time.
  json s;
  for (const auto until = std::chrono::steady_clock::now() + 20s; std::chrono::steady_clock::now() < until;) {
    s = d.ask({{"cmd", "status"}});
    if (s.value("link_state", "") == "lost") break;
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_EQ(s.value("link_state", ""), "lost") << s.dump();
  EXPECT_EQ(s.value("state", ""), "idle") << s.dump();
  const json load = d.ask({{"cmd", "load"}, {"path", program("demo.yaml")}, {"retime", true}});
  EXPECT_TRUE(load.value("ok", false)) << load.dump();
  const json start = d.ask({{"cmd", "start"}});
  EXPECT_FALSE(start.value("ok", true)) << "started without a device: " << start.dump();
  EXPECT_NE(start.value("error", "").find("does not answer"), std::string::npos) << start.dump();
  std::this_thread::sleep_for(1s);
  s = d.ask({{"cmd", "status"}});
  EXPECT_EQ(s.value("state", ""), "idle") << s.dump();
  EXPECT_EQ(s.value("link_state", ""), "lost") << s.dump();
  // The disable cannot be confirmed by a device that does not answer in time: the daemon
  // gives up after a bounded wait and says so with exit 1.
  ASSERT_EQ(d.process->stop(SIGTERM, 30s), 1);
  const test::Trace tr = test::read_trace(d.trace);
  ASSERT_GT(tr.size(), 100u);
  // A late reply answers an earlier request: its transaction id and heartbeat echo give it
  // away, so no cycle ever takes one as fresh.
  for (std::size_t k = 0; k < tr.size(); ++k) EXPECT_NE(tr.io[k], "ok") << "row " << k << " accepted a late reply";
  EXPECT_EQ(tr.first("approaching"), tr.size()) << "moved without a device";
  const json summary = summary_of(d);
  EXPECT_GE(summary.value("missed_replies", 0), 100) << summary.dump();
}

TEST(DaemonOverRtu, OnePercentCorruptRepliesAreCountedAndMotionStaysWithinTheLimits) {
  SimPeer sim(SimWire::kPty, kGimbal, {"--corrupt-crc", "1", "--seed", "7"});
  Daemon d(over_pty(sim));
  load_and_start(d, "demo.yaml");
  d.wait_state("playing", 30);
  const json done = d.wait_state("holding", 60);
  ASSERT_EQ(done.value("state", ""), "holding") << done.dump();
  ASSERT_EQ(d.process->stop(SIGTERM, 30s), 0);

  const json summary = summary_of(d);
  ASSERT_TRUE(summary.is_object());
  EXPECT_EQ(summary.value("result", ""), "completed") << summary.dump();
  // The simulator logs each reply it broke; the daemon counts each as a missed reply (more
  // only if the pty also delayed one past its timeout).
  std::ifstream log(sim.log_path());
  int corrupted = 0;
  for (std::string line; std::getline(log, line);)
    if (line.find("corrupted the CRC") != std::string::npos) ++corrupted;
  EXPECT_GT(corrupted, 0) << "1 % of several hundred replies";
  EXPECT_GE(summary.value("missed_replies", 0), corrupted) << summary.dump();
  const test::Trace tr = test::read_trace(d.trace);
  std::size_t missed_rows = 0;
  for (const std::string& io : tr.io) missed_rows += io == "missed";
  EXPECT_GE(missed_rows, static_cast<std::size_t>(corrupted));
  test::expect_within_limits(tr, d.device.path());
}

TEST(DaemonOverTcp, ADriveFaultHoldsWithItsCodeAndPlayNeedsAReset) {
  // Drive fault 4 latched 4 s after the simulator starts: during the approach or the play.
  SimPeer sim(SimWire::kTcp, kGimbal, {"--drive-fault-at", "4"});
  Daemon d(over_tcp(sim));
  load_and_start(d, "demo.yaml");
  json s = d.wait_state("fault", 30);
  ASSERT_EQ(s.value("state", ""), "fault") << s.dump();
  EXPECT_NE(s.value("fault", "").find("code 4"), std::string::npos) << s.dump();
  const json refused = d.ask({{"cmd", "start"}});
  EXPECT_FALSE(refused.value("ok", true)) << "started in fault: " << refused.dump();
  std::size_t rows_before = 0;
  reset_and_play_again(d, rows_before);
  if (HasFatalFailure()) return;
  const test::Trace tr = test::read_trace(d.trace);
  expect_approach_from_measured(tr, rows_before);
  test::expect_within_limits(tr, d.device.path());
}

TEST(DaemonOverTcp, AWatchdogTripHoldsAndPlayNeedsAReset) {
  // A daemon frozen (SIGSTOP) for longer than the device's watchdog sends no heartbeat: the
  // drive trips and latches its watchdog fault, which the thawed daemon must report and hold.
  SimPeer sim(SimWire::kTcp, kGimbal);
  Daemon d(over_tcp(sim));
  load_and_start(d, "demo.yaml");
  wait_program_time(d, 1.0);
  ASSERT_TRUE(d.process->send_signal(SIGSTOP));
  std::this_thread::sleep_for(1s);  // the watchdog is 200 ms
  ASSERT_TRUE(d.process->send_signal(SIGCONT));
  json s = d.wait_state("fault", 10);
  ASSERT_EQ(s.value("state", ""), "fault") << s.dump();
  EXPECT_NE(s.value("fault", "").find("watchdog"), std::string::npos) << s.dump();
  std::size_t rows_before = 0;
  reset_and_play_again(d, rows_before);
}

class DaemonStops : public ::testing::TestWithParam<SimWire> {};

TEST_P(DaemonStops, StopMidSegmentDeceleratesWithinTheLimitsThenSigtermDisablesAndExitsZero) {
  SimPeer sim(GetParam(), kGimbal);
  Daemon d(GetParam() == SimWire::kTcp ? over_tcp(sim) : over_pty(sim));
  load_and_start(d, "demo.yaml");
  wait_program_time(d, 3.2);  // into the whip pan, where the gimbal moves fastest
  const json stop = d.ask({{"cmd", "stop"}});
  ASSERT_TRUE(stop.value("ok", false)) << stop.dump();
  const json s = d.wait_state("holding", 20);
  EXPECT_EQ(s.value("state", ""), "holding") << s.dump();
  EXPECT_EQ(d.process->stop(SIGTERM, 30s), 0);
  test::expect_stopped_within_limits(test::read_trace(d.trace), d.device.path());
}

TEST_P(DaemonStops, SigtermMidSegmentDeceleratesWithinTheLimitsDisablesAndExitsZero) {
  SimPeer sim(GetParam(), kGimbal);
  Daemon d(GetParam() == SimWire::kTcp ? over_tcp(sim) : over_pty(sim));
  load_and_start(d, "demo.yaml");
  wait_program_time(d, 3.2);
  EXPECT_EQ(d.process->stop(SIGTERM, 30s), 0);
  test::expect_stopped_within_limits(test::read_trace(d.trace), d.device.path());
  // The session's result is "stopped" unless a stall cost three replies in a row before the
  // play (a fault the helper reset): then it is "fault", with that fault listed.
  const json summary = summary_of(d);
  const std::string result = summary.value("result", "");
  EXPECT_TRUE(result == "stopped" || (result == "fault" && !summary["faults"].empty())) << summary.dump();
}

INSTANTIATE_TEST_SUITE_P(Wires, DaemonStops, ::testing::Values(SimWire::kTcp, SimWire::kPty),
                         [](const auto& p) { return p.param == SimWire::kTcp ? "Tcp" : "Pty"; });

}  // namespace
}  // namespace qservo
