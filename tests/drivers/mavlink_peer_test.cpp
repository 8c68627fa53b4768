// drivers::MavlinkGimbalDevice against an independent MAVLink implementation: a gimbal device
// written on node-mavlink (tests/mavlink/gimbal_peer.js, the npm package pinned by
// tests/mavlink/package-lock.json) as a real process on loopback UDP. node-mavlink splits,
// checks (its own CRC_EXTRA table) and decodes every frame qservo's driver sends and encodes
// everything the driver reads, so a field order, an id, a CRC_EXTRA or a frame convention
// that qservo's codec shares with its own simulator but not with MAVLink shows here.
// The device file is the shipped config/devices/gimbal3_mavlink.yaml pointed at the peer.
// Skipped (with the command that installs it) when node or node-mavlink is missing. Real time
// on a machine that stalls up to ~120 ms: misses are counted, never a latency asserted.
#include <gtest/gtest.h>
#include <signal.h>
#include <time.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "qservo/base/units.hpp"
#include "qservo/config/device_file.hpp"
#include "qservo/drivers/mavlink_gimbal_device.hpp"
#include "support/child_process.hpp"
#include "support/temp_file.hpp"

namespace qservo::test {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using Json = nlohmann::json;

const std::string kPeerDir = std::string(QSERVO_TEST_SOURCE_DIR) + "/mavlink";
const std::string kInstall = "cd tests/mavlink && npm ci   (or bash .ci/deps)";

std::string find_node() {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin:/usr/local/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':'))
    for (const char* name : {"node", "nodejs"}) {
      const std::string p = dir + "/" + name;
      if (!dir.empty() && access(p.c_str(), X_OK) == 0) return p;
    }
  return {};
}

// Why the peer cannot run here (the test skips, saying how to install it), or "".
std::string missing(const std::string& node) {
  if (node.empty()) return "node is not installed (Debian: apt-get install nodejs npm), then " + kInstall;
  if (!std::filesystem::exists(kPeerDir + "/node_modules/node-mavlink/package.json"))
    return "node-mavlink is not installed: " + kInstall;
  return {};
}

