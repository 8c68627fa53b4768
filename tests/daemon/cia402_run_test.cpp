// A wrist of three CiA 402 drives end to end: `qservo run` of the demo program on qservo-sim's
// simulated drives over Modbus TCP and over RTU on a pty, judged from the run's own trace and
// summary and from the simulator's log of each unit's states; and a drive fault on one unit
// through qservod: every axis holds, `status` and the summary name the unit and its error code,
// `reset` and a new start recover from the measured pose.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <regex>

#include "daemon/demo_run.hpp"
#include "daemon/wire_fixture.hpp"
#include "support/process.hpp"

namespace qservo {
namespace {
using nlohmann::json;
using test::Daemon;
using test::SimPeer;
using test::SimWire;
using namespace std::chrono_literals;

const std::string kWristTcp = std::string(QSERVO_CONFIG_DIR) + "/devices/wrist3_cia402_tcp.yaml";
const std::string kWristRtu = std::string(QSERVO_CONFIG_DIR) + "/devices/wrist3_cia402.yaml";
const std::string& kDemo = test::kDemoProgram;

// The shipped file with its transport pointed at the simulator (the rest, the rate and the
// profile included, as shipped).
std::string wrist_over_tcp(const SimPeer& sim) {
  return std::regex_replace(test::read_text(kWristTcp), std::regex("\n  port: [0-9]+"),
                            "\n  port: " + std::to_string(sim.port()));
}
std::string wrist_over_pty(const SimPeer& sim) {
  std::string text =
      std::regex_replace(test::read_text(kWristRtu), std::regex("\n  device: [^ \n]+"), "\n  device: " + sim.link());
  return std::regex_replace(text, std::regex("\n  rs485: true"), "\n  rs485: false");  // a pty has no RS-485 mode
}

// Per unit, the states qservo-sim's log says it entered, in order.
std::map<int, std::vector<std::string>> states_entered(const std::string& log) {
  std::map<int, std::vector<std::string>> out;
  const std::regex line(R"(unit (\d+)\b[^\n]*?->\s*([a-z ]*[a-z]))");
  for (auto it = std::sregex_iterator(log.begin(), log.end(), line); it != std::sregex_iterator(); ++it)
    out[std::stoi((*it)[1])].push_back((*it)[2]);
  return out;
}

void expect_enable_sequence_on_every_unit(const std::string& sim_log) {
  const auto entered = states_entered(sim_log);
  for (int unit = 1; unit <= 3; ++unit) {
    ASSERT_TRUE(entered.count(unit)) << "no state of unit " << unit << " in qservo-sim's log:\n" << sim_log;
    const std::vector<std::string>& s = entered.at(unit);
    ASSERT_GE(s.size(), 3u) << "unit " << unit;
    EXPECT_EQ(std::vector<std::string>(s.begin(), s.begin() + 3),
              (std::vector<std::string>{"ready to switch on", "switched on", "operation enabled"}))
        << "unit " << unit << ":\n"
        << sim_log;
  }
}

// docs/reference/targets.md: RMS <= 0.05 deg outside stalls; the p99 there (<= 0.1 deg) is a benchmark row
// the run reports and does not fail on, as the demo does. On RTU a pty carries the line, and a
// loaded machine's scheduling of its two ends moves the figure (0.026 to 0.035 deg on a quiet
// machine, up to 0.056 beside a sanitizer build): run_demo judges the best of its trials.
void run_demo(SimWire wire, const std::string& shipped, std::string (*device_text)(const SimPeer&)) {
  test::DemoRun d;
  d.wire = wire;
  d.shipped = shipped;
  d.pointed = device_text;
  d.check_sim_log = expect_enable_sequence_on_every_unit;
  (void)test::run_demo(d);
}

TEST(Cia402Run, TheDemoCompletesOnThreeDrivesOverTcp) { run_demo(SimWire::kTcp, kWristTcp, wrist_over_tcp); }

TEST(Cia402Run, TheDemoCompletesOnThreeDrivesOnOneRtuLine) { run_demo(SimWire::kPty, kWristRtu, wrist_over_pty); }

// The injected fault on unit 2, 5 s after the simulator starts, caught by a playing daemon; a
// stall of the machine that faults the daemon first ("no reply") makes the trial the machine's:
// tried again with a new simulator and daemon, at most five times.
TEST(Cia402Daemon, AFaultOnOneUnitHoldsEveryAxisNamesItAndResetRecovers) {
  std::unique_ptr<SimPeer> sim;
  std::unique_ptr<Daemon> daemon;
  json s;
  for (int attempt = 1; attempt <= 5; ++attempt) {
    daemon.reset();
    sim = std::make_unique<SimPeer>(SimWire::kTcp, kWristTcp,
                                    std::vector<std::string>{"--drive-fault-at", "5", "--fault-unit", "2"});
    ASSERT_NE(sim->port(), 0);
    daemon = std::make_unique<Daemon>(wrist_over_tcp(*sim));
    ASSERT_EQ(daemon->wait_state("idle", 20).value("state", ""), "idle");
    const json load = daemon->ask({{"cmd", "load"}, {"path", kDemo}, {"retime", true}});
    ASSERT_TRUE(load.value("ok", false)) << load.dump();
    if (!daemon->ask({{"cmd", "start"}}).value("ok", false)) continue;
    s = daemon->wait_state("fault", 30);
    if (s.contains("fault") && s["fault"].is_string() &&
        s["fault"].get<std::string>().find("unit 2") != std::string::npos)
      break;
    std::printf("attempt %d: %s, tried again\n", attempt, s.dump().c_str());
  }
  Daemon& d = *daemon;
  ASSERT_EQ(s.value("state", ""), "fault") << s.dump();
  // The drive's error code is read in the cycle after the fault: status shows it once it came.
  for (int i = 0; i < 50 && s["fault_drive"].value("error_code", 0) == 0; ++i) {
    std::this_thread::sleep_for(20ms);
    s = d.ask({{"cmd", "status"}});
  }
  ASSERT_TRUE(s.contains("fault_drive")) << s.dump();
  EXPECT_EQ(s["fault_drive"]["unit"], 2);
  EXPECT_EQ(s["fault_drive"]["axis"], "a2");
  EXPECT_NE(s["fault_drive"]["error_code"], 0);
  EXPECT_NE(s["fault"].get<std::string>().find("on axis a2 (unit 2)"), std::string::npos) << s["fault"];
  EXPECT_NE(s["fault"].get<std::string>().find("error code 0x"), std::string::npos) << s["fault"];
  // Every axis holds: the setpoints decelerate to rest within the limits and stay there.
  std::this_thread::sleep_for(1s);
  test::Trace tr = test::read_trace(d.trace);
  const std::size_t fault_row = tr.first("fault");
  ASSERT_LT(fault_row, tr.size());
  test::expect_within_limits(tr, d.device.path());
  const std::size_t last = tr.size() - 1;
  for (std::size_t i = 0; i < tr.cmd[last].size(); ++i)
    EXPECT_NEAR(tr.cmd[last][i], tr.cmd[last - 1][i], 1e-4) << "axis " << i << " still commanded to move";

  // Reset: back to idle; a new start approaches from the measured pose and plays.
  (void)d.ask({{"cmd", "reset"}});
  s = d.wait_state("idle", 10);
  ASSERT_EQ(s.value("state", ""), "idle") << s.dump();
  const std::size_t rows_before = test::read_trace(d.trace).size();
  ASSERT_TRUE(test::ask_resetting_stalls(d, {{"cmd", "start"}}).value("ok", false));
  s = d.wait_state("playing", 30);
  EXPECT_EQ(s.value("state", ""), "playing") << s.dump();
  ASSERT_EQ(d.process->stop(SIGTERM, 30s), 0);
  tr = test::read_trace(d.trace);
  const std::size_t k = tr.first("approaching", rows_before);
  ASSERT_LT(k, tr.size());
  for (std::size_t i = 0; i < tr.cmd[k].size(); ++i)
    EXPECT_NEAR(tr.cmd[k][i], tr.fb[k - 1][i], 0.01 + std::abs(tr.fb[k][i] - tr.fb[k - 1][i])) << "axis " << i;
  const json summary = json::parse(test::read_text(d.summary));
  ASSERT_FALSE(summary["faults"].empty()) << summary.dump();
  EXPECT_NE(summary["faults"][0].get<std::string>().find("unit 2"), std::string::npos) << summary.dump();
}

}  // namespace
}  // namespace qservo
