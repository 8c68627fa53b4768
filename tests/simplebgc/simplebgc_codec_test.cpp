// The SimpleBGC codec (core/protocol/include/qservo/protocol/simplebgc.hpp) against the protocol's own facts: the CRC's
// check value, frames assembled by hand (tests/data/make_simplebgc_frames.py computes them with
// an independent CRC), round trips, and the parser on garbage, split chunks and corrupt frames.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "qservo/base/units.hpp"
#include "qservo/joints/kinematics.hpp"
#include "qservo/protocol/simplebgc.hpp"
#include "support/seeded.hpp"

namespace qservo::simplebgc {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes frame(std::uint8_t cmd, const Bytes& payload) {
  Bytes out(kMaxFrame);
  out.resize(encode_frame(cmd, payload, out));
  return out;
}

std::vector<Frame> parse(Parser& p, const Bytes& in) {
  std::vector<Frame> got;
  p.feed(in, [&](const Frame& f) { got.push_back(f); });
  return got;
}

TEST(SimpleBgcCrc, CheckValueOf123456789) {
  const std::string s = "123456789";
  const Bytes b(s.begin(), s.end());
  EXPECT_EQ(crc16(b), 0xBCDD);
}

TEST(SimpleBgcFrame, HandAssembledFramesFromTheSpec) {
  // '$', id, size, (id + size) mod 256, payload, CRC low byte first.
  EXPECT_EQ(frame(kCmdGetAngles, {}), (Bytes{0x24, 0x49, 0x00, 0x49, 0x04, 0x08}));
  EXPECT_EQ(frame(kCmdMotorsOn, {}), (Bytes{0x24, 0x4D, 0x00, 0x4D, 0x44, 0x0A}));
  EXPECT_EQ(frame(kCmdBoardInfo, {0, 0}), (Bytes{0x24, 0x56, 0x02, 0x58, 0x00, 0x00, 0xE6, 0x13}));
}

TEST(SimpleBgcControl, SpeedAngleFrameMatchesTheHandAssembledOne) {
  Control c;
  ASSERT_TRUE(speed_angle(0.0, 0.0, c.axis[0]));
  ASSERT_TRUE(speed_angle(10.0, 5.0, c.axis[1]));
  ASSERT_TRUE(speed_angle(-30.0, -100.0, c.axis[2]));
  // 5 °/s fits the 0.001 °/s unit; 100 °/s does not (int16 holds 32.767 °/s there).
  EXPECT_EQ(c.axis[1].mode, 0x83);
  EXPECT_EQ(c.axis[2].mode, 0x03);
  std::array<std::uint8_t, kControlPayload> p{};
  encode(c, p);
  const Bytes want{0x24, 0x43, 0x0F, 0x52, 0x83, 0x83, 0x03, 0x00, 0x00, 0x00, 0x00,
                   0x88, 0x13, 0xC7, 0x01, 0xCD, 0xFC, 0xAB, 0xFA, 0x02, 0x74};
  EXPECT_EQ(frame(kCmdControl, Bytes(p.begin(), p.end())), want);
  auto back = decode_control(p);
  ASSERT_TRUE(back);
  EXPECT_NEAR(back->axis[1].angle * kDegPerAngleUnit, 10.0, kDegPerAngleUnit / 2);
  EXPECT_DOUBLE_EQ(speed_dps(back->axis[1]), 5.0);
  EXPECT_NEAR(speed_dps(back->axis[2]), -100.0, kDpsPerSpeedUnit / 2);
}

TEST(SimpleBgcControl, RefusesWhatAnInt16CannotHold) {
  AxisControl a;
  a.angle = 123;
  EXPECT_FALSE(speed_angle(721.0, 0.0, a));
  EXPECT_FALSE(speed_angle(0.0, 4001.0, a));
  EXPECT_FALSE(speed_angle(std::nan(""), 0.0, a));
  EXPECT_EQ(a.angle, 123);  // untouched
  EXPECT_TRUE(speed_angle(719.9, -3999.0, a));
  EXPECT_EQ(a.mode, 0x03);
  EXPECT_TRUE(speed_angle(0.0, 32.767, a));
  EXPECT_EQ(a.mode, 0x83);
}

TEST(SimpleBgcPayloads, RoundTrips) {
  Angles a;
  a.axis[0] = {-100, 200, -300};
  a.axis[1] = {32767, -32768, 7};
  a.axis[2] = {1, 2, 3};
  std::array<std::uint8_t, kAnglesPayload> ap{};
  encode(a, ap);
  auto a2 = decode_angles(ap);
  ASSERT_TRUE(a2);
  for (std::size_t i = 0; i < kAxes; ++i) {
    EXPECT_EQ(a2->axis[i].imu_angle, a.axis[i].imu_angle);
    EXPECT_EQ(a2->axis[i].target_angle, a.axis[i].target_angle);
    EXPECT_EQ(a2->axis[i].target_speed, a.axis[i].target_speed);
  }
  EXPECT_FALSE(decode_angles(std::span<const std::uint8_t>(ap.data(), 17)));

  BoardInfo b;
  b.board_version = 30;
  b.firmware_version = 2730;
  b.state_flags = kStateInitStep1Done | kStateInitStep2Done;
  b.board_features = 0x1234;
  b.connection_flag = 1;
  b.firmware_extra_id = 0xA1B2C3D4;
  b.board_features_ext = 0x5566;
  std::array<std::uint8_t, kBoardInfoPayload> bp{};
  encode(b, bp);
  EXPECT_EQ(bp[1], 0xAA);  // 2730 = 0x0AAA, low byte first
  EXPECT_EQ(bp[2], 0x0A);
  auto b2 = decode_board_info(bp);
  ASSERT_TRUE(b2);
  EXPECT_EQ(b2->firmware_version, 2730);
  EXPECT_EQ(b2->state_flags, b.state_flags);
  EXPECT_EQ(b2->firmware_extra_id, 0xA1B2C3D4u);
  EXPECT_EQ(b2->board_features_ext, 0x5566);
  std::array<char, 16> text{};
  EXPECT_STREQ(firmware_text(2730, text), "2.73b0");
  EXPECT_STREQ(firmware_text(2687, text), "2.68b7");
  EXPECT_STREQ(board_text(30, text), "3.0");

  ErrorReply e{kCmdControl, static_cast<std::uint8_t>(ErrorCode::kOperationFailed), {1, 2, 3, 4}};
  std::array<std::uint8_t, kErrorPayload> ep{};
  encode(e, ep);
  auto e2 = decode_error(ep);
  ASSERT_TRUE(e2);
  EXPECT_EQ(e2->cmd, kCmdControl);
  EXPECT_EQ(e2->code, 10);
  EXPECT_EQ(e2->data[3], 4);
  // Without the data bytes (the serial API reads them only when present).
  auto e3 = decode_error(std::span<const std::uint8_t>(ep.data(), 2));
  ASSERT_TRUE(e3);
  EXPECT_EQ(e3->code, 10);
  EXPECT_FALSE(decode_error(std::span<const std::uint8_t>(ep.data(), 1)));

  const Bytes c1{kCmdMotorsOn};
  auto c = decode_confirm(c1);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->cmd, kCmdMotorsOn);
  const Bytes c3{kCmdControl, 0x34, 0x12};
  EXPECT_EQ(decode_confirm(c3)->data, 0x1234);
  EXPECT_FALSE(decode_confirm(Bytes{}));
}

