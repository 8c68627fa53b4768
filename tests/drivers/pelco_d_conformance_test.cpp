// drivers::PelcoDDevice over real wires: against a sim::ByteServer in this process (the wire
// frames recorded, for the signs), and against a qservo-sim process on a pty serving the
// device file (the shipped example pointed at the simulator): contact, following a target
// stream, a head that stops answering, `qservo probe`, a busy port. Real-time rigs on a machine
// that stalls up to ~120 ms: they bound what matters and never assert a latency.
#include <gtest/gtest.h>
#include <time.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <functional>
#include <mutex>
#include <numbers>
#include <sstream>
#include <thread>

#include "qservo/base/units.hpp"
#include "qservo/config/device_file.hpp"
#include "qservo/drivers/pelco_d_device.hpp"
#include "qservo/sim/byte_server.hpp"
#include "qservo/sim/pelco_d_head.hpp"
#include "support/process.hpp"
#include "support/sim_peer.hpp"
#include "support/temp_file.hpp"

namespace qservo::test {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using pelco_d::Axis;

// config/devices/pan_tilt_pelco_d.yaml with its serial device replaced by `link`.
std::string example_text(const std::string& link) {
  std::ifstream in(std::string(QSERVO_CONFIG_DIR) + "/devices/pan_tilt_pelco_d.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::string from = "/dev/ttyUSB0";
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos);
  if (at != std::string::npos) text.replace(at, from.size(), link);
  return text;
}

host::DeviceConfig config_for(const std::string& link) {
  auto cfg = host::parse_device_text(example_text(link), "pan_tilt_pelco_d.yaml");
  EXPECT_TRUE(cfg) << cfg.error().what();
  return *cfg;
}

std::unique_ptr<drivers::PelcoDDevice> device_for(const host::DeviceConfig& cfg) {
  auto d = drivers::PelcoDDevice::create(cfg.model, cfg.transport, *cfg.pelco_d);
  EXPECT_TRUE(d) << d.error().what();
  return d ? std::move(*d) : nullptr;
}

void sleep_until(Clock::time_point t) {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
  const timespec ts{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
}

// The head, with every frame it receives recorded (parsed independently of it).
class RecordingHead final : public sim::ByteDevice {
 public:
  RecordingHead(std::unique_ptr<sim::PelcoDHead> head, std::shared_ptr<std::mutex> m,
                std::shared_ptr<std::vector<pelco_d::Frame>> log)
      : head_(std::move(head)), mutex_(std::move(m)), log_(std::move(log)) {}
  void receive(DeviceTime t, std::span<const std::uint8_t> in, sim::ByteReplies& out) override {
    std::span<const std::uint8_t> rest = in;
    pelco_d::Frame f;
    while (!rest.empty()) {
      rest = rest.subspan(parser_.feed(rest));
      while (parser_.next(f) == pelco_d::Parsed::kFrame) {
        std::lock_guard lock(*mutex_);
        log_->push_back(f);
      }
    }
    head_->receive(t, in, out);
  }
  void advance(DeviceTime t, sim::ByteReplies& out) override { head_->advance(t, out); }
  void report() override { head_->report(); }
  [[nodiscard]] DeviceFeedback feedback() const noexcept override { return head_->feedback(); }
  [[nodiscard]] const char* describe() const noexcept override { return head_->describe(); }

 private:
  std::unique_ptr<sim::PelcoDHead> head_;
  std::shared_ptr<std::mutex> mutex_;
  std::shared_ptr<std::vector<pelco_d::Frame>> log_;
  pelco_d::Parser parser_;
};

// A ByteServer with the recording head on a thread of this test.
class InProcessHead {
 public:
  InProcessHead(const host::DeviceConfig& cfg, const std::string& link, bool wire_timing = true) {
    auto head = sim::PelcoDHead::create(cfg.model, cfg.sim, cfg.transport.address, *cfg.pelco_d, sim::FaultPlan{});
    EXPECT_TRUE(head) << head.error().what();
    sim::ByteServerOptions opt;
    opt.link = link;
    opt.baud = cfg.transport.baud;
    opt.wire_timing = wire_timing;
    auto server = sim::ByteServer::create(std::make_unique<RecordingHead>(std::move(*head), mutex_, log_), opt);
    EXPECT_TRUE(server) << server.error().what();
    server_ = std::move(*server);
    thread_ = std::thread([this] { server_->serve(stop_); });
  }
  ~InProcessHead() {
    stop_ = true;
    thread_.join();
  }
  std::vector<pelco_d::Frame> frames() const {
    std::lock_guard lock(*mutex_);
    return *log_;
  }
  sim::ByteServer& server() { return *server_; }

 private:
  std::shared_ptr<std::mutex> mutex_ = std::make_shared<std::mutex>();
  std::shared_ptr<std::vector<pelco_d::Frame>> log_ = std::make_shared<std::vector<pelco_d::Frame>>();
  std::unique_ptr<sim::ByteServer> server_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// Runs `seconds` of cycles at the file's rate with `target(t)` as the command; counts results.
struct CycleRun {
  int ok = 0;
  int missed = 0;
  int lost = 0;
  int longest_missed_streak = 0;
  int final_missed_streak = 0;
  double worst_error_deg = 0.0;  // |feedback - the previous cycle's target|, fresh axis only
};
CycleRun run_cycles(drivers::PelcoDDevice& dev, double rate_hz, double seconds,
                    const std::function<std::array<double, 2>(double)>& target, DeviceFeedback& fb,
                    double settle_s = 1e9) {
  CycleRun r;
  const double period = 1.0 / rate_hz;
  auto next = Clock::now();
  std::array<double, 2> previous{};
  int streak = 0;
  for (int k = 0; k < static_cast<int>(seconds / period); ++k) {
    const double t = k * period;
    const auto goal = target(t);
    DeviceCommand cmd;
    cmd.control = bits(ControlBit::kEnable);
    cmd.heartbeat = static_cast<std::uint16_t>(k);
    for (std::size_t i = 0; i < 2; ++i) cmd.position_rad[i] = goal[i] * kRadPerDeg;
    const IoResult res = dev.exchange(DeviceTime(std::chrono::nanoseconds(static_cast<long long>(t * 1e9))), cmd, fb);
    if (res == IoResult::kOk) {
      ++r.ok;
      streak = 0;
      if (t > settle_s) {
        const std::size_t fresh = static_cast<std::size_t>(k % 2);  // pan is queried first
        r.worst_error_deg =
            std::max(r.worst_error_deg, std::abs(fb.position_rad[fresh] * kDegPerRad - previous[fresh]));
      }
    } else if (res == IoResult::kMissed) {
      ++r.missed;
      r.longest_missed_streak = std::max(r.longest_missed_streak, ++streak);
    } else {
      ++r.lost;
    }
    previous = goal;
    next += std::chrono::nanoseconds(static_cast<long long>(period * 1e9));
    sleep_until(next);
  }
  r.final_missed_streak = streak;
  return r;
}

TEST(PelcoDDriver, AProgramThatPointsUpReachesTheHeadAsTiltUp) {
  TempFile dir("", "unused");
  const std::string link = dir.dir() + "/ttyPELCO";
  const host::DeviceConfig cfg = config_for(link);
  ASSERT_EQ(cfg.pelco_d->tilt_positive, pelco_d::TiltPositive::kUp) << "the shipped example";
  ASSERT_EQ(cfg.pelco_d->pan_positive, pelco_d::PanPositive::kRight) << "the shipped example";
  InProcessHead head(cfg, link);
  auto dev = device_for(cfg);
  ASSERT_TRUE(dev);
  auto info = dev->configure(DeviceTime{0}, DeviceSettings{});
  ASSERT_TRUE(info) << info.error().what();
  EXPECT_EQ(info->axis_count, 2u);
  ASSERT_EQ(dev->activate(DeviceTime{0}), IoResult::kOk);
  // Positive elevation: qservo's tilt is positive down, so pointing 20° up is tilt -20°; pan
  // +15° turns left.
  DeviceFeedback fb;
  const CycleRun r = run_cycles(
      *dev, cfg.model.rate_hz, 3.0,
      [](double) {
        return std::array<double, 2>{15.0, -20.0};
      },
      fb);
  EXPECT_GT(r.ok, 0);
  bool tilt_seen = false;
  bool pan_seen = false;
  for (const auto& f : head.frames()) {
    const auto m = pelco_d::classify(f);
    if (m.kind != pelco_d::Kind::kSetPosition) continue;
    if (m.axis == Axis::kTilt) {
      EXPECT_EQ(f.value(), 2000) << "20.00° up on a tilt_positive: up head";
      tilt_seen = true;
    } else {
      EXPECT_EQ(f.value(), 36000 - 1500) << "15° left on a pan_positive: right head";
      pan_seen = true;
    }
  }
  EXPECT_TRUE(tilt_seen);
  EXPECT_TRUE(pan_seen);
  EXPECT_NEAR(head.server().feedback().position_rad[1] * kDegPerRad, -20.0, 0.05);
  EXPECT_NEAR(fb.position_rad[1] * kDegPerRad, -20.0, 0.05);
  EXPECT_NEAR(fb.position_rad[0] * kDegPerRad, 15.0, 0.05);
  EXPECT_TRUE(fb.has(StatusBit::kEnabled));
}

TEST(PelcoDDriver, NeverSendsATargetOutsideTheTravelOrNotFinite) {
  TempFile dir("", "unused");
  const std::string link = dir.dir() + "/ttyPELCO";
  const host::DeviceConfig cfg = config_for(link);
  InProcessHead head(cfg, link, false);
  auto dev = device_for(cfg);
  ASSERT_TRUE(dev->configure(DeviceTime{0}, DeviceSettings{}));
  ASSERT_EQ(dev->activate(DeviceTime{0}), IoResult::kOk);
  DeviceCommand cmd;
  cmd.control = bits(ControlBit::kEnable);
  cmd.position_rad[1] = cfg.model.axes[1].max_rad + 0.1;
  DeviceFeedback fb;
  for (int k = 0; k < 4; ++k) (void)dev->exchange(DeviceTime{k * 50000000LL}, cmd, fb);
  cmd.position_rad[1] = std::nan("");
  for (int k = 4; k < 8; ++k) (void)dev->exchange(DeviceTime{k * 50000000LL}, cmd, fb);
  const auto frames = head.frames();
  for (const auto& f : frames) EXPECT_NE(pelco_d::classify(f).kind, pelco_d::Kind::kSetPosition);
  EXPECT_GE(frames.size(), 8u) << "the queries still went out";
}

TEST(PelcoDDriver, DisabledSendsNoTargets) {
  TempFile dir("", "unused");
  const std::string link = dir.dir() + "/ttyPELCO";
  const host::DeviceConfig cfg = config_for(link);
  InProcessHead head(cfg, link, false);
  auto dev = device_for(cfg);
  ASSERT_TRUE(dev->configure(DeviceTime{0}, DeviceSettings{}));
  ASSERT_EQ(dev->activate(DeviceTime{0}), IoResult::kOk);
  DeviceCommand cmd;  // enable low
  cmd.position_rad[0] = 0.2;
  DeviceFeedback fb;
  int ok = 0;
  for (int k = 0; k < 6; ++k) ok += dev->exchange(DeviceTime{k * 50000000LL}, cmd, fb) == IoResult::kOk;
  EXPECT_GT(ok, 0);
  EXPECT_FALSE(fb.has(StatusBit::kEnabled));
  for (const auto& f : head.frames()) EXPECT_NE(pelco_d::classify(f).kind, pelco_d::Kind::kSetPosition);
}

// qservo-sim serving the shipped example on a pty, and the device file pointed at it.
struct SimHead {
  explicit SimHead(std::vector<std::string> extra = {})
      : file(example_text("/dev/null"), "pan_tilt_pelco_d.yaml"),
        peer(SimWire::kPty, file.path(), std::move(extra)),
        host_file(example_text(peer.link()), "host.yaml"),
        cfg(config_for(peer.link())) {}
  TempFile file;
  SimPeer peer;
  TempFile host_file;
  host::DeviceConfig cfg;
};

TEST(PelcoDConformance, FollowsATargetStreamOverQservoSim) {
  SimHead sim;
  auto dev = device_for(sim.cfg);
  ASSERT_TRUE(dev);
  auto info = dev->configure(DeviceTime{0}, DeviceSettings{});
  ASSERT_TRUE(info) << info.error().what();
  ASSERT_EQ(dev->activate(DeviceTime{0}), IoResult::kOk);
  // A slow figure within the limits and well under the head's speed: 10°/s peak on pan.
  const auto figure = [](double t) {
    const double w = 2.0 * std::numbers::pi * 0.16;
    return std::array<double, 2>{10.0 * std::sin(w * t), -10.0 + 8.0 * std::sin(w * t)};
  };
  DeviceFeedback fb;
  const CycleRun r = run_cycles(*dev, sim.cfg.model.rate_hz, 6.0, figure, fb, 1.0);
  EXPECT_GT(r.ok, r.missed * 4) << r.missed << " missed";
  EXPECT_EQ(r.lost, 0);
  // The head lags its target by about a cycle and the answer's age: at 10°/s and 20 Hz, half
  // a degree; 3° leaves room for a stalled host.
  EXPECT_LT(r.worst_error_deg, 3.0);
  EXPECT_TRUE(fb.has(StatusBit::kEnabled));
  EXPECT_EQ(dev->deactivate(DeviceTime{0}), IoResult::kOk);
}

TEST(PelcoDConformance, AHeadThatStopsAnsweringIsMissedThenUnreachable) {
  SimHead sim({"--stop-answering-at", "2"});
  auto dev = device_for(sim.cfg);
  ASSERT_TRUE(dev);
  ASSERT_TRUE(dev->configure(DeviceTime{0}, DeviceSettings{}));
  ASSERT_EQ(dev->activate(DeviceTime{0}), IoResult::kOk);
  DeviceFeedback fb;
  const CycleRun r = run_cycles(
      *dev, sim.cfg.model.rate_hz, 4.0,
      [](double) {
        return std::array<double, 2>{0.0, 0.0};
      },
      fb);
  EXPECT_GT(r.ok, 0) << "it answered before";
  EXPECT_GE(r.final_missed_streak, 10) << "every cycle missed once it stopped (the loop declares the loss)";
  EXPECT_EQ(r.lost, 0) << "silence is not a broken line";
  EXPECT_GT(dev->link_counters().count(LinkOutcome::kTimeout), 10u);
  // The port is opened exclusively: the first driver lets go of it before the second contacts
  // the head (else the second would hear "in use by another process", not the head's silence).
  dev.reset();
  auto again = device_for(sim.cfg);
  auto info = again->configure(DeviceTime{0}, DeviceSettings{});
  ASSERT_FALSE(info);
  EXPECT_EQ(info.error().kind, ErrorKind::kUnreachable);
  EXPECT_NE(info.error().message.find("no answer from the Pelco-D head at address 1"), std::string::npos)
      << info.error().message;
}

TEST(PelcoDConformance, ProbeShowsAddressAndPositionsWithoutMoving) {
  SimHead sim;
  const auto r = run_process(std::string(QSERVO_CLI) + " probe --device " + sim.host_file.path());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("pelco_d " + sim.peer.link() + " 9600 8N1, address 1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("head: Pelco-D, address 1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("pan (pan): head 0.00 deg (wire 0; pan_positive right"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("= joint 0.00 deg"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("tilt (tilt): head 0.00 deg (wire 0; tilt_positive up"), std::string::npos) << r.output;
}

TEST(PelcoDConformance, ProbeOfASilentHeadSaysUnreachable) {
  SimHead sim({"--stop-answering-at", "0"});
  const auto r = run_process(std::string(QSERVO_CLI) + " probe --device " + sim.host_file.path());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("no answer from the Pelco-D head at address 1"), std::string::npos) << r.output;
}

TEST(PelcoDConformance, ASecondHostOnThePortIsRefused) {
  SimHead sim;
  auto first = device_for(sim.cfg);
  ASSERT_TRUE(first->configure(DeviceTime{0}, DeviceSettings{}));
  auto second = device_for(sim.cfg);
  auto info = second->configure(DeviceTime{0}, DeviceSettings{});
  ASSERT_FALSE(info);
  EXPECT_EQ(info.error().kind, ErrorKind::kUnreachable);
  EXPECT_NE(info.error().message.find("in use by another process"), std::string::npos) << info.error().message;
}

}  // namespace
}  // namespace qservo::test
