// qservod as users meet it: a real process, a real Unix socket, real files; the device is the
// in-process simulated gimbal. Timeouts are generous and nothing asserts a latency.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>

#include "daemon/daemon_fixture.hpp"
#include "support/process.hpp"

namespace qservo {
namespace {
using nlohmann::json;
using test::Daemon;
using test::SocketClient;

std::string program(const std::string& name) { return std::string(QSERVO_CONFIG_DIR) + "/programs/" + name; }

TEST(Daemon, SocketIs0660AndServesSeveralClientsAtOnce) {
  Daemon d(Daemon::sim_gimbal());
  SocketClient a(d.socket), b(d.socket), c(d.socket);
  ASSERT_TRUE(a.connected() && b.connected() && c.connected());
  struct stat st {};
  ASSERT_EQ(stat(d.socket.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0660u);
  // Requests interleaved over three connections each get their own reply.
  ASSERT_TRUE(a.send_raw("{\"cmd\": \"status\"}\n"));
  ASSERT_TRUE(b.send_raw("{\"cmd\": \"load\", \"path\": \"" + program("demo.yaml") + "\", \"retime\": true}\n"));
  ASSERT_TRUE(c.send_raw("{\"cmd\": \"pause\"}\n"));
  const json ra = json::parse(*a.read_line()), rb = json::parse(*b.read_line()), rc = json::parse(*c.read_line());
  EXPECT_TRUE(ra["ok"].get<bool>());
  EXPECT_EQ(ra["state"], "idle");
  // The link's counters are keyed for scripts (jq): lower case and underscores only.
  ASSERT_TRUE(ra["link"].is_object()) << ra.dump();
  EXPECT_TRUE(ra["link"].contains("stale_echo")) << ra["link"].dump();
  for (const auto& item : ra["link"].items())
    EXPECT_EQ(item.key().find_first_not_of("abcdefghijklmnopqrstuvwxyz_"), std::string::npos) << item.key();
  EXPECT_TRUE(rb["ok"].get<bool>()) << rb.dump();
  EXPECT_EQ(rb["program"], "demo-reveal");
  EXPECT_FALSE(rc["ok"].get<bool>());
  EXPECT_EQ(rc["error"], "not playing");
  EXPECT_EQ(d.process->stop(SIGTERM, std::chrono::seconds(20)), 0);
}

TEST(Daemon, MalformedLinesGetAnErrorReplyAndTheDaemonKeepsRunning) {
  Daemon d(Daemon::sim_gimbal());
  SocketClient c(d.socket);
  ASSERT_TRUE(c.connected());
  const std::vector<std::string> bad = {
      "not json",
      "[1, 2, 3]",
      "{\"cmd\": 5}",
      "{\"nocmd\": true}",
      "{\"cmd\": \"fly\"}",
      "{\"cmd\": \"start\", \"at\": \"noon\"}",
      "{\"cmd\": \"subscribe\", \"rate_hz\": -3}",
      "{\"cmd\": \"load\"}",
      "{\"cmd\": \"load\", \"path\": \"/nonexistent/program.yaml\"}",
      "{\"cmd\": \"load\", \"program\": {\"name\": \"x\", \"keyframes\": [{\"t\": 0, \"quat\": [0, 0, 0, 0]}]}}",
      "{\"cmd\": \"goto\", \"quat\": [1, 0]}",
      "{\"cmd\": \"goto\", \"euler_deg\": {\"seq\": \"ZYX\", \"angles\": [0, 0, 80]}}",  // roll beyond ±45°
      "{\"cmd\": \"status\"",
      std::string("{\"cmd\": \"st\xff\xfe\"}"),
      "{\"cmd\": \"jog\", \"joints_dps\": [1, 0]}",            // the gimbal has three axes
      "{\"cmd\": \"save\", \"path\": \"/tmp/nothing.yaml\"}",  // nothing recorded
      "{\"cmd\": \"record\", \"live\": false}",                // no live recording running
  };
  for (const std::string& line : bad) {
    SCOPED_TRACE(line);
    const json r = c.request_raw(line);
    ASSERT_TRUE(r.is_object());
    EXPECT_FALSE(r["ok"].get<bool>());
    EXPECT_FALSE(r.value("error", "").empty());
  }
  // Longer than 64 KiB, split over several writes: one error, then the connection still works.
  std::string huge = "{\"cmd\": \"status\", \"pad\": \"" + std::string(70 * 1024, 'x') + "\"}";
  const json r = c.request_raw(huge);
  EXPECT_FALSE(r["ok"].get<bool>());
  EXPECT_NE(r["error"].get<std::string>().find("64 KiB"), std::string::npos);
  const json s = c.request({{"cmd", "status"}});
  EXPECT_TRUE(s["ok"].get<bool>());
  EXPECT_EQ(s["state"], "idle");
  EXPECT_EQ(d.process->stop(SIGTERM, std::chrono::seconds(20)), 0);
}

TEST(Daemon, LifecycleThroughQservoCtl) {
  Daemon d(Daemon::sim_gimbal());
  const std::string ctl = std::string(QSERVO_CLI) + " ctl --socket " + d.socket + " ";
  ASSERT_TRUE(SocketClient(d.socket).connected());
  EXPECT_EQ(test::run_process(ctl + "start").exit_code, 1) << "nothing loaded";
  auto r = test::run_process(ctl + "load path=" + program("demo.yaml") + " retime=true");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  r = test::run_process(ctl + "start");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  json s = d.wait_state("playing", 20);
  EXPECT_EQ(s["program"], "demo-reveal");
  EXPECT_EQ(test::run_process(ctl + "pause").exit_code, 0);
  s = d.wait_state("paused", 5);
  EXPECT_EQ(test::run_process(ctl + "resume").exit_code, 0);
  EXPECT_EQ(test::run_process(ctl + "stop").exit_code, 0);
  s = d.wait_state("holding", 10);
  EXPECT_EQ(s["state"], "holding");
  r = test::run_process(ctl + "goto 'euler_deg={\"seq\": \"ZYX\", \"angles\": [30, 10, 0]}' duration=1.5");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  s = d.wait_state("approaching", 5);
  s = d.wait_state("holding", 20);
  ASSERT_EQ(s["joints_deg"].size(), 3u);
  EXPECT_NEAR(s["joints_deg"][0].get<double>(), 30.0, 0.05);
  EXPECT_EQ(test::run_process(ctl + "reset").exit_code, 0);
  d.wait_state("idle", 5);
  // Teach-in through ctl: a jog (dead-man 200 ms), a key recorded, the second refused for
  // its time, the program saved.
  r = test::run_process(ctl + "jog joints_dps=[10,0,0] timeout_ms=200");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  s = d.wait_state("holding", 10);
  EXPECT_EQ(s["state"], "holding") << "the dead-man stopped it";
  r = test::run_process(ctl + "record hold=1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  r = test::run_process(ctl + "record t=0.5");
  EXPECT_EQ(r.exit_code, 1) << "before the first key's end: " << r.output;
  EXPECT_NE(r.output.find("previous keyframe"), std::string::npos) << r.output;
  const std::string saved = d.device.dir() + "/one.yaml";
  r = test::run_process(ctl + "save path=" + saved);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(saved));
  EXPECT_EQ(test::run_process(ctl + "save").exit_code, 1) << "no path";
  EXPECT_EQ(test::run_process(ctl + "bogus").exit_code, 1);
  EXPECT_EQ(test::run_process(ctl + "status notakeyvalue").exit_code, 2);
  EXPECT_EQ(d.process->stop(SIGTERM, std::chrono::seconds(20)), 0);
  EXPECT_EQ(test::run_process(ctl + "status").exit_code, 2) << "no daemon";
}

TEST(Daemon, LoadTakesAProgramMappingAndRefusesInfeasibleOnesWithTheViolations) {
  Daemon d(Daemon::sim_gimbal());
  json p = {{"name", "inline"},
            {"keyframes", json::array({{{"t", 0.0}, {"quat", {1, 0, 0, 0}}},
                                       {{"t", 2.0}, {"euler_deg", {{"seq", "ZYX"}, {"angles", {40, 0, 0}}}}}})}};
  json r = d.ask({{"cmd", "load"}, {"program", p}});
  EXPECT_TRUE(r["ok"].get<bool>()) << r.dump();
  EXPECT_EQ(r["program"], "inline");
  p["keyframes"][1]["t"] = 0.05;  // 40° in 50 ms: far beyond the yaw limits
  r = d.ask({{"cmd", "load"}, {"program", p}});
  EXPECT_FALSE(r["ok"].get<bool>());
  EXPECT_GT(r["violations"].size(), 0u) << r.dump();
  EXPECT_EQ(d.process->stop(SIGTERM, std::chrono::seconds(20)), 0);
}

TEST(Daemon, SlowSubscriberIsDroppedWhileOthersAndTheLoopCarryOn) {
  Daemon d(Daemon::sim_gimbal());
  SocketClient slow(d.socket), fast(d.socket);
  ASSERT_TRUE(slow.connected() && fast.connected());
  int small = 4096;
  setsockopt(slow.fd(), SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
  ASSERT_TRUE(slow.send_raw("{\"cmd\": \"subscribe\", \"rate_hz\": 1000}\n"));
  const json sub = fast.request({{"cmd", "subscribe"}, {"rate_hz", 50}});
  ASSERT_TRUE(sub["ok"].get<bool>());
  // The fast subscriber reads; the slow one never does, until the daemon drops it.
  int events = 0;
  std::uint64_t first_cycle = 0, last_cycle = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(6);
  while (std::chrono::steady_clock::now() < until) {
    auto line = fast.read_line(std::chrono::seconds(5));
    ASSERT_TRUE(line);
    const json e = json::parse(*line);
    if (e.value("event", "") != "telemetry") continue;
    ++events;
  }
  EXPECT_GT(events, 100);  // about 50 Hz for 6 s, allowing for stalls
  (void)first_cycle;
  (void)last_cycle;
  // The slow client was dropped: what it can still read ends in end-of-file.
  std::string drained;
  bool closed = false;
  const auto drain_until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (std::chrono::steady_clock::now() < drain_until) {
    char buf[65536];
    const ssize_t n = recv(slow.fd(), buf, sizeof buf, 0);
    if (n == 0) {
      closed = true;
      break;
    }
    if (n < 0) break;
  }
  EXPECT_TRUE(closed) << "the daemon keeps a subscriber that does not read";
  const json s = fast.request({{"cmd", "status"}});
  EXPECT_TRUE(s["ok"].get<bool>());
  EXPECT_EQ(d.process->stop(SIGTERM, std::chrono::seconds(20)), 0);
}

TEST(Daemon, SigtermMidMoveDeceleratesWithinTheLimitsDisablesAndExitsZero) {
  Daemon d(Daemon::sim_gimbal());
  ASSERT_TRUE(d.ask({{"cmd", "load"}, {"path", program("demo.yaml")}, {"retime", true}})["ok"].get<bool>());
  ASSERT_TRUE(d.ask({{"cmd", "start"}})["ok"].get<bool>());
  d.wait_state("playing", 20);
  // Into the whip pan, where the gimbal moves fastest.
  SocketClient c(d.socket);
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < until && c.request({{"cmd", "status"}}).value("t", 0.0) < 3.2)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_EQ(d.process->stop(SIGTERM, std::chrono::seconds(30)), 0);
  test::expect_stopped_within_limits(test::read_trace(d.trace), d.device.path());
}

TEST(Daemon, BadInputExitsTwoAndAnUnreachableDeviceExitsOne) {
  {
    Daemon d("name: x\nkinematics: gimbal3\naxes: [1, 2]\n");
    EXPECT_EQ(d.process->wait_exit(std::chrono::seconds(20)), 2);
  }
  {
    Daemon d(Daemon::sim_gimbal(), {"--program", "/nonexistent.yaml"});
    EXPECT_EQ(d.process->wait_exit(std::chrono::seconds(20)), 2);
  }
  {
    Daemon d(test::with_transport("devices/gimbal3.yaml", "{kind: modbus_tcp, host: 127.0.0.1, port: 9, unit_id: 1}"));
    EXPECT_EQ(d.process->wait_exit(std::chrono::seconds(30)), 1);
  }
}

TEST(QservoRun, PlaysTheDemoOnTheSimulatedGimbalAndWritesTraceAndSummary) {
  test::TempFile dev(test::with_transport("devices/gimbal3.yaml", "{kind: sim}"), "device.yaml");
  const std::string trace = dev.dir() + "/trace.csv", summary = dev.dir() + "/summary.json";
  const auto r = test::run_process(std::string(QSERVO_CLI) + " run " + program("demo.yaml") + " --device " +
                                   dev.path() + " --retime --trace " + trace + " --summary-json " + summary);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("result: completed"), std::string::npos) << r.output;
  const json s = json::parse(test::read_text(summary));
  EXPECT_EQ(s["result"], "completed");
  for (const char* k : {"duration_s", "cycles", "deadline_misses", "missed_replies"}) EXPECT_TRUE(s.contains(k)) << k;
  EXPECT_TRUE(s["pointing_error_deg"].contains("rms") && s["pointing_error_deg"].contains("max"));
  EXPECT_TRUE(s["late_us"].contains("p50") && s["late_us"].contains("p99") && s["late_us"].contains("max"));
  EXPECT_TRUE(s["exchange_us"].contains("p50") && s["exchange_us"].contains("p99"));
  EXPECT_TRUE(s["faults"].is_array() && s["faults"].empty());
  EXPECT_GT(s["cycles"].get<int>(), 2000);
  EXPECT_EQ(test::read_trace(trace).state.back(), "idle");
}

TEST(QservoRun, BadInputExitsTwoAndNothingMoves) {
  test::TempFile dev(test::with_transport("devices/gimbal3.yaml", "{kind: sim}"), "device.yaml");
  test::TempFile bad("name: x\nkeyframes:\n  - {t: 0, quat: [0, 0, 0, 0]}\n", "bad.yaml");
  const auto r = test::run_process(std::string(QSERVO_CLI) + " run " + bad.path() + " --device " + dev.path());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("bad.yaml:3:"), std::string::npos) << r.output;
  const auto too_fast =
      test::run_process(std::string(QSERVO_CLI) + " run " + program("whip_too_fast.yaml") + " --device " + dev.path());
  EXPECT_EQ(too_fast.exit_code, 1) << too_fast.output;
}

}  // namespace
}  // namespace qservo