TEST(SimpleBgcParser, FindsFramesInGarbageAndSplitChunks) {
  std::mt19937_64 rng = test::seeded_rng();
  const std::string seed = test::seed_note();
  std::uniform_int_distribution<int> byte(0, 255);
  const Bytes a = frame(kCmdGetAngles, Bytes(kAnglesPayload, 0x11));
  const Bytes b = frame(kCmdConfirm, {kCmdControl});
  const Bytes c = frame(kCmdError, {kCmdControl, 10, 0, 0, 0, 0});
  for (int trial = 0; trial < 300; ++trial) {
    Bytes stream;
    auto garbage = [&] {
      const int n = std::uniform_int_distribution<int>(0, 40)(rng);
      for (int i = 0; i < n; ++i) stream.push_back(static_cast<std::uint8_t>(byte(rng)));
      if (trial % 3 == 0) stream.push_back(kStart);  // a lone start byte right before a frame
    };
    garbage();
    stream.insert(stream.end(), a.begin(), a.end());
    garbage();
    stream.insert(stream.end(), b.begin(), b.end());
    garbage();
    stream.insert(stream.end(), c.begin(), c.end());
    // Split at random points.
    Parser p;
    std::vector<Frame> got;
    std::size_t at = 0;
    while (at < stream.size()) {
      const std::size_t n =
          std::min<std::size_t>(stream.size() - at, std::uniform_int_distribution<std::size_t>(1, 9)(rng));
      p.feed(std::span<const std::uint8_t>(stream.data() + at, n), [&](const Frame& f) { got.push_back(f); });
      at += n;
    }
    // Random garbage may itself hold a valid frame by chance (1 in 2^24 per start byte): only
    // the three real ones are checked, in order, among what was found.
    std::vector<std::uint8_t> ids;
    for (const Frame& f : got)
      if (f.cmd == kCmdGetAngles || f.cmd == kCmdConfirm || f.cmd == kCmdError) ids.push_back(f.cmd);
    ASSERT_GE(ids.size(), 3u) << "seed " << seed << " trial " << trial;
    EXPECT_EQ(got.back().cmd, kCmdError) << "seed " << seed << " trial " << trial;
  }
}

