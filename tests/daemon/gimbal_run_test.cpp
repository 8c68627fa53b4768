// The gimbals and heads people own, end to end: `qservo run` of the demo program on qservo-sim's
// simulated SimpleBGC controller and Pelco-D head on a pty, and its MAVLink gimbal device over
// UDP, each from the shipped example file with only its transport pointed at the simulator.
// Each run completes within the device's limits and tracks within docs/reference/targets.md's figures plus
// what the protocol's own units cannot express.
#include <gtest/gtest.h>

#include <regex>

#include "daemon/demo_run.hpp"

namespace qservo {
namespace {
using test::SimPeer;
using test::SimWire;

std::string shipped(const std::string& name) { return std::string(QSERVO_CONFIG_DIR) + "/devices/" + name; }

// The shipped file with its serial device replaced by the simulator's pty link.
std::function<std::string(const SimPeer&)> on_pty(const std::string& file) {
  return [file](const SimPeer& sim) {
    return std::regex_replace(test::read_text(file), std::regex("\n  device: [^ \n]+"), "\n  device: " + sim.link());
  };
}

// docs/reference/targets.md: RMS pointing error <= 0.05 deg outside stalls.
constexpr double kTrackingRmsDeg = 0.05;

TEST(GimbalRun, TheDemoCompletesOnASimpleBgcController) {
  test::DemoRun d;
  d.wire = SimWire::kPty;
  d.shipped = shipped("gimbal3_simplebgc.yaml");
  d.pointed = on_pty(d.shipped);
  // One SimpleBGC angle unit is 360/16384 = 0.022 deg: the setpoint is rounded to it.
  d.rms_bound_deg = kTrackingRmsDeg + 360.0 / 16384.0;
  d.check_sim_log = [](const std::string& log) {
    EXPECT_NE(log.find("motors on"), std::string::npos) << "MOTORS_ON never reached the controller:\n" << log;
  };
  (void)test::run_demo(d);
}

// A Pelco-D head is positioned, not servoed: it is sent where the path will be and moves
// there by itself, at 20 Hz on a 9600-baud line, and each axis's position is read every other
// cycle. Its pointing error is its positioning lag times the path's speed (about 3 deg RMS for
// the demo, whose pan runs near the head's 60 deg/s), so docs/reference/targets.md's tracking figure is not
// the measure. What is held instead: the head follows the setpoints' shape within its lag,
// each axis at most three cycles behind, with little left once that lag is taken out.
TEST(GimbalRun, TheDemoCompletesOnAPelcoDHead) {
  test::DemoRun d;
  d.wire = SimWire::kPty;
  d.shipped = shipped("pan_tilt_pelco_d.yaml");
  d.pointed = on_pty(d.shipped);
  d.sim_args = {"--baud", "9600"};  // the shipped head's line
  d.rms_bound_deg = 4.0;            // the lag at the path's speed; the shape is checked below
  d.check_trace = [](const test::Trace& tr) {
    for (std::size_t axis = 0; axis < 2; ++axis) {
      const test::AxisLag lag = test::axis_lag(tr, axis, 6);
      std::printf("axis %zu: %d cycles behind its setpoints, %.3f deg RMS left\n", axis, lag.rows,
                  lag.residual_rms_deg);
      EXPECT_LE(lag.rows, 3) << "axis " << axis;
      EXPECT_LE(lag.residual_rms_deg, 1.0) << "axis " << axis;
    }
  };
  (void)test::run_demo(d);
}

TEST(GimbalRun, TheDemoCompletesOnAMavlinkGimbalOverUdp) {
  test::DemoRun d;
  d.wire = SimWire::kUdp;
  d.shipped = shipped("gimbal3_mavlink.yaml");
  d.pointed = [file = d.shipped](const SimPeer& sim) {
    return std::regex_replace(test::read_text(file), std::regex("udp: \"?127\\.0\\.0\\.1:[0-9]+\"?"),
                              "udp: \"127.0.0.1:" + std::to_string(sim.port()) + "\"");
  };
  // SET_ATTITUDE carries a float quaternion: far finer than the targets.
  d.rms_bound_deg = kTrackingRmsDeg;
  (void)test::run_demo(d);
}

// A SimpleBGC controller that answers CMD_CONTROL with CMD_ERROR (qservo-sim's drive fault, 3 s
// in): the run ends in a fault naming the controller's error, and every axis holds.
TEST(GimbalRun, ACmdErrorFromTheSimpleBgcControllerHoldsAndIsReported) {
  const std::string file = shipped("gimbal3_simplebgc.yaml");
  for (int attempt = 1; attempt <= 5; ++attempt) {
    SimPeer sim(SimWire::kPty, file, {"--drive-fault-at", "3"});
    test::TempFile device(on_pty(file)(sim), "device.yaml");
    const std::string trace = device.dir() + "/trace.csv";
    const std::string summary = device.dir() + "/summary.json";
    const auto r = test::run_process(std::string(QSERVO_CLI) + " run " + test::kDemoProgram + " --retime --device " +
                                     device.path() + " --trace " + trace + " --summary-json " + summary);
    if (test::machine_stall(r.output) && attempt < 5) continue;  // the machine's, not the controller's
    EXPECT_EQ(r.exit_code, 1) << r.output;
    const nlohmann::json s = nlohmann::json::parse(test::read_text(summary));
    EXPECT_EQ(s["result"], "fault") << s.dump();
    ASSERT_FALSE(s["faults"].empty()) << s.dump();
    const std::string fault = s["faults"][0].get<std::string>();
    EXPECT_NE(fault.find("operation failed"), std::string::npos) << fault;
    EXPECT_NE(fault.find("error code 0x000A"), std::string::npos) << fault;
    const test::Trace tr = test::read_trace(trace);
    test::expect_within_limits(tr, device.path());
    // In fault the setpoint is the measured pose (the controller holds on its own): by the
    // end of the run nothing moves.
    ASSERT_LT(tr.first("fault"), tr.size());
    const std::size_t last = tr.size() - 1;
    for (std::size_t i = 0; i < tr.cmd[last].size(); ++i)
      EXPECT_NEAR(tr.cmd[last][i], tr.cmd[last - 1][i], 1e-4) << "axis " << i << " still commanded to move";
    return;
  }
}

}  // namespace
}  // namespace qservo
