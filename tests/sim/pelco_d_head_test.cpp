// The simulated Pelco-D head in process, on a simulated clock: it moves to the set positions at
// its own speed, answers queries with where it is, maps head angles with the device file's
// directions, ignores other addresses, and honours the fault plan's timed faults.
#include "qservo/sim/pelco_d_head.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "qservo/base/units.hpp"
#include "qservo/config/device_file.hpp"

namespace qservo::sim {
namespace {

using namespace std::chrono_literals;
using pelco_d::Axis;

constexpr const char* kHeadFile = R"(name: head
kinematics: pan_tilt
axes:
  - {name: pan,  axis: [0, 0, 1], min_deg: -170, max_deg: 170, max_vel_dps: 60, max_acc_dps2: 240}
  - {name: tilt, axis: [0, 1, 0], min_deg: -90,  max_deg: 30,  max_vel_dps: 40, max_acc_dps2: 160}
rate_hz: 20
transport: {kind: pelco_d, device: /dev/ttyUSB0, baud: 9600, address: 1}
pelco_d: {pan_positive: right, tilt_positive: up}
)";

host::DeviceConfig head_config() {
  auto cfg = host::parse_device_text(kHeadFile, "head.yaml");
  EXPECT_TRUE(cfg) << cfg.error().what();
  return *cfg;
}

class Head {
 public:
  explicit Head(FaultPlan plan = {}) : cfg_(head_config()) {
    auto h = PelcoDHead::create(cfg_.model, cfg_.sim, 1, *cfg_.pelco_d, plan);
    EXPECT_TRUE(h) << h.error().what();
    head_ = std::move(*h);
  }
  // Steps the head's clock to t in 1 ms steps, as the server does.
  void run_to(DeviceTime t) {
    while (now_ < t) {
      now_ += 1ms;
      head_->advance(now_, out_);
    }
  }
  std::vector<pelco_d::Frame> send(const std::vector<std::uint8_t>& bytes) {
    out_.clear();
    head_->receive(now_, bytes, out_);
    std::vector<pelco_d::Frame> frames;
    for (std::size_t i = 0; i < out_.count(); ++i) {
      pelco_d::Parser p;
      pelco_d::Frame f;
      EXPECT_EQ(p.feed(out_.frame(i)), pelco_d::kFrameBytes);
      EXPECT_EQ(p.next(f), pelco_d::Parsed::kFrame);
      frames.push_back(f);
    }
    return frames;
  }
  std::vector<pelco_d::Frame> send(const pelco_d::Frame& f) {
    const auto b = pelco_d::encode(f);
    return send(std::vector<std::uint8_t>(b.begin(), b.end()));
  }
  std::uint16_t query(Axis a) {
    const auto r = send(pelco_d::query_position(1, a));
    EXPECT_EQ(r.size(), 1u);
    if (r.empty()) return 0xFFFF;
    EXPECT_EQ(pelco_d::classify(r[0]).kind, pelco_d::Kind::kPositionResponse);
    EXPECT_EQ(pelco_d::classify(r[0]).axis, a);
    EXPECT_EQ(r[0].address, 1);
    return r[0].value();
  }
  double joint_deg(std::size_t i) const { return head_->feedback().position_rad[i] * kDegPerRad; }
  PelcoDHead& head() { return *head_; }
  DeviceTime now() const { return now_; }