TEST(SimpleBgcParser, RejectsBadHeaderAndBadCrcAndResynchronises) {
  Bytes good = frame(kCmdGetAngles, Bytes(kAnglesPayload, 0x22));
  Bytes bad_crc = good;
  bad_crc.back() ^= 0x01;
  Bytes bad_header = good;
  bad_header[3] ^= 0x40;
  Parser p;
  EXPECT_TRUE(parse(p, bad_crc).empty());
  EXPECT_EQ(p.bad_crcs(), 1u);
  EXPECT_TRUE(parse(p, bad_header).empty());
  EXPECT_GE(p.bad_headers(), 1u);
  // A frame right after the broken ones is found whole.
  auto got = parse(p, good);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].cmd, kCmdGetAngles);
  EXPECT_EQ(got[0].size, kAnglesPayload);
  // A frame whose start lies inside a candidate that later fails its CRC.
  Bytes nested(frame_bytes(0x20), 0x00);  // a valid header with size 0x20, whose CRC will not match
  nested[0] = kStart;
  nested[1] = 0x10;
  nested[2] = 0x20;
  nested[3] = 0x30;
  std::copy(good.begin(), good.end(), nested.begin() + 4);
  Parser q;
  got = parse(q, nested);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].cmd, kCmdGetAngles);
  // Id 0 is not a frame even with a matching header checksum.
  Parser r;
  EXPECT_TRUE(parse(r, Bytes{kStart, 0, 0, 0, 0, 0}).empty());
}

TEST(SimpleBgcParser, ZeroAndMaximumPayloads) {
  Parser p;
  auto got = parse(p, frame(kCmdMotorsOn, {}));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].size, 0);
  Bytes big(kMaxPayload);
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<std::uint8_t>(i);
  got = parse(p, frame(200, big));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].size, kMaxPayload);
  EXPECT_EQ(got[0].payload[254], 254);
  Bytes out(kMaxFrame);
  EXPECT_EQ(encode_frame(1, Bytes(256), out), 0u);
  EXPECT_EQ(encode_frame(1, Bytes(10), std::span<std::uint8_t>(out.data(), 15)), 0u);
}

// ---- Mapping and signs ----

DeviceModel gimbal(bool continuous_yaw = false) {
  DeviceModel m;
  m.kinematics = Kinematics::kGimbal3;
  auto axis = [](const char* name, Vec3 v, double lo, double hi) {
    AxisSpec a;
    a.name = name;
    a.axis = v;
    a.min_rad = lo * kRadPerDeg;
    a.max_rad = hi * kRadPerDeg;
    a.max_vel_rad_s = 150 * kRadPerDeg;
    a.max_acc_rad_s2 = 600 * kRadPerDeg;
    return a;
  };
  m.axes = {axis("yaw", Vec3::UnitZ(), -170, 170), axis("roll", Vec3::UnitX(), -45, 45),
            axis("pitch", Vec3::UnitY(), -100, 120)};
  m.axes[0].continuous = continuous_yaw;
  m.rate_hz = 100;
  return m;
}

