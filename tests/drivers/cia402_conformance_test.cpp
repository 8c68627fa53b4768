// The CiA 402 line conformance suite: drivers::Cia402Device against three drives, each its own
// unit id, over four backends:
//   InProcess      the simulated line served by a sim::ModbusServer on a thread of this test;
//   QservoSimTcp   a qservo-sim process over Modbus TCP (config/devices/wrist3_cia402_tcp.yaml);
//   QservoSimRtu   qservo-sim on a pty, the line's timing emulated (wrist3_cia402.yaml);
//   Pymodbus       tests/drivers/pymodbus_cia402_drive.py, CiA 402 drives written on Debian's
//                  pymodbus from the profile, not from qservo's code.
// Real-time rigs on a machine that stalls up to ~120 ms: they count cycles, bound what matters
// (the state reached, the order of the steps, a fault named) and never assert a latency.
#include <gtest/gtest.h>
#include <signal.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <regex>
#include <sstream>
#include <thread>

#include "qservo/base/units.hpp"
#include "qservo/config/device_file.hpp"
#include "qservo/drivers/cia402_device.hpp"
#include "qservo/sim/modbus_server.hpp"
#include "support/child_process.hpp"
#include "support/process.hpp"
#include "support/sim_peer.hpp"
#include "support/temp_file.hpp"

namespace qservo::test {
namespace {

using namespace std::chrono_literals;

enum class LineKind { kInProcess, kSimTcp, kSimRtu, kPymodbus };
const char* line_name(LineKind k) {
  switch (k) {
    case LineKind::kInProcess: return "InProcess";
    case LineKind::kSimTcp: return "QservoSimTcp";
    case LineKind::kSimRtu: return "QservoSimRtu";
    case LineKind::kPymodbus: return "Pymodbus";
  }
  return "unknown";
}

const std::string kWristTcp = std::string(QSERVO_CONFIG_DIR) + "/devices/wrist3_cia402_tcp.yaml";
const std::string kWristRtu = std::string(QSERVO_CONFIG_DIR) + "/devices/wrist3_cia402.yaml";

std::string read_text_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The object map as the pymodbus drive's --objects takes it.
std::string objects_json(const cia402::ObjectMap& o) {
  std::ostringstream j;
  j << "{\"controlword\": " << o.controlword << ", \"statusword\": " << o.statusword
    << ", \"error_code\": " << o.error_code << ", \"modes_of_operation\": " << o.modes_of_operation
    << ", \"modes_of_operation_display\": " << o.modes_of_operation_display
    << ", \"position_actual\": " << o.position_actual << ", \"target_position\": " << o.target_position;
  j << ", \"velocity_actual\": " << (o.velocity_actual ? std::to_string(*o.velocity_actual) : "null");
  j << ", \"velocity_offset\": " << (o.velocity_offset ? std::to_string(*o.velocity_offset) : "null");
  j << ", \"interpolation_period\": " << (o.interpolation_period ? std::to_string(*o.interpolation_period) : "null")
    << "}";
  return j.str();
}

/// A line of three drives and the device that drives it, with the peer's log.
class LineRig {
 public:
  /// `fault_at_s` (> 0): the peer latches a drive fault on unit `fault_unit` then.
  explicit LineRig(LineKind kind, double fault_at_s = 0.0, int fault_unit = 2) : kind_(kind) {
    auto cfg = host::load_device_file(kind == LineKind::kSimRtu ? kWristRtu : kWristTcp);
    if (!cfg) {
      ADD_FAILURE() << cfg.error().what();
      return;
    }
    cfg_ = *cfg;
    start_ = std::chrono::steady_clock::now();
    if (!start_peer(fault_at_s, fault_unit)) return;
    auto d = drivers::Cia402Device::create(cfg_.model, cfg_.transport, *cfg_.cia402);
    if (!d) {
      ADD_FAILURE() << d.error().what();
      return;
    }
    device_ = std::move(*d);
  }
  ~LineRig() {
    stop_ = true;
    if (serving_.joinable()) serving_.join();
  }