// The node-mavlink gimbal as a child process; its log of decoded messages in a file.
class NodePeer {
 public:
  NodePeer(const std::string& node, std::vector<std::string> extra = {})
      : log_("", "peer.jsonl"), err_("", "peer.err") {
    std::vector<std::string> argv = {node, kPeerDir + "/gimbal_peer.js", "--port", "0", "--log", log_.path()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    process_ = std::make_unique<ChildProcess>(argv, err_.path());
    const auto line = process_->wait_for("listening on", 20s);
    std::smatch m;
    if (line && std::regex_search(*line, m, std::regex("127\\.0\\.0\\.1:([0-9]+)")))
      port_ = static_cast<std::uint16_t>(std::stoi(m[1]));
    if (port_ == 0) ADD_FAILURE() << "gimbal_peer.js did not start; its stderr: " << slurp(err_.path());
  }
  ~NodePeer() { (void)process_->stop(SIGTERM, 5s); }
  [[nodiscard]] std::uint16_t port() const { return port_; }

  /// Every line the peer logged so far, parsed.
  [[nodiscard]] std::vector<Json> messages() const {
    std::vector<Json> out;
    std::ifstream in(log_.path());
    std::string line;
    while (std::getline(in, line))
      if (!line.empty()) out.push_back(Json::parse(line));
    return out;
  }
  [[nodiscard]] std::vector<Json> named(const std::string& msg) const {
    std::vector<Json> out;
    for (auto& m : messages())
      if (m.value("msg", "") == msg) out.push_back(m);
    return out;
  }
  [[nodiscard]] std::string stderr_text() const { return slurp(err_.path()); }

  static std::string slurp(const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

 private:
  TempFile log_;
  TempFile err_;
  std::unique_ptr<ChildProcess> process_;
  std::uint16_t port_ = 0;
};

// config/devices/gimbal3_mavlink.yaml with its gimbal address replaced by the peer's.
host::DeviceConfig example_for(std::uint16_t port) {
  std::string text = NodePeer::slurp(std::string(QSERVO_CONFIG_DIR) + "/devices/gimbal3_mavlink.yaml");
  const std::string from = "udp: \"127.0.0.1:14560\"";
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "the shipped example's udp line";
  if (at != std::string::npos) text.replace(at, from.size(), "udp: \"127.0.0.1:" + std::to_string(port) + "\"");
  auto cfg = host::parse_device_text(text, "gimbal3_mavlink.yaml");
  EXPECT_TRUE(cfg) << cfg.error().what();
  return cfg ? *cfg : host::DeviceConfig{};
}

std::unique_ptr<drivers::MavlinkGimbalDevice> device_for(const host::DeviceConfig& cfg) {
  EXPECT_TRUE(cfg.mavlink.has_value()) << "the example has a mavlink: section";
  auto d =
      drivers::MavlinkGimbalDevice::create(cfg.model, cfg.transport, cfg.mavlink.value_or(mavlink::GimbalSettings{}));
  EXPECT_TRUE(d) << d.error().what();
  return d ? std::move(*d) : nullptr;
}

void sleep_until(Clock::time_point t) {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
  const timespec ts{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

// Joint setpoint [deg] and velocity [deg/s] at time t [s].
struct Setpoint {
  std::array<double, 3> pos_deg{};
  std::array<double, 3> vel_dps{};
};

struct Cycles {
  int ok = 0, missed = 0, hold = 0, lost = 0;
  int first_hold = -1;      // the cycle of the first kHold
  int exchanges = 0;        // exchanges made
  double last_ok_s = -1.0;  // the device time of the last kOk [s]
  double lost_s = -1.0;     // the device time of kLost [s]
  std::vector<IoResult> results;
  DeviceFeedback fb{};
};

// Cycles at the file's rate for `seconds` (stopping at kLost), enabled unless `enable` is false.
Cycles run_cycles(drivers::MavlinkGimbalDevice& dev, double rate_hz, double seconds,
                  const std::function<Setpoint(double)>& target, bool enable = true) {
  Cycles r;
  const auto period = std::chrono::nanoseconds(static_cast<long long>(1e9 / rate_hz));
  const auto start = Clock::now();
  for (int k = 0; k < static_cast<int>(seconds * rate_hz); ++k) {
    const double t = k / rate_hz;
    const Setpoint s = target(t);
    DeviceCommand c;
    c.control = enable ? bits(ControlBit::kEnable) : 0;
    c.heartbeat = static_cast<std::uint16_t>(k);
    for (std::size_t i = 0; i < 3; ++i) {
      c.position_rad[i] = s.pos_deg[i] * kRadPerDeg;
      c.velocity_rad_s[i] = s.vel_dps[i] * kRadPerDeg;
    }
    const IoResult res = dev.exchange(DeviceTime(std::chrono::nanoseconds(static_cast<long long>(t * 1e9))), c, r.fb);
    ++r.exchanges;
    r.results.push_back(res);
    switch (res) {
      case IoResult::kOk:
        ++r.ok;
        r.last_ok_s = t;
        break;
      case IoResult::kMissed: ++r.missed; break;
      case IoResult::kHold:
        if (r.first_hold < 0) r.first_hold = k;
        ++r.hold;
        break;
      default:
        ++r.lost;
        r.lost_s = t;
        return r;
    }
    sleep_until(start + (k + 1) * period);
  }
  return r;
}

double norm4(const Json& q) {
  double s = 0.0;
  for (const auto& x : q) s += x.get<double>() * x.get<double>();
  return std::sqrt(s);
}

TEST(MavlinkPeer, HeartbeatAndRequestsArriveAsNodeMavlinkDecodesThem) {
  const std::string node = find_node();
  if (const std::string why = missing(node); !why.empty()) GTEST_SKIP() << why;
  NodePeer peer(node);
  ASSERT_NE(peer.port(), 0);
  const host::DeviceConfig cfg = example_for(peer.port());
  auto dev = device_for(cfg);
  ASSERT_TRUE(dev);
  auto info = dev->configure(DeviceTime{0}, DeviceSettings{});
  ASSERT_TRUE(info) << info.error().what() << "\npeer stderr: " << peer.stderr_text();
  EXPECT_EQ(info->axis_count, 3u);
  ASSERT_EQ(dev->activate(DeviceTime{0}), IoResult::kOk);
  const Cycles r = run_cycles(*dev, cfg.model.rate_hz, 2.5, [](double) { return Setpoint{}; });
  EXPECT_GT(r.ok, 0);
  EXPECT_EQ(r.lost, 0);
  EXPECT_EQ(r.hold, 0);

  const auto all = peer.messages();
  ASSERT_FALSE(all.empty());
  for (const auto& m : all) {
    // node-mavlink checked each frame's CRC with its own CRC_EXTRA and knew every message.
    EXPECT_FALSE(m.contains("event")) << m.dump();
    EXPECT_EQ(m.value("magic", 0), 0xFD) << "MAVLink 2: " << m.dump();
    EXPECT_EQ(m.value("sysid", 0), 1) << m.dump();
    EXPECT_EQ(m.value("compid", 0), 191) << m.dump();
  }
  // The manager speaks first (a UDP gimbal learns its address from it), then asks.
  EXPECT_EQ(all.front().value("msg", ""), "HEARTBEAT") << all.front().dump();

  const auto heartbeats = peer.named("HEARTBEAT");
  ASSERT_GE(heartbeats.size(), 2u) << "HEARTBEAT at 1 Hz over about 3 s";
  for (const auto& hb : heartbeats) {
    const Json& f = hb["fields"];
    EXPECT_EQ(f["type"], 18) << "MAV_TYPE_ONBOARD_CONTROLLER";
    EXPECT_EQ(f["autopilot"], 8) << "MAV_AUTOPILOT_INVALID";
    EXPECT_EQ(f["mavlink_version"], 3);
  }
  const auto commands = peer.named("COMMAND_LONG");
  bool info_asked = false, interval_asked = false;
  for (const auto& c : commands) {
    const Json& f = c["fields"];
    EXPECT_EQ(f["target_system"], 1);
    EXPECT_EQ(f["target_component"], 154);
    if (f["command"] == 512 && f["param1"] == 283) info_asked = true;  // REQUEST_MESSAGE GIMBAL_DEVICE_INFORMATION
    if (f["command"] == 511 && f["param1"] == 285) {                   // SET_MESSAGE_INTERVAL ATTITUDE_STATUS
      interval_asked = true;
      EXPECT_EQ(f["param2"], 10000) << "the interval in µs at the file's 100 Hz";
    }
  }
  EXPECT_TRUE(info_asked);
  EXPECT_TRUE(interval_asked);

  const auto sets = peer.named("GIMBAL_DEVICE_SET_ATTITUDE");
  EXPECT_GE(sets.size(), static_cast<std::size_t>(r.ok)) << "one per enabled exchange";
  EXPECT_LE(sets.size(), static_cast<std::size_t>(r.exchanges));
  for (const auto& s : sets) {
    const Json& f = s["fields"];
    EXPECT_EQ(f["target_system"], 1);
    EXPECT_EQ(f["target_component"], 154);
    EXPECT_EQ(f["flags"], 4 | 8 | 32) << "ROLL_LOCK | PITCH_LOCK | YAW_IN_VEHICLE_FRAME";
    EXPECT_NEAR(norm4(f["q"]), 1.0, 1e-6);
    EXPECT_EQ(s["len"], 32) << "the non-zero ids end the payload: nothing to truncate";
  }
  EXPECT_EQ(dev->parse_counts().bad_checksum, 0u) << "what node-mavlink encoded, qservo's parser took";
  EXPECT_EQ(dev->parse_counts().unknown, 0u);
}

TEST(MavlinkPeer, APitchUpSetpointArrivesAsPositiveMavlinkPitch) {
  const std::string node = find_node();
  if (const std::string why = missing(node); !why.empty()) GTEST_SKIP() << why;
  NodePeer peer(node);
  ASSERT_NE(peer.port(), 0);
  const host::DeviceConfig cfg = example_for(peer.port());
  auto dev = device_for(cfg);
  ASSERT_TRUE(dev);
  ASSERT_TRUE(dev->configure(DeviceTime{0}, DeviceSettings{}));
  ASSERT_EQ(dev->activate(DeviceTime{0}), IoResult::kOk);
  // The camera 20° up (qservo's pitch joint -20°: positive points down), still turning up at
  // 10°/s; yaw and roll at zero.
  Setpoint up;
  up.pos_deg = {0.0, 0.0, -20.0};
  up.vel_dps = {0.0, 0.0, -10.0};
  Cycles r = run_cycles(*dev, cfg.model.rate_hz, 1.0, [&](double) { return up; });
  EXPECT_GT(r.ok, 0);
  auto sets = peer.named("GIMBAL_DEVICE_SET_ATTITUDE");
  ASSERT_FALSE(sets.empty());
  {
    const Json& last = sets.back();
    const Json& q = last["fields"]["q"];
    // A pure rotation about FRD y by +20°: (cos 10°, 0, sin 10°, 0).
    EXPECT_NEAR(q[0].get<double>(), std::cos(10.0 * kRadPerDeg), 1e-6);
    EXPECT_NEAR(q[1].get<double>(), 0.0, 1e-6);
    EXPECT_NEAR(q[2].get<double>(), std::sin(10.0 * kRadPerDeg), 1e-6) << "positive: MAVLink pitch up";
    EXPECT_NEAR(q[3].get<double>(), 0.0, 1e-6);
    EXPECT_NEAR(last["euler_deg"]["pitch"].get<double>(), 20.0, 1e-4);
    EXPECT_NEAR(last["euler_deg"]["roll"].get<double>(), 0.0, 1e-4);
    EXPECT_NEAR(last["euler_deg"]["yaw"].get<double>(), 0.0, 1e-4);
    // Turning up: positive angular velocity about FRD y (rad/s).
    EXPECT_NEAR(last["fields"]["angular_velocity_y"].get<double>(), 10.0 * kRadPerDeg, 1e-6);
    EXPECT_NEAR(last["fields"]["angular_velocity_x"].get<double>(), 0.0, 1e-6);
    EXPECT_NEAR(last["fields"]["angular_velocity_z"].get<double>(), 0.0, 1e-6);
  }
  // The peer follows at once and reports what it was sent: back as the same joints and rates.
  // The driver carries a status to now along the gimbal's own rate, for at most 50 ms of age,
  // so the pitch joint reads -20° moved on by -10°/s over the status's age: a host that read
  // the status a little after it arrived sees a few thousandths of a degree past -20°.
  const double pitch_deg = r.fb.position_rad[2] * kDegPerRad;
  EXPECT_LE(pitch_deg, -20.0 + 1e-3) << "carried along the rate, never against it";
  EXPECT_GE(pitch_deg, -20.0 - 10.0 * drivers::kMaxExtrapolation_s - 1e-3) << "carried for 50 ms of age at most";
  EXPECT_NEAR(r.fb.velocity_rad_s[2] * kDegPerRad, -10.0, 1e-3);

  // Then yaw 30° left (qservo's yaw joint +30°) as well: MAVLink yaw -30° (positive right).
  Setpoint left;
  left.pos_deg = {30.0, 0.0, -20.0};
  r = run_cycles(*dev, cfg.model.rate_hz, 1.0, [&](double) { return left; });
  EXPECT_GT(r.ok, 0);
  sets = peer.named("GIMBAL_DEVICE_SET_ATTITUDE");
  const Json& last = sets.back();
  EXPECT_NEAR(last["euler_deg"]["yaw"].get<double>(), -30.0, 1e-4);
  EXPECT_NEAR(last["euler_deg"]["pitch"].get<double>(), 20.0, 1e-4);
  EXPECT_NEAR(last["euler_deg"]["roll"].get<double>(), 0.0, 1e-4);
  EXPECT_NEAR(r.fb.position_rad[0] * kDegPerRad, 30.0, 1e-3);
  EXPECT_NEAR(r.fb.position_rad[2] * kDegPerRad, -20.0, 1e-3);
  EXPECT_TRUE(r.fb.has(StatusBit::kEnabled));
}

// The attitude the peer encodes (MAVLink's roll, pitch, yaw) comes back as qservo's joints.
struct Held {
  const char* euler;                 // --hold-euler-deg R,P,Y (FRD: pitch up, yaw right positive)
  std::array<double, 3> joints_deg;  // yaw, roll, pitch as qservo's gimbal3 has them
};

TEST(MavlinkPeer, TheStatusThePeerSendsComesBackAsTheJointsItEncodes) {
  const std::string node = find_node();
  if (const std::string why = missing(node); !why.empty()) GTEST_SKIP() << why;
  for (const Held h :
       {Held{"0,15,30", {-30.0, 0.0, -15.0}}, Held{"10,0,0", {0.0, 10.0, 0.0}}, Held{"0,-60,-90", {90.0, 0.0, 60.0}}}) {
    SCOPED_TRACE(std::string("--hold-euler-deg ") + h.euler);
    NodePeer peer(node, {"--hold-euler-deg", h.euler});
    ASSERT_NE(peer.port(), 0);
    const host::DeviceConfig cfg = example_for(peer.port());
    auto dev = device_for(cfg);
    ASSERT_TRUE(dev);
    ASSERT_TRUE(dev->configure(DeviceTime{0}, DeviceSettings{}));
    ASSERT_EQ(dev->activate(DeviceTime{0}), IoResult::kOk);
    // Disabled: no setpoint goes out, the status still comes back.
    const Cycles r = run_cycles(
        *dev, cfg.model.rate_hz, 0.5, [](double) { return Setpoint{}; }, false);
    EXPECT_GT(r.ok, 0);
    for (std::size_t i = 0; i < 3; ++i)
      EXPECT_NEAR(r.fb.position_rad[i] * kDegPerRad, h.joints_deg[i], 1e-3) << cfg.model.axes[i].name;
    EXPECT_FALSE(r.fb.has(StatusBit::kEnabled));
    EXPECT_FALSE(r.fb.has(StatusBit::kFault));
    EXPECT_TRUE(peer.named("GIMBAL_DEVICE_SET_ATTITUDE").empty()) << "nothing moves it while disabled";
  }
}

TEST(MavlinkPeer, AFailureFlagThePeerSetsIsAFaultThatHolds) {
  const std::string node = find_node();
  if (const std::string why = missing(node); !why.empty()) GTEST_SKIP() << why;
  // MOTOR_ERROR (32) half a second after the first setpoint.
  NodePeer peer(node, {"--failure-flags", "32", "--failure-after-s", "0.5"});
  ASSERT_NE(peer.port(), 0);
  const host::DeviceConfig cfg = example_for(peer.port());
  auto dev = device_for(cfg);
  ASSERT_TRUE(dev);
  ASSERT_TRUE(dev->configure(DeviceTime{0}, DeviceSettings{}));
  ASSERT_EQ(dev->activate(DeviceTime{0}), IoResult::kOk);
  const Cycles r = run_cycles(*dev, cfg.model.rate_hz, 2.0, [](double) { return Setpoint{}; });
  ASSERT_GE(r.first_hold, 0) << "the failure was reported";
  EXPECT_GT(r.first_hold, 0) << "not before the flag was set";
  for (std::size_t k = static_cast<std::size_t>(r.first_hold); k < r.results.size(); ++k)
    EXPECT_TRUE(r.results[k] == IoResult::kHold || r.results[k] == IoResult::kMissed)
        << "latched: cycle " << k << " " << to_string(r.results[k]);
  EXPECT_EQ(r.fb.fault, FaultCode::kDriveFault);
  EXPECT_TRUE(r.fb.has(StatusBit::kFault));
  EXPECT_FALSE(r.fb.has(StatusBit::kEnabled));
  ASSERT_NE(r.fb.detail.state, nullptr);
  EXPECT_STREQ(r.fb.detail.state, "motor error");
  EXPECT_EQ(r.fb.detail.code, 32u);
  // The stream of setpoints stopped with the fault: one per exchange up to the one that read it.
  EXPECT_EQ(peer.named("GIMBAL_DEVICE_SET_ATTITUDE").size(), static_cast<std::size_t>(r.first_hold + 1));
}

TEST(MavlinkPeer, APeerThatFallsSilentIsLostAfterOneSecond) {
  const std::string node = find_node();
  if (const std::string why = missing(node); !why.empty()) GTEST_SKIP() << why;
  NodePeer peer(node, {"--silent-after-s", "0.5"});
  ASSERT_NE(peer.port(), 0);
  const host::DeviceConfig cfg = example_for(peer.port());
  auto dev = device_for(cfg);
  ASSERT_TRUE(dev);
  ASSERT_TRUE(dev->configure(DeviceTime{0}, DeviceSettings{}));
  ASSERT_EQ(dev->activate(DeviceTime{0}), IoResult::kOk);
  const Cycles r = run_cycles(*dev, cfg.model.rate_hz, 5.0, [](double) { return Setpoint{}; });
  ASSERT_EQ(r.lost, 1) << "lost within the run";
  EXPECT_GT(r.ok, 0);
  EXPECT_GT(r.missed, 0) << "missed cycles first";
  EXPECT_GT(r.lost_s - r.last_ok_s, 1.0) << "not before a second without status";
  EXPECT_EQ(dev->lifecycle(), Lifecycle::kUnconfigured);
}

}  // namespace
}  // namespace qservo::test
