// Pelco-D codec, angle mapping, wire budget and parser against published frames: the query
// "FF 01 00 51 00 00 52" (address 1, query pan) and set-position frames such as
// "FF 01 00 4B 03 E8 37" (pan 10.00°) and "FF 01 00 4D 88 B8 8E" (tilt 350.00°), as printed in
// head manuals and public Pelco-D test vectors; the sums are also worked by hand below.
#include "qservo/protocol/pelco_d.hpp"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "support/seeded.hpp"

namespace qservo::pelco_d {
namespace {

std::vector<std::uint8_t> bytes(const Bytes& b) { return {b.begin(), b.end()}; }

TEST(PelcoDCodec, ChecksumOfPublishedFrames) {
  EXPECT_EQ(bytes(encode(query_position(1, Axis::kPan))),
            (std::vector<std::uint8_t>{0xFF, 0x01, 0x00, 0x51, 0x00, 0x00, 0x52}));
  EXPECT_EQ(bytes(encode(query_position(1, Axis::kTilt))),
            (std::vector<std::uint8_t>{0xFF, 0x01, 0x00, 0x53, 0x00, 0x00, 0x54}));
  // 10.00° = 1000 = 0x03E8; 0x01 + 0x4B + 0x03 + 0xE8 = 0x137 -> 0x37.
  EXPECT_EQ(bytes(encode(set_position(1, Axis::kPan, 1000))),
            (std::vector<std::uint8_t>{0xFF, 0x01, 0x00, 0x4B, 0x03, 0xE8, 0x37}));
  // 350.00° = 35000 = 0x88B8; 0x01 + 0x4D + 0x88 + 0xB8 = 0x18E -> 0x8E.
  EXPECT_EQ(bytes(encode(set_position(1, Axis::kTilt, 35000))),
            (std::vector<std::uint8_t>{0xFF, 0x01, 0x00, 0x4D, 0x88, 0xB8, 0x8E}));
  EXPECT_EQ(bytes(encode(position_response(1, Axis::kPan, 1000))),
            (std::vector<std::uint8_t>{0xFF, 0x01, 0x00, 0x59, 0x03, 0xE8, 0x45}));
  // Pan right at full speed, the manual's classic: FF 01 00 02 3F 00 42.
  EXPECT_EQ(checksum(Frame{1, 0x00, 0x02, 0x3F, 0x00}), 0x42);
  EXPECT_EQ(checksum(Frame{0xFF, 0xFF, 0xFF, 0xFF, 0xFF}), 0xFB) << "the sum wraps at 8 bits";
}

TEST(PelcoDCodec, Classifies) {
  EXPECT_EQ(classify(set_position(3, Axis::kTilt, 35999)).kind, Kind::kSetPosition);
  EXPECT_EQ(classify(set_position(3, Axis::kTilt, 35999)).axis, Axis::kTilt);
  EXPECT_EQ(classify(set_position(3, Axis::kPan, 36000)).kind, Kind::kOther) << "out of range";
  EXPECT_EQ(classify(query_position(3, Axis::kPan)).kind, Kind::kQueryPosition);
  EXPECT_EQ(classify(position_response(3, Axis::kTilt, 0)).kind, Kind::kPositionResponse);
  EXPECT_EQ(classify(position_response(3, Axis::kTilt, 0)).axis, Axis::kTilt);
  EXPECT_EQ(classify(Frame{1, 0x00, 0x02, 0x3F, 0x00}).kind, Kind::kOther);
  EXPECT_EQ(classify(Frame{1, 0x01, 0x4B, 0x00, 0x00}).kind, Kind::kOther) << "cmd1 must be 0";
}

TEST(PelcoDCodec, PositionEncoding) {
  EXPECT_EQ(to_hundredths(0.0), 0);
  EXPECT_EQ(to_hundredths(359.99), 35999);
  EXPECT_EQ(to_hundredths(359.996), 0) << "rounds to a full turn, which is 0";
  EXPECT_EQ(to_hundredths(360.0), 0);
  EXPECT_EQ(to_hundredths(-10.0), 35000) << "36000 - |angle|";
  EXPECT_EQ(to_hundredths(-0.01), 35999);
  EXPECT_EQ(to_hundredths(-359.99), 1);
  EXPECT_EQ(to_hundredths(10.004), 1000);
  EXPECT_EQ(to_hundredths(10.005), 1001);
  EXPECT_EQ(to_hundredths(725.5), 550);
  EXPECT_EQ(to_hundredths(std::nan("")), 0);
  EXPECT_DOUBLE_EQ(from_hundredths(35999), 359.99);
}

TEST(PelcoDCodec, RoundTripThroughTheWire) {
  auto rng = test::seeded_rng();
  SCOPED_TRACE(test::seed_note());
  std::uniform_real_distribution<double> angle(-720.0, 720.0);
  for (int i = 0; i < test::iterations(); ++i) {
    const double a = angle(rng);
    const std::uint16_t h = to_hundredths(a);
    ASSERT_LT(h, kFullTurn);
    Parser p;
    const Bytes wire = encode(set_position(7, Axis::kPan, h));
    ASSERT_EQ(p.feed(wire), wire.size());
    Frame f;
    ASSERT_EQ(p.next(f), Parsed::kFrame);
    EXPECT_EQ(f.value(), h);
    // Within half a hundredth of the angle, modulo a turn.
    double d = std::fmod(from_hundredths(f.value()) - a, 360.0);
    if (d > 180) d -= 360;
    if (d < -180) d += 360;
    EXPECT_LE(std::abs(d), 0.005 + 1e-9) << a;
  }
}

TEST(PelcoDMapping, SignsFollowTheHeadsSettingsAndQservosConventions) {
  HeadSettings s;  // the shipped example: pan_positive right, tilt_positive up, zeros 0
  // qservo: positive pan turns left (counter-clockwise from above), so on a head whose value
  // grows to the right it is a decreasing value.
  EXPECT_DOUBLE_EQ(head_from_joint(s, Axis::kPan, 30.0), 330.0);
  EXPECT_DOUBLE_EQ(head_from_joint(s, Axis::kPan, -30.0), 30.0) << "turning right";
  // qservo: positive tilt points down; a camera program that points up has negative tilt,
  // and reaches a tilt_positive: up head as a growing tilt value.
  EXPECT_DOUBLE_EQ(head_from_joint(s, Axis::kTilt, -20.0), 20.0) << "up is up";
  EXPECT_DOUBLE_EQ(head_from_joint(s, Axis::kTilt, 10.0), 350.0) << "down: 36000 - 1000";
  s.pan_positive = PanPositive::kLeft;
  s.tilt_positive = TiltPositive::kDown;
  EXPECT_DOUBLE_EQ(head_from_joint(s, Axis::kPan, 30.0), 30.0);
  EXPECT_DOUBLE_EQ(head_from_joint(s, Axis::kTilt, -20.0), 340.0);
}

TEST(PelcoDMapping, ZeroAndWrap) {
  HeadSettings s;
  s.zero_pan_deg = 180.0;
  s.zero_tilt_deg = 5.0;
  EXPECT_DOUBLE_EQ(head_from_joint(s, Axis::kPan, 0.0), 180.0);
  EXPECT_DOUBLE_EQ(head_from_joint(s, Axis::kPan, 170.0), 10.0);
  EXPECT_DOUBLE_EQ(head_from_joint(s, Axis::kTilt, 0.0), 5.0);
  EXPECT_DOUBLE_EQ(head_from_joint(s, Axis::kTilt, 10.0), 355.0);
  EXPECT_NEAR(joint_from_head(s, Axis::kPan, 10.0), 170.0, 1e-9);
  EXPECT_NEAR(joint_from_head(s, Axis::kTilt, 355.0), 10.0, 1e-9);
  EXPECT_NEAR(joint_from_head(s, Axis::kTilt, 25.0), -20.0, 1e-9);
  // A continuous pan unwraps near the last known angle.
  EXPECT_NEAR(joint_from_head(s, Axis::kPan, 170.0, 350.0), 370.0, 1e-9);
  EXPECT_NEAR(joint_from_head(s, Axis::kPan, 170.0, 0.0), 10.0, 1e-9);
}

TEST(PelcoDMapping, JointHeadRoundTrip) {
  auto rng = test::seeded_rng();
  SCOPED_TRACE(test::seed_note());
  std::uniform_real_distribution<double> joint(-179.0, 179.0);
  std::uniform_real_distribution<double> zero(0.0, 359.99);
  std::bernoulli_distribution coin;
  for (int i = 0; i < test::iterations(); ++i) {
    HeadSettings s;
    s.pan_positive = coin(rng) ? PanPositive::kLeft : PanPositive::kRight;
    s.tilt_positive = coin(rng) ? TiltPositive::kUp : TiltPositive::kDown;
    s.zero_pan_deg = zero(rng);
    s.zero_tilt_deg = zero(rng);
    for (const Axis a : {Axis::kPan, Axis::kTilt}) {
      const double j = joint(rng);
      const double h = head_from_joint(s, a, j);
      ASSERT_GE(h, 0.0);
      ASSERT_LT(h, 360.0);
      EXPECT_NEAR(joint_from_head(s, a, h), j, 1e-9);
      EXPECT_NEAR(joint_from_head(s, a, from_hundredths(to_hundredths(h))), j, 0.005 + 1e-9);
    }
  }
}

TEST(PelcoDSettings, Validates) {
  EXPECT_TRUE(validate(HeadSettings{}));
  HeadSettings s;
  s.zero_pan_deg = 360.0;
  EXPECT_EQ(validate(s).error().field, "zero_pan_deg");
  s = {};
  s.zero_tilt_deg = -1.0;
  EXPECT_EQ(validate(s).error().field, "zero_tilt_deg");
  s = {};
  s.max_speed_dps = 0.0;
  EXPECT_EQ(validate(s).error().field, "max_speed_dps");
}

TEST(PelcoDWire, LimitAtTheStandardRates) {
  // 28 bytes x 10 bits at 9600 baud = 29.17 ms, + 4 ms = 33.17 ms -> 30.15 Hz.
  EXPECT_NEAR(cycle_time_s(9600), 28 * 10 / 9600.0 + 0.004, 1e-12);
  EXPECT_NEAR(wire_limit_hz(9600), 30.15, 0.01);
  EXPECT_NEAR(wire_limit_hz(2400), 1.0 / (280 / 2400.0 + 0.004), 1e-9);
  TransportSpec t;
  t.kind = TransportKind::kPelcoD;
  t.baud = 9600;
  EXPECT_TRUE(check_rate(t, 25.0));
  auto bad = check_rate(t, 40.0);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().field, "rate_hz");
  EXPECT_NE(bad.error().message.find("30.1 Hz"), std::string::npos) << bad.error().message;
}

std::vector<Parsed> parse_all(Parser& p, std::span<const std::uint8_t> in, std::vector<Frame>& frames) {
  std::vector<Parsed> kinds;
  while (!in.empty()) {
    const std::size_t n = p.feed(in);
    in = in.subspan(n);
    Frame f;
    for (Parsed k; (k = p.next(f)) != Parsed::kNone;) {
      kinds.push_back(k);
      if (k == Parsed::kFrame) frames.push_back(f);
    }
  }
  return kinds;
}

TEST(PelcoDParser, SplitsAtEveryByteAndResynchronises) {
  const Bytes a = encode(position_response(1, Axis::kPan, 1000));
  const Bytes b = encode(position_response(0xFF, Axis::kTilt, 0x00FF));  // 0xFF inside: address and data
  std::vector<std::uint8_t> stream{0x12, 0xFF, 0x34};                    // garbage with a false sync
  Bytes broken = a;
  broken[6] ^= 1;
  stream.insert(stream.end(), broken.begin(), broken.end());
  stream.insert(stream.end(), a.begin(), a.begin() + 3);  // a torn frame
  stream.insert(stream.end(), a.begin(), a.end());
  stream.insert(stream.end(), b.begin(), b.end());
  for (std::size_t split = 0; split <= stream.size(); ++split) {
    Parser p;
    std::vector<Frame> frames;
    parse_all(p, std::span<const std::uint8_t>(stream.data(), split), frames);
    parse_all(p, std::span<const std::uint8_t>(stream.data() + split, stream.size() - split), frames);
    ASSERT_EQ(frames.size(), 2u) << "split at " << split;
    EXPECT_EQ(frames[0], position_response(1, Axis::kPan, 1000));
    EXPECT_EQ(frames[1], position_response(0xFF, Axis::kTilt, 0x00FF));
    EXPECT_GT(p.discarded(), 0u);
  }
}

TEST(PelcoDParser, GeneralResponsesAreReadOnTheHostSide) {
  // FF addr alarm sum: FF 01 00 01 after each command, then the query's answer.
  const std::vector<std::uint8_t> general{0xFF, 0x01, 0x00, 0x01};
  const Bytes answer = encode(position_response(1, Axis::kTilt, 4500));
  std::vector<std::uint8_t> stream = general;
  stream.insert(stream.end(), general.begin(), general.end());
  stream.insert(stream.end(), answer.begin(), answer.end());
  Parser host(true);
  std::vector<Frame> frames;
  const auto kinds = parse_all(host, stream, frames);
  EXPECT_EQ(kinds, (std::vector<Parsed>{Parsed::kGeneralResponse, Parsed::kGeneralResponse, Parsed::kFrame}));
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].value(), 4500);
  // A lone general response at the end of what arrived is complete.
  Parser lone(true);
  std::vector<Frame> none;
  EXPECT_EQ(parse_all(lone, general, none), (std::vector<Parsed>{Parsed::kGeneralResponse}));
  // Address 0x59: "FF 59 00 59" is a valid general response and a position answer's start;
  // with four bytes only the parser waits, and the whole answer wins.
  const Bytes ambiguous = encode(position_response(0x59, Axis::kPan, 1234));
  Parser wait(true);
  Frame f;
  EXPECT_EQ(wait.feed(std::span<const std::uint8_t>(ambiguous.data(), 4)), 4u);
  EXPECT_EQ(wait.next(f), Parsed::kNone);
  EXPECT_EQ(wait.feed(std::span<const std::uint8_t>(ambiguous.data() + 4, 3)), 3u);
  ASSERT_EQ(wait.next(f), Parsed::kFrame);
  EXPECT_EQ(f.value(), 1234);
}