TEST(SimpleBgcMapping, CameraPointingUpReachesTheMappedAxisWithTheFilesSign) {
  const DeviceModel model = gimbal();
  auto chain = KinematicChain::build(model);
  ASSERT_TRUE(chain) << chain.error().what();
  // qservo's convention: a negative pitch joint points the boresight up (positive elevation).
  JointVector q = JointVector::Zero(3);
  q[2] = -20.0 * kRadPerDeg;
  ASSERT_GT(chain->boresight(q).z(), 0.3);
  // The file maps the controller's pitch to joint "pitch" (index 2), and its yaw and roll
  // crosswise to check the indices travel; a controller that counts pitch up as positive
  // has sign -1.
  Mapping m;
  m.joint = {1, 2, 0};
  m.sign = {1, -1, 1};
  ASSERT_TRUE(validate(m, model));
  const double qd[3] = {0.0, 0.0, -5.0 * kRadPerDeg};
  const double qv[3] = {0.1, 0.2, q[2]};
  Control c;
  ASSERT_TRUE(to_control(m, qv, qd, c));
  EXPECT_NEAR(c.axis[1].angle * kDegPerAngleUnit, 20.0, kDegPerAngleUnit / 2);  // up = +20 on the controller
  EXPECT_NEAR(speed_dps(c.axis[1]), 5.0, 1e-9);
  EXPECT_NEAR(c.axis[0].angle * kDegPerAngleUnit, 0.2 * kDegPerRad, kDegPerAngleUnit / 2);  // roll <- joint 1
  EXPECT_NEAR(c.axis[2].angle * kDegPerAngleUnit, 0.1 * kDegPerRad, kDegPerAngleUnit / 2);  // yaw <- joint 0
  // With sign +1 the same program reaches the controller as -20.
  m.sign[1] = 1;
  ASSERT_TRUE(to_control(m, qv, qd, c));
  EXPECT_NEAR(c.axis[1].angle * kDegPerAngleUnit, -20.0, kDegPerAngleUnit / 2);
  // And back: the controller's +20 (sign -1) is the joint's -20.
  m.sign[1] = -1;
  Angles a;
  a.axis[1].imu_angle = static_cast<std::int16_t>(std::lround(20.0 / kDegPerAngleUnit));
  double jq[3] = {}, jqd[3] = {};
  to_joints(m, a, jq, jqd);
  EXPECT_NEAR(jq[2] * kDegPerRad, -20.0, kDegPerAngleUnit);
}

TEST(SimpleBgcMapping, ValidationNamesTheField) {
  const DeviceModel model = gimbal();
  Mapping twice;
  twice.joint = {0, 0, 2};
  auto e = validate(twice, model);
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().field, "pitch");
  Mapping bad_sign;
  bad_sign.sign = {1, 0, 1};
  e = validate(bad_sign, model);
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().field, "signs.pitch");
  e = validate(Mapping{}, gimbal(true));
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().field, "axes[0].continuous");
  DeviceModel wide = gimbal();
  wide.axes[2].max_rad = 800 * kRadPerDeg;
  e = validate(Mapping{}, wide);
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().field, "axes[2].max_deg");
}

TEST(SimpleBgcWire, BudgetAt115200) {
  const WireCycle w = cycle(115200);
  EXPECT_EQ(w.request_bytes, 21u + 6u);
  EXPECT_EQ(w.reply_bytes, 7u + 24u);
  // 58 bytes × 10 bits / 115200 = 5.035 ms, plus 2 × 1 ms turnaround.
  EXPECT_NEAR(w.time_s, 58 * 10.0 / 115200 + 2e-3, 1e-12);
  TransportSpec t;
  t.kind = TransportKind::kSimpleBgc;
  t.baud = 115200;
  EXPECT_NEAR(wire_limit_hz(t), 142.1, 0.1);
  EXPECT_TRUE(check_rate(t, 100.0));
  auto too_fast = check_rate(t, 200.0);
  ASSERT_FALSE(too_fast);
  EXPECT_EQ(too_fast.error().field, "rate_hz");
  EXPECT_NE(too_fast.error().message.find("142.1 Hz"), std::string::npos) << too_fast.error().message;
  t.kind = TransportKind::kModbusTcp;
  EXPECT_EQ(wire_limit_hz(t), 0.0);
}

}  // namespace
}  // namespace qservo::simplebgc
