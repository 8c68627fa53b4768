// The conformance suite over qservo-sim's MAVLink gimbal front end as a real process, on UDP
// and on a pty (MAVLink over a serial line at 115200 with wire timing): the shipped example
// (config/devices/gimbal3_mavlink.yaml) pointed at the simulator drives it through
// drivers::MavlinkGimbalDevice: contact, a setpoint stream followed, a drive fault that comes
// back as a failure flag and holds, a gimbal that stops answering (lost after 1 s of
// silence), feedback that stays current after the host stalls or pauses before its first
// cycle (counted in cycles), `qservo probe`. Real time on a machine that stalls up to ~120 ms:
// misses are counted and bounded loosely, never a latency.
#include <gtest/gtest.h>
#include <time.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <numbers>
#include <ostream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "qservo/base/units.hpp"
#include "qservo/config/device_file.hpp"
#include "qservo/drivers/mavlink_gimbal_device.hpp"
#include "support/process.hpp"
#include "support/sim_peer.hpp"
#include "support/temp_file.hpp"

namespace qservo::test {

// The wire in the tests' names and messages.
void PrintTo(SimWire w, std::ostream* os) { *os << (w == SimWire::kUdp ? "udp" : "pty"); }

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

std::string example_text() {
  std::ifstream in(std::string(QSERVO_CONFIG_DIR) + "/devices/gimbal3_mavlink.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The example with its transport line replaced.
std::string with_transport(const std::string& line) {
  std::string text = example_text();
  const std::string from = "udp: \"127.0.0.1:14560\"";
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "the shipped example's udp line";
  if (at != std::string::npos) text.replace(at, from.size(), line);
  return text;
}

// qservo-sim serving the example over `wire`, and the host's file pointed at it.
struct SimGimbal {
  SimGimbal(SimWire wire, std::vector<std::string> extra = {})
      : sim_file(wire == SimWire::kUdp ? example_text() : with_transport("device: /dev/null\n  baud: 115200"),
                 "gimbal3_mavlink.yaml"),
        peer(wire, sim_file.path(), std::move(extra)),
        host_file(wire == SimWire::kUdp ? with_transport("udp: \"127.0.0.1:" + std::to_string(peer.port()) + "\"")
                                        : with_transport("device: " + peer.link() + "\n  baud: 115200"),
                  "host.yaml") {
    auto c = host::load_device_file(host_file.path());
    EXPECT_TRUE(c) << c.error().what();
    if (c) cfg = *c;
  }
  std::unique_ptr<drivers::MavlinkGimbalDevice> device() const {
    auto d =
        drivers::MavlinkGimbalDevice::create(cfg.model, cfg.transport, cfg.mavlink.value_or(mavlink::GimbalSettings{}));
    EXPECT_TRUE(d) << d.error().what();
    return d ? std::move(*d) : nullptr;
  }
  TempFile sim_file;
  SimPeer peer;
  TempFile host_file;
  host::DeviceConfig cfg;
};

void sleep_until(Clock::time_point t) {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
  const timespec ts{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

struct Cycles {
  int ok = 0, missed = 0, hold = 0, lost = 0;
  int first_hold = -1;
  double last_ok_s = -1.0, lost_s = -1.0;
  double worst_error_deg = 0.0;  // |feedback - the nearer of this and the previous setpoint|, after the settle time
  std::vector<IoResult> results;
  DeviceFeedback fb{};
};

using Target = std::function<std::array<double, 3>(double)>;  // joint setpoint [deg] at t [s]

// Cycles at `rate_hz` for `seconds` (stopping at kLost), the target at t = k / rate and the
// device clock at t0_s + t. A slot the host slept through is skipped, as the daemon's loop
// does, not made up.
Cycles run_cycles(drivers::MavlinkGimbalDevice& dev, double rate_hz, double seconds, const Target& target,
                  double settle_s = 1e9, double t0_s = 0.0) {
  Cycles r;
  const double period = 1.0 / rate_hz;
  const auto start = Clock::now();
  std::array<double, 3> previous = target(0.0);
  int k = 0;
  while (k < static_cast<int>(seconds * rate_hz)) {
    const double t = k * period;
    const auto goal = target(t);
    // Velocity feedforward by a central difference of the target.
    const auto ahead = target(t + 1e-3), behind = target(t - 1e-3);
    DeviceCommand c;
    c.control = bits(ControlBit::kEnable);
    c.heartbeat = static_cast<std::uint16_t>(k);
    for (std::size_t i = 0; i < 3; ++i) {
      c.position_rad[i] = goal[i] * kRadPerDeg;
      c.velocity_rad_s[i] = (ahead[i] - behind[i]) / 2e-3 * kRadPerDeg;
    }
    const IoResult res =
        dev.exchange(DeviceTime(std::chrono::nanoseconds(static_cast<long long>((t0_s + t) * 1e9))), c, r.fb);
    r.results.push_back(res);
    if (res == IoResult::kOk) {
      ++r.ok;
      r.last_ok_s = t0_s + t;
      if (t > settle_s)
        for (std::size_t i = 0; i < 3; ++i) {
          const double fb = r.fb.position_rad[i] * kDegPerRad;
          r.worst_error_deg = std::max(r.worst_error_deg, std::min(std::abs(fb - goal[i]), std::abs(fb - previous[i])));
        }
    } else if (res == IoResult::kMissed) {
      ++r.missed;
    } else if (res == IoResult::kHold) {
      if (r.first_hold < 0) r.first_hold = static_cast<int>(r.results.size()) - 1;
      ++r.hold;
    } else {
      ++r.lost;
      r.lost_s = t0_s + t;
      return r;
    }
    previous = goal;
    // The next slot not yet past.
    ++k;
    const auto next = start + std::chrono::nanoseconds(static_cast<long long>(k * period * 1e9));
    if (next < Clock::now())
      k = static_cast<int>(std::chrono::duration<double>(Clock::now() - start).count() / period) + 1;
    sleep_until(start + std::chrono::nanoseconds(static_cast<long long>(k * period * 1e9)));
  }
  return r;
}

const Target kRest = [](double) { return std::array<double, 3>{}; };

class MavlinkConformance : public ::testing::TestWithParam<SimWire> {};

TEST_P(MavlinkConformance, FollowsASetpointStreamWithinTheTravel) {
  SimGimbal sim(GetParam());
  auto dev = sim.device();
  ASSERT_TRUE(dev);
  auto info = dev->configure(DeviceTime{0}, DeviceSettings{});
  ASSERT_TRUE(info) << info.error().what() << "\nqservo-sim's log: " << sim.peer.log_path();
  EXPECT_EQ(info->axis_count, 3u);
  ASSERT_EQ(dev->activate(DeviceTime{0}), IoResult::kOk);
  // A figure well inside the travel and the limits, starting at rest at the home pose:
  // 1 - cos, peaks yaw 60°, roll 20°, pitch -40° (up), at 0.2 Hz (at most 38°/s).
  const auto figure = [](double t) {
    const double s = 1.0 - std::cos(2.0 * std::numbers::pi * 0.2 * std::max(0.0, t));
    return std::array<double, 3>{30.0 * s, 10.0 * s, -20.0 * s};
  };
  const Cycles r = run_cycles(*dev, sim.cfg.model.rate_hz, 6.0, figure, 1.0);
  EXPECT_EQ(r.lost, 0);
  EXPECT_EQ(r.hold, 0);
  EXPECT_GT(r.ok, 4 * r.missed) << r.missed << " missed";
  // The status reports the simulated drive a cycle after the setpoint it follows: within a
  // cycle's motion (0.4° at 38°/s and 100 Hz) of the nearer setpoint; 2° leaves room for a
  // stalled host.
  EXPECT_LT(r.worst_error_deg, 2.0);
  EXPECT_TRUE(r.fb.has(StatusBit::kEnabled));
  EXPECT_FALSE(r.fb.has(StatusBit::kFault));
  EXPECT_EQ(dev->parse_counts().bad_checksum, 0u);
  EXPECT_EQ(dev->deactivate(DeviceTime{0}), IoResult::kOk);
}

TEST_P(MavlinkConformance, APitchUpSetpointComesBackAsPitchUp) {
  SimGimbal sim(GetParam());
  auto dev = sim.device();
  ASSERT_TRUE(dev);
  ASSERT_TRUE(dev->configure(DeviceTime{0}, DeviceSettings{}));
  ASSERT_EQ(dev->activate(DeviceTime{0}), IoResult::kOk);
  // Ramp the pitch joint to -20° (the camera up) over a second and hold: the simulated gimbal
  // turned the way MAVLink's positive pitch says, and the status says so back as -20°.
  const auto ramp = [](double t) { return std::array<double, 3>{0.0, 0.0, -20.0 * std::clamp(t, 0.0, 1.0)}; };
  const Cycles r = run_cycles(*dev, sim.cfg.model.rate_hz, 2.5, ramp);
  EXPECT_GT(r.ok, 0);
  EXPECT_NEAR(r.fb.position_rad[2] * kDegPerRad, -20.0, 0.05);
  EXPECT_NEAR(r.fb.position_rad[0] * kDegPerRad, 0.0, 0.05);
  EXPECT_NEAR(r.fb.position_rad[1] * kDegPerRad, 0.0, 0.05);
}

TEST_P(MavlinkConformance, ADriveFaultIsAFailureFlagThatHolds) {
  SimGimbal sim(GetParam(), {"--drive-fault-at", "2"});
  auto dev = sim.device();
  ASSERT_TRUE(dev);
  ASSERT_TRUE(dev->configure(DeviceTime{0}, DeviceSettings{}));
  ASSERT_EQ(dev->activate(DeviceTime{0}), IoResult::kOk);
  const Cycles r = run_cycles(*dev, sim.cfg.model.rate_hz, 4.0, kRest);
  ASSERT_GE(r.first_hold, 0) << "the fault came back";
  EXPECT_GT(r.ok, 0) << "it ran before the fault";
  for (std::size_t k = static_cast<std::size_t>(r.first_hold); k < r.results.size(); ++k)
    EXPECT_TRUE(r.results[k] == IoResult::kHold || r.results[k] == IoResult::kMissed)
        << "latched: cycle " << k << " " << to_string(r.results[k]);
  EXPECT_EQ(r.fb.fault, FaultCode::kDriveFault);
  EXPECT_TRUE(r.fb.has(StatusBit::kFault));
  EXPECT_FALSE(r.fb.has(StatusBit::kEnabled));
  ASSERT_NE(r.fb.detail.state, nullptr);
  EXPECT_STREQ(r.fb.detail.state, "motor error");
  // A fault reset does not clear it while the gimbal still reports the failure.
  DeviceCommand c;
  c.control = bits(ControlBit::kEnable) | bits(ControlBit::kFaultReset);
  DeviceFeedback fb{};
  IoResult res = IoResult::kMissed;
  for (int k = 0; k < 50 && res == IoResult::kMissed; ++k) {
    res = dev->exchange(DeviceTime(std::chrono::milliseconds(4000 + 10 * k)), c, fb);
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_EQ(res, IoResult::kHold);
  EXPECT_EQ(fb.fault, FaultCode::kDriveFault);
}

TEST_P(MavlinkConformance, AGimbalThatStopsAnsweringIsLostAfterOneSecond) {
  SimGimbal sim(GetParam(), {"--stop-answering-at", "2"});
  auto dev = sim.device();
  ASSERT_TRUE(dev);
  ASSERT_TRUE(dev->configure(DeviceTime{0}, DeviceSettings{}));
  ASSERT_EQ(dev->activate(DeviceTime{0}), IoResult::kOk);
  const Cycles r = run_cycles(*dev, sim.cfg.model.rate_hz, 6.0, kRest);
  ASSERT_EQ(r.lost, 1) << "lost within the run";
  EXPECT_GT(r.ok, 0) << "it answered before";
  EXPECT_GT(r.missed, 0) << "missed cycles before the loss";
  EXPECT_GT(r.lost_s - r.last_ok_s, 1.0) << "not before a second without status";
  EXPECT_EQ(dev->lifecycle(), Lifecycle::kUnconfigured);
  dev.reset();  // a serial port is the host's alone: let go of it first
  // Connecting again says who did not answer.
  auto again = sim.device();
  auto info = again->configure(DeviceTime{0}, DeviceSettings{});
  ASSERT_FALSE(info);
  EXPECT_EQ(info.error().kind, ErrorKind::kUnreachable);
  EXPECT_NE(info.error().message.find("no GIMBAL_DEVICE_INFORMATION from system 1 component 154"), std::string::npos)
      << info.error().message;
}

TEST_P(MavlinkConformance, FeedbackIsCurrentAgainRightAfterTheHostStalls) {
  SimGimbal sim(GetParam());
  auto dev = sim.device();
  ASSERT_TRUE(dev);
  ASSERT_TRUE(dev->configure(DeviceTime{0}, DeviceSettings{}));
  ASSERT_EQ(dev->activate(DeviceTime{0}), IoResult::kOk);
  // Settle at rest, stall 300 ms (the gimbal's statuses queue up meanwhile: 30 at 100 Hz),
  // then turn the yaw at 20°/s: the feedback must be the gimbal's attitude of this cycle, not
  // one from the queue (300 ms old: 6° behind).
  Cycles r = run_cycles(*dev, sim.cfg.model.rate_hz, 1.0, kRest);
  ASSERT_GT(r.ok, 0);
  std::this_thread::sleep_for(300ms);
  const auto turn = [](double t) { return std::array<double, 3>{20.0 * std::max(0.0, t), 0.0, 0.0}; };
  r = run_cycles(*dev, sim.cfg.model.rate_hz, 1.5, turn, 0.5, 1.3);
  EXPECT_EQ(r.lost, 0);
  EXPECT_GT(r.ok, 0);
  // A cycle's motion is 0.2°; 1° leaves room for a stall of the test itself.
  EXPECT_LT(r.worst_error_deg, 1.0) << "a stale status from before the stall?";
}

TEST_P(MavlinkConformance, TheFeedbackShowsAStepWithinAFewCyclesAfterAPauseBeforeTheFirstCycle) {
  SimGimbal sim(GetParam());
  auto dev = sim.device();
  ASSERT_TRUE(dev);
  ASSERT_TRUE(dev->configure(DeviceTime{0}, DeviceSettings{}));
  ASSERT_EQ(dev->activate(DeviceTime{0}), IoResult::kOk);
  // A host pauses between connecting and its first cycle (`qservo run` plans the program
  // then): the stream, already at the control rate, queues ~25 statuses meanwhile. Then 30
  // cycles at rest and a 5° yaw step: the step must show in the feedback within a few cycles
  // that brought a status, not after the queue's length of stale ones. Counted in cycles that
  // brought a status (kOk), so a stalled machine (missed cycles) does not count against it.
  std::this_thread::sleep_for(250ms);
  constexpr int kStepAt = 30;
  constexpr double kMovedDeg = 0.01;  // 5 ms of the yaw's 720°/s² from rest; 10 mdeg-units of feedback
  const double period = 1.0 / sim.cfg.model.rate_hz;
  const auto start = Clock::now();
  int ok_after_step = 0;
  int moved_after = -1;  // kOk cycles after the step's cycle until the feedback moved
  for (int k = 0; k < kStepAt + 100 && moved_after < 0; ++k) {
    DeviceCommand c;
    c.control = bits(ControlBit::kEnable);
    c.heartbeat = static_cast<std::uint16_t>(k);
    c.position_rad[0] = k >= kStepAt ? 5.0 * kRadPerDeg : 0.0;
    DeviceFeedback fb{};
    const IoResult res = dev->exchange(DeviceTime(std::chrono::milliseconds(10 * k)), c, fb);
    ASSERT_NE(res, IoResult::kLost) << "cycle " << k;
    ASSERT_NE(res, IoResult::kHold) << "cycle " << k;
    if (res == IoResult::kOk) {
      const double yaw_deg = std::abs(fb.position_rad[0] * kDegPerRad);
      if (k < kStepAt) {
        ASSERT_LT(yaw_deg, kMovedDeg) << "at rest before the step: cycle " << k;
      } else if (k > kStepAt) {
        ++ok_after_step;
        if (yaw_deg > kMovedDeg) moved_after = ok_after_step;
      }
    }
    sleep_until(start + std::chrono::nanoseconds(static_cast<long long>((k + 1) * period * 1e9)));
  }
  ASSERT_GT(moved_after, 0) << "the step never showed in " << ok_after_step << " cycles";
  // UDP: the status of the next or second next cycle has the step (the newest status queued
  // is taken); 1 or 2 here, one more for a status the simulator had queued when it took the
  // setpoint. A pty adds 2 × 5 ms of 115200 baud for the setpoint and the status: 2 or 3 here,
  // one more likewise. The statuses queued during the pause, taken one a cycle, made it ~25.
  EXPECT_LE(moved_after, GetParam() == SimWire::kUdp ? 3 : 4)
      << "the feedback lags the gimbal by the statuses queued before the first cycle";
}

TEST_P(MavlinkConformance, ProbeSaysWhoTheGimbalIsAndWhereItPoints) {
  SimGimbal sim(GetParam());
  const auto r = run_process(std::string(QSERVO_CLI) + " probe --device " + sim.host_file.path());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("gimbal: system 1 component 154, vendor \"qservo\", model \"qservo-sim gimbal\""),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("pitch -90.0..45.0 deg"), std::string::npos) << "MAVLink's pitch limits\n" << r.output;
  EXPECT_NE(r.output.find("joint pitch = gimbal pitch (opposite sign)"), std::string::npos) << r.output;
  EXPECT_TRUE(std::regex_search(r.output, std::regex("attitude as joints: yaw -?0\\.000 deg, roll -?0\\.000 deg, "
                                                     "pitch -?0\\.000 deg")))
      << r.output;
}

INSTANTIATE_TEST_SUITE_P(Wires, MavlinkConformance, ::testing::Values(SimWire::kUdp, SimWire::kPty),
                         [](const ::testing::TestParamInfo<SimWire>& p) {
                           return std::string(p.param == SimWire::kUdp ? "Udp" : "Pty");
                         });

}  // namespace
}  // namespace qservo::test