TEST(PelcoDParser, TheHeadsSideIgnoresFourByteFrames) {
  Parser head;  // no general responses: "FF 01 00 01" is not a frame
  std::vector<std::uint8_t> stream{0xFF, 0x01, 0x00, 0x01};
  const Bytes q = encode(query_position(1, Axis::kPan));
  stream.insert(stream.end(), q.begin(), q.end());
  std::vector<Frame> frames;
  EXPECT_EQ(parse_all(head, stream, frames), (std::vector<Parsed>{Parsed::kFrame}));
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0], query_position(1, Axis::kPan));
}

TEST(PelcoDParser, FeedsOnlyWhatFitsAndNeverOverflows) {
  Parser p;
  std::vector<std::uint8_t> junk(1000, 0xFF);
  std::size_t taken = 0;
  Frame f;
  while (taken < junk.size()) {
    const std::size_t n = p.feed(std::span<const std::uint8_t>(junk.data() + taken, junk.size() - taken));
    taken += n;
    while (p.next(f) != Parsed::kNone) {
    }
    ASSERT_LE(p.buffered(), 64u);
  }
  EXPECT_LT(p.buffered(), kFrameBytes);
  p.reset();
  EXPECT_EQ(p.buffered(), 0u);
}

}  // namespace
}  // namespace qservo::pelco_d