  [[nodiscard]] drivers::Cia402Device* device() { return device_.get(); }
  [[nodiscard]] const host::DeviceConfig& config() const { return cfg_; }
  [[nodiscard]] std::chrono::nanoseconds period() const {
    return std::chrono::nanoseconds(static_cast<long long>(1e9 / cfg_.model.rate_hz));
  }
  [[nodiscard]] DeviceTime now() const {
    return std::chrono::duration_cast<DeviceTime>(std::chrono::steady_clock::now() - start_);
  }
  void wait_until(DeviceTime t) const {
    const auto target = std::chrono::duration_cast<std::chrono::nanoseconds>((start_ + t).time_since_epoch()).count();
    const timespec ts{static_cast<time_t>(target / 1000000000), static_cast<long>(target % 1000000000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
  /// The peer's log so far (the in-process line logs nothing of its own).
  [[nodiscard]] std::string peer_log() const {
    const std::string path = sim_ ? sim_->log_path() : log_ ? log_->path() : std::string();
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  [[nodiscard]] bool logs_states() const { return kind_ != LineKind::kInProcess; }

 private:
  bool start_peer(double fault_at_s, int fault_unit) {
    std::vector<std::string> faults;
    if (kind_ == LineKind::kInProcess) {
      sim::ServerOptions o;
      o.wire = sim::Wire::kTcp;
      o.port = 0;
      o.cia402 = *cfg_.cia402;
      if (fault_at_s > 0.0) {
        o.faults.drive_fault_at = std::chrono::duration_cast<DeviceTime>(std::chrono::duration<double>(fault_at_s));
        o.faults.fault_unit = static_cast<std::uint8_t>(fault_unit);
      }
      auto s = sim::ModbusServer::create(cfg_.model, cfg_.sim, o);
      if (!s) {
        ADD_FAILURE() << s.error().what();
        return false;
      }
      server_ = std::move(*s);
      cfg_.transport.port = server_->port();
      serving_ = std::thread([this] { server_->serve(stop_); });
      return true;
    }
    if (kind_ == LineKind::kSimTcp || kind_ == LineKind::kSimRtu) {
      if (fault_at_s > 0.0)
        faults = {"--drive-fault-at", std::to_string(fault_at_s), "--fault-unit", std::to_string(fault_unit)};
      sim_ = std::make_unique<SimPeer>(kind_ == LineKind::kSimTcp ? SimWire::kTcp : SimWire::kPty,
                                       kind_ == LineKind::kSimRtu ? kWristRtu : kWristTcp, faults);
      if (kind_ == LineKind::kSimTcp) {
        cfg_.transport.port = sim_->port();
        return sim_->port() != 0;
      }
      cfg_.transport.device = sim_->link();
      cfg_.transport.rs485 = false;  // a pty has no RS-485 mode
      return true;
    }
    log_ = std::make_unique<TempFile>("", "cia402_peer.log");
    std::vector<std::string> argv = {"/usr/bin/python3",
                                     std::string(QSERVO_TEST_SOURCE_DIR) + "/drivers/pymodbus_cia402_drive.py",
                                     "--port",
                                     "0",
                                     "--units",
                                     "1,2,3",
                                     "--objects",
                                     objects_json(cfg_.cia402->objects),
                                     "--log",
                                     log_->path()};
    if (fault_at_s > 0.0)
      argv.insert(argv.end(), {"--fault-unit", std::to_string(fault_unit), "--fault-at", std::to_string(fault_at_s)});
    peer_log_ = std::make_unique<TempFile>("", "cia402_peer.out");
    peer_ = std::make_unique<ChildProcess>(argv, peer_log_->path());
    const auto port = wait_listening(*peer_, 20s);
    if (!port) {
      ADD_FAILURE() << "the pymodbus drive did not start";
      return false;
    }
    cfg_.transport.port = *port;
    return true;
  }

  LineKind kind_;
  host::DeviceConfig cfg_;
  std::chrono::steady_clock::time_point start_;
  std::unique_ptr<sim::ModbusServer> server_;
  std::atomic<bool> stop_{false};
  std::thread serving_;
  std::unique_ptr<SimPeer> sim_;
  std::unique_ptr<ChildProcess> peer_;
  std::unique_ptr<TempFile> log_;
  std::unique_ptr<TempFile> peer_log_;
  std::unique_ptr<drivers::Cia402Device> device_;
};

/// Cycles the device at its rate with a fresh heartbeat each cycle.
class Stream {
 public:
  explicit Stream(LineRig& rig) : rig_(rig), next_(rig.now()) {}
  DeviceCommand command;
  DeviceFeedback feedback;
  IoResult last = IoResult::kLost;

  IoResult step() {
    command.heartbeat = ++heartbeat_;
    rig_.wait_until(next_);
    DeviceFeedback fb = feedback;
    last = rig_.device()->exchange(rig_.now(), command, fb);
    if (last == IoResult::kOk || last == IoResult::kHold) {
      EXPECT_EQ(fb.heartbeat_echo, command.heartbeat);
      feedback = fb;
    }
    next_ += rig_.period();
    if (rig_.now() > next_ + rig_.period()) next_ = rig_.now() + rig_.period();
    return last;
  }
  bool until(const std::function<bool()>& done, int max_cycles) {
    for (int i = 0; i < max_cycles; ++i) {
      step();
      if (done()) return true;
    }
    return false;
  }
  void run(int n) {
    for (int i = 0; i < n; ++i) step();
  }

 private:
  LineRig& rig_;
  DeviceTime next_;
  std::uint16_t heartbeat_ = 0;
};

// Per unit, the states its log says it entered, in order ("unit 2 (a2): A -> B" from
// qservo-sim, "unit=2 controlword=0x0006 a->b" from the pymodbus drive).
std::map<int, std::vector<std::string>> states_entered(std::string log) {
  std::replace(log.begin(), log.end(), '_', ' ');
  std::map<int, std::vector<std::string>> out;
  const std::regex line(R"(unit[ =](\d+)\b[^\n]*?->\s*([a-z ]*[a-z]))");
  for (auto it = std::sregex_iterator(log.begin(), log.end(), line); it != std::sregex_iterator(); ++it) {
    std::vector<std::string>& states = out[std::stoi((*it)[1])];
    if (states.empty() || states.back() != (*it)[2]) states.push_back((*it)[2]);  // a write that changed nothing
  }
  return out;
}

class Cia402Conformance : public ::testing::TestWithParam<LineKind> {};

TEST_P(Cia402Conformance, ConfigureFindsEveryUnitInCyclicSynchronousPosition) {
  LineRig rig(GetParam());
  ASSERT_NE(rig.device(), nullptr);
  auto info = rig.device()->configure(rig.now(), DeviceSettings{});
  ASSERT_TRUE(info) << info.error().what();
  EXPECT_EQ(info->axis_count, 3u);
  EXPECT_GT(info->enable_time.count(), 0);
  auto reports = rig.device()->probe();
  ASSERT_TRUE(reports) << reports.error().what();
  ASSERT_EQ(reports->size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ((*reports)[i].unit, i + 1);
    EXPECT_EQ((*reports)[i].mode_display, cia402::kModeCsp) << "unit " << i + 1;
    EXPECT_EQ((*reports)[i].state, cia402::State::kSwitchOnDisabled) << cia402::to_string((*reports)[i].state);
    EXPECT_EQ((*reports)[i].error_code, 0);
  }
}

TEST_P(Cia402Conformance, EnablesEveryDriveInOrderFollowsTargetsAndShutsDown) {
  LineRig rig(GetParam());
  ASSERT_NE(rig.device(), nullptr);
  ASSERT_TRUE(rig.device()->configure(rig.now(), DeviceSettings{}));
  ASSERT_EQ(rig.device()->activate(rig.now()), IoResult::kOk);
  Stream s(rig);
  s.run(3);  // idle: disabled, the feedback gives the measured pose
  ASSERT_EQ(s.last, IoResult::kOk);
  const DeviceFeedback at_rest = s.feedback;
  s.command.position_rad = at_rest.position_rad;
  s.command.control = bits(ControlBit::kEnable);
  const int enable_cycles = 200;
  ASSERT_TRUE(s.until([&] { return s.feedback.has(StatusBit::kEnabled); }, enable_cycles))
      << "not enabled; last " << to_string(s.last);
  for (std::size_t i = 0; i < 3; ++i)  // target := actual: enabling moved nothing
    EXPECT_NEAR(s.feedback.position_rad[i], at_rest.position_rad[i], 0.01 * kRadPerDeg) << "axis " << i;

  // A ramp on every axis, then a hold.
  const std::array<double, 3> goal_deg = {10.0, -5.0, 3.0};
  const int ramp = static_cast<int>(rig.config().model.rate_hz);  // one second
  for (int k = 1; k <= ramp; ++k) {
    const double u = static_cast<double>(k) / ramp;
    for (std::size_t i = 0; i < 3; ++i) {
      s.command.position_rad[i] = at_rest.position_rad[i] + u * goal_deg[i] * kRadPerDeg;
      s.command.velocity_rad_s[i] = goal_deg[i] * kRadPerDeg;
    }
    s.step();
  }
  s.command.velocity_rad_s = {};
  s.run(ramp / 2);
  ASSERT_EQ(s.last, IoResult::kOk);
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_NEAR(s.feedback.position_rad[i], s.command.position_rad[i], 0.05 * kRadPerDeg) << "axis " << i;

  // Enable low: shutdown on every drive, the power stage off.
  s.command.control = 0;
  ASSERT_TRUE(s.until([&] { return s.last == IoResult::kOk && !s.feedback.has(StatusBit::kEnabled); }, 50));
  s.run(3);
  ASSERT_EQ(rig.device()->deactivate(rig.now()), IoResult::kOk);
  auto reports = rig.device()->probe();
  ASSERT_TRUE(reports) << reports.error().what();
  for (const auto& r : *reports) EXPECT_EQ(r.state, cia402::State::kReadyToSwitchOn) << "unit " << int(r.unit);

  if (!rig.logs_states()) return;
  const auto entered = states_entered(rig.peer_log());
  for (int unit = 1; unit <= 3; ++unit) {
    ASSERT_TRUE(entered.count(unit)) << "no state change of unit " << unit << " in the log:\n" << rig.peer_log();
    const std::vector<std::string> want = {"ready to switch on", "switched on", "operation enabled",
                                           "ready to switch on"};
    EXPECT_EQ(entered.at(unit), want) << "unit " << unit;
  }
}

TEST_P(Cia402Conformance, AFaultOnOneUnitHoldsNamesItAndAResetRecovers) {
  LineRig rig(GetParam(), 1.5, 2);
  ASSERT_NE(rig.device(), nullptr);
  ASSERT_TRUE(rig.device()->configure(rig.now(), DeviceSettings{}));
  ASSERT_EQ(rig.device()->activate(rig.now()), IoResult::kOk);
  Stream s(rig);
  s.run(2);
  s.command.position_rad = s.feedback.position_rad;
  s.command.control = bits(ControlBit::kEnable);
  ASSERT_TRUE(s.until([&] { return s.feedback.has(StatusBit::kEnabled); }, 200));
  const int cycles_to_fault = static_cast<int>(4.0 * rig.config().model.rate_hz);
  ASSERT_TRUE(s.until([&] { return s.last == IoResult::kHold; }, cycles_to_fault)) << "no fault reported";
  EXPECT_TRUE(s.feedback.has(StatusBit::kFault));
  EXPECT_EQ(s.feedback.fault, FaultCode::kDriveFault);
  EXPECT_EQ(s.feedback.detail.unit, 2);
  EXPECT_EQ(s.feedback.detail.axis, 1);
  // The error code comes in the next cycle (the faulted drive's write slot reads it).
  ASSERT_TRUE(s.until([&] { return s.feedback.detail.code != 0; }, 20));
  EXPECT_NE(s.feedback.detail.code, 0);

  // The reset: bit 7 low then high to the faulted drive within the exchange; then idle.
  s.command.control = bits(ControlBit::kFaultReset);
  s.step();
  ASSERT_EQ(s.last, IoResult::kOk) << "the reset did not clear the fault";
  EXPECT_FALSE(s.feedback.has(StatusBit::kFault));
  s.command.control = 0;
  s.run(3);
  EXPECT_FALSE(s.feedback.has(StatusBit::kEnabled));
  // The next enable walks the sequence again from the measured pose.
  s.command.position_rad = s.feedback.position_rad;
  s.command.control = bits(ControlBit::kEnable);
  ASSERT_TRUE(s.until([&] { return s.feedback.has(StatusBit::kEnabled); }, 200));
  EXPECT_EQ(s.last, IoResult::kOk);
}

TEST_P(Cia402Conformance, AUnitNotOnTheLineIsNamed) {
  LineRig rig(GetParam());
  ASSERT_NE(rig.device(), nullptr);
  host::DeviceConfig cfg = rig.config();
  cfg.cia402->drives[2].unit_id = 9;
  auto d = drivers::Cia402Device::create(cfg.model, cfg.transport, *cfg.cia402);
  ASSERT_TRUE(d) << d.error().what();
  auto info = (*d)->configure(rig.now(), DeviceSettings{});
  ASSERT_FALSE(info);
  EXPECT_NE(info.error().message.find("unit 9 (axis a3)"), std::string::npos) << info.error().message;
}

// `qservo probe` on the line, as a commissioning engineer runs it: every unit by name, and not
// one state change on the drives (probe reads only).
TEST(Cia402Probe, NamesEveryUnitsStateAndWritesNothing) {
  SimPeer sim(SimWire::kTcp, kWristTcp);
  ASSERT_NE(sim.port(), 0);
  const std::string text = std::regex_replace(read_text_file(kWristTcp), std::regex("\n  port: [0-9]+"),
                                              "\n  port: " + std::to_string(sim.port()));
  TempFile dev(text, "wrist.yaml");
  const auto r = run_process(std::string(QSERVO_CLI) + " probe --device " + dev.path(), false);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("profile: cia402, mode csp; each cycle per drive: one FC23"), std::string::npos) << r.output;
  for (const char* unit :
       {"unit 1 (a1): switch on disabled", "unit 2 (a2): switch on disabled", "unit 3 (a3): switch on disabled"})
    EXPECT_NE(r.output.find(unit), std::string::npos) << unit << "\n" << r.output;
  EXPECT_NE(r.output.find("error code 0x0000 (none)"), std::string::npos) << r.output;
  EXPECT_TRUE(states_entered(read_text_file(sim.log_path())).empty()) << "probe moved a drive's state";
}

// A drive that never leaves "not ready to switch on" (the independent drive's --not-ready-s):
// the enable fails in its step's time with a fault naming the axis, unit, step and state.
TEST(Cia402Enable, AStepNotConfirmedInTimeIsAFaultNamingTheStepAndState) {
  auto cfg = host::load_device_file(kWristTcp);
  ASSERT_TRUE(cfg) << cfg.error().what();
  TempFile log("", "peer.out");
  ChildProcess peer(
      {"/usr/bin/python3", std::string(QSERVO_TEST_SOURCE_DIR) + "/drivers/pymodbus_cia402_drive.py", "--port", "0",
       "--units", "1,2,3", "--objects", objects_json(cfg->cia402->objects), "--not-ready-s", "60"},
      log.path());
  const auto port = wait_listening(peer, 20s);
  ASSERT_TRUE(port);
  cfg->transport.port = *port;
  cfg->cia402->state_timeout = 200ms;
  auto d = drivers::Cia402Device::create(cfg->model, cfg->transport, *cfg->cia402);
  ASSERT_TRUE(d) << d.error().what();
  const auto t0 = std::chrono::steady_clock::now();
  auto now = [&] { return std::chrono::duration_cast<DeviceTime>(std::chrono::steady_clock::now() - t0); };
  ASSERT_TRUE((*d)->configure(now(), DeviceSettings{}));
  ASSERT_EQ((*d)->activate(now()), IoResult::kOk);
  DeviceCommand c;
  c.control = bits(ControlBit::kEnable);
  DeviceFeedback fb;
  IoResult io = IoResult::kOk;
  for (int i = 0; i < 200 && io != IoResult::kHold; ++i) {
    c.heartbeat = static_cast<std::uint16_t>(i + 1);
    io = (*d)->exchange(now(), c, fb);
    std::this_thread::sleep_for(4ms);
  }
  ASSERT_EQ(io, IoResult::kHold) << "the enable did not time out";
  EXPECT_EQ(fb.fault, FaultCode::kStateTimeout);
  EXPECT_EQ(fb.detail.axis, 0);
  EXPECT_EQ(fb.detail.unit, 1);
  ASSERT_NE(fb.detail.step, nullptr);
  ASSERT_NE(fb.detail.state, nullptr);
  EXPECT_STREQ(fb.detail.step, "disable voltage");  // the way out of not ready is its own
  EXPECT_STREQ(fb.detail.state, "not ready to switch on");
  EXPECT_FALSE(fb.has(StatusBit::kEnabled));
}

INSTANTIATE_TEST_SUITE_P(Lines, Cia402Conformance,
                         ::testing::Values(LineKind::kInProcess, LineKind::kSimTcp, LineKind::kSimRtu,
                                           LineKind::kPymodbus),
                         [](const ::testing::TestParamInfo<LineKind>& p) { return line_name(p.param); });

}  // namespace
}  // namespace qservo::test