 private:
  host::DeviceConfig cfg_;
  std::unique_ptr<PelcoDHead> head_;
  DeviceTime now_{0};
  ByteReplies out_;
};

TEST(PelcoDHead, MovesToTheSetPositionAtItsOwnSpeed) {
  Head h;
  EXPECT_EQ(h.query(Axis::kPan), 0);
  EXPECT_EQ(h.query(Axis::kTilt), 0);
  // pan_positive right: head 330.00° is joint pan +30° (turned left).
  EXPECT_TRUE(h.send(pelco_d::set_position(1, Axis::kPan, 33000)).empty()) << "a set command has no answer";
  h.run_to(200ms);
  EXPECT_LE(std::abs(h.joint_deg(0)), 60.0 * 0.2 + 0.01) << "no faster than max_vel_dps";
  EXPECT_GT(h.joint_deg(0), 1.0) << "on its way, to the left";
  h.run_to(2s);
  EXPECT_NEAR(h.joint_deg(0), 30.0, 0.01);
  EXPECT_NEAR(h.query(Axis::kPan), 33000, 1);
}

TEST(PelcoDHead, TiltUpIsAGrowingTiltValueOnAnUpPositiveHead) {
  Head h;
  h.send(pelco_d::set_position(1, Axis::kTilt, 2000));  // 20.00° up
  h.run_to(2s);
  EXPECT_NEAR(h.joint_deg(1), -20.0, 0.01) << "qservo's tilt is positive down";
  EXPECT_NEAR(h.query(Axis::kTilt), 2000, 1);
  h.send(pelco_d::set_position(1, Axis::kTilt, 35000));  // 10.00° down
  h.run_to(4s);
  EXPECT_NEAR(h.joint_deg(1), 10.0, 0.01);
  EXPECT_NEAR(h.query(Axis::kTilt), 35000, 1);
}

TEST(PelcoDHead, IgnoresOtherAddressesAndCommandsItDoesNotServe) {
  Head h;
  EXPECT_TRUE(h.send(pelco_d::query_position(2, Axis::kPan)).empty());
  EXPECT_TRUE(h.send(pelco_d::set_position(2, Axis::kPan, 1000)).empty());
  EXPECT_TRUE(h.send(pelco_d::Frame{1, 0x00, 0x02, 0x3F, 0x00}).empty()) << "pan right: not served";
  h.run_to(1s);
  EXPECT_NEAR(h.joint_deg(0), 0.0, 1e-9) << "another head's target moved nothing";
  EXPECT_EQ(h.head().foreign(), 2u);
  EXPECT_EQ(h.head().ignored(), 1u);
}

TEST(PelcoDHead, FramesAcrossChunksAndAfterGarbage) {
  Head h;
  const auto q = pelco_d::encode(pelco_d::query_position(1, Axis::kTilt));
  std::vector<std::uint8_t> bytes{0x00, 0xFF, 0x13};
  bytes.insert(bytes.end(), q.begin(), q.begin() + 2);
  EXPECT_TRUE(h.send(bytes).empty());
  const auto r = h.send(std::vector<std::uint8_t>(q.begin() + 2, q.end()));
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].cmd2, pelco_d::kTiltPositionResponse);
}

TEST(PelcoDHead, APositionBeyondTheTravelIsClampedToIt) {
  Head h;
  h.send(pelco_d::set_position(1, Axis::kTilt, 31000));  // 50° down: beyond max 30°
  h.run_to(4s);
  EXPECT_NEAR(h.joint_deg(1), 30.0, 0.01);
}

TEST(PelcoDHead, ADriveFaultStopsItWhereItIs) {
  FaultPlan plan;
  plan.drive_fault_at = DeviceTime(500ms);
  Head h(plan);
  h.send(pelco_d::set_position(1, Axis::kPan, 27000));  // joint +90°
  h.run_to(3s);
  const double stopped = h.joint_deg(0);
  EXPECT_LT(stopped, 60.0 * 0.5 + 10.0);
  h.send(pelco_d::set_position(1, Axis::kPan, 0));
  h.run_to(5s);
  EXPECT_NEAR(h.joint_deg(0), stopped, 0.01) << "it no longer follows";
}

TEST(PelcoDHead, FrozenFeedbackAnswersWithTheFrozenPosition) {
  FaultPlan plan;
  plan.freeze_feedback_at = DeviceTime(100ms);
  Head h(plan);
  h.send(pelco_d::set_position(1, Axis::kPan, 33000));
  h.run_to(2s);
  EXPECT_LT(std::abs(pelco_d::from_hundredths(h.query(Axis::kPan)) - 360.0), 60.0 * 0.1 + 0.5);
}

TEST(PelcoDHead, RefusesWhatIsNotAHead) {
  auto cfg = head_config();
  EXPECT_FALSE(PelcoDHead::create(cfg.model, cfg.sim, 0, *cfg.pelco_d, FaultPlan{}));
  FaultPlan plan;
  plan.fault_unit = 3;
  EXPECT_FALSE(PelcoDHead::create(cfg.model, cfg.sim, 1, *cfg.pelco_d, plan));
}

}  // namespace
}  // namespace qservo::sim
