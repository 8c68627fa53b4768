// The jog module: report decoding for both SpaceMouse layouts and a mapped gamepad, shaping,
// the dead-man, and a vanished device, replayed from tests/data/jog/ on a simulated clock.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "qservo/base/units.hpp"
#include "qservo/jog/jog_input.hpp"
#include "qservo/jog/jog_settings.hpp"
#include "support/jog_replay.hpp"
#include "support/seeded.hpp"

namespace qservo::jog {
namespace {

std::string data(const char* name) { return std::string(QSERVO_TEST_DATA_DIR) + "/jog/" + name; }

// The shaping formula written out independently of shape_axis: deadband d, expo e.
double formula(double x, double d, double e) {
  const double a = std::abs(x);
  if (a <= d) return 0.0;
  const double y = (a - d) / (1.0 - d);
  return (x < 0 ? -1.0 : 1.0) * ((1.0 - e) * y + e * y * y * y);
}

// A JogInput over a recording; `now` is the simulated clock.
struct Replay {
  double now = 0.0;
  std::unique_ptr<JogInput> input;
  Replay(const char* file, const JogShaping& shaping, std::optional<GamepadMapping> pad = std::nullopt) {
    auto rec = test::read_jog_recording(data(file));
    const UsbId id = rec.device;
    auto source = std::make_unique<test::ReplaySource>(std::move(rec), now);
    std::optional<JogDecoder> decoder;
    if (pad) {
      auto d = JogDecoder::gamepad(*pad);
      EXPECT_TRUE(d) << d.error().what();
      decoder = std::move(*d);
    } else {
      const auto layout = spacemouse_layout(id);
      EXPECT_TRUE(layout) << to_string(id);
      decoder = JogDecoder::spacemouse(layout.value_or(ReportLayout::kSpaceMouseSeparate));
    }
    EXPECT_TRUE(validate(shaping));
    input = std::make_unique<JogInput>(std::move(source), std::move(*decoder), shaping);
  }
  JogCommand at_ms(double t_ms) {
    now = t_ms / 1000.0;
    return input->poll(now);
  }
};

constexpr double kMax = 30.0 * kRadPerDeg;  // the default full scale [rad/s]

TEST(JogShape, DeadbandIsContinuousAndFullDeflectionIsFullScale) {
  for (const double e : {0.0, 0.3, 1.0}) {
    EXPECT_EQ(shape_axis(0.1, 0.1, e), 0.0);
    EXPECT_EQ(shape_axis(-0.1, 0.1, e), 0.0);
    EXPECT_NEAR(shape_axis(0.1 + 1e-9, 0.1, e), 0.0, 1e-8);  // continuous at the edge
    EXPECT_DOUBLE_EQ(shape_axis(1.0, 0.1, e), 1.0);
    EXPECT_DOUBLE_EQ(shape_axis(-1.0, 0.1, e), -1.0);
    EXPECT_DOUBLE_EQ(shape_axis(1.5, 0.1, e), 1.0);  // beyond full deflection: held at 1
  }
  EXPECT_DOUBLE_EQ(shape_axis(0.55, 0.1, 0.0), 0.5);    // linear: the rest of the travel rescaled
  EXPECT_DOUBLE_EQ(shape_axis(0.55, 0.1, 1.0), 0.125);  // cubic
  EXPECT_EQ(shape_axis(std::nan(""), 0.1, 0.3), 0.0);
  auto rng = test::seeded_rng();
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  for (int i = 0; i < test::iterations(); ++i) {
    const double x = u(rng);
    EXPECT_DOUBLE_EQ(shape_axis(x, 0.1, 0.3), -shape_axis(-x, 0.1, 0.3));
    EXPECT_LE(std::abs(shape_axis(x, 0.1, 0.3)), 1.0);
    EXPECT_LE(shape_axis(std::min(x, 1.0) - 0.01, 0.1, 0.3), shape_axis(std::min(x, 1.0), 0.1, 0.3));  // monotone
  }
}

TEST(JogShape, SpaceMouseFrameToWorldFrame) {
  // Each rotation channel alone, positive, at full scale, no deadband, linear.
  JogShaping s;
  s.deadband = 0.0;
  s.expo = 0.0;
  s.max_rad_s = 1.0;
  const std::array<std::array<double, 3>, 3> world{{{0, -1, 0}, {-1, 0, 0}, {0, 0, -1}}};  // rx, ry, rz
  for (std::size_t c = 0; c < 3; ++c) {
    JogShaper sh(s);
    JogReading r;
    r.valid = true;
    r.axes[3 + c] = 1.0;
    sh.update(r, 0.0);
    const JogCommand cmd = sh.command(0.0);
    for (std::size_t i = 0; i < 3; ++i)
      EXPECT_EQ(cmd.velocity_rad_s[i], world[c][i]) << "channel r"
                                                    << "xyz"[c];
  }
}

TEST(JogReplay, SpaceMouseSeparateReports) {
  Replay r("spacemouse_separate.rec", JogShaping{});
  EXPECT_EQ(r.input->layout(), ReportLayout::kSpaceMouseSeparate);
  JogCommand c = r.at_ms(0);
  EXPECT_EQ(c.stop, JogStop::kIdle);
  // rz = -175 -> -0.5: world z (pan) = +max * shaped(0.5).
  c = r.at_ms(10);
  ASSERT_EQ(c.stop, JogStop::kMoving);
  EXPECT_DOUBLE_EQ(c.velocity_rad_s[2], kMax * formula(0.5, 0.1, 0.3));
  EXPECT_EQ(c.velocity_rad_s[0], 0.0);
  EXPECT_EQ(c.velocity_rad_s[1], 0.0);
  // Translation does not move an orientation servo.
  c = r.at_ms(15);
  EXPECT_DOUBLE_EQ(c.velocity_rad_s[2], kMax * formula(0.5, 0.1, 0.3));
  EXPECT_EQ(c.velocity_rad_s[0], 0.0);
  EXPECT_EQ(r.input->reading().axes[0], 1.0);
  // rx = +350 -> world y = -max; ry = 35 is exactly the deadband -> world x = 0; rz went to 0.
  c = r.at_ms(20);
  EXPECT_DOUBLE_EQ(c.velocity_rad_s[1], -kMax);
  EXPECT_EQ(c.velocity_rad_s[0], 0.0);
  EXPECT_EQ(c.velocity_rad_s[2], 0.0);
  EXPECT_DOUBLE_EQ(r.input->reading().axes[4], 0.1);
  // A click between two polls is seen once, as pressed.
  c = r.at_ms(40);
  EXPECT_EQ(c.pressed, bit(JogAction::kRecord));
  EXPECT_EQ(c.buttons, 0u);
  EXPECT_EQ(r.at_ms(45).pressed, 0u);
  // Dead-man: the last reading (at the 40 ms poll) holds for 200 ms, then nothing moves.
  EXPECT_EQ(r.at_ms(240).stop, JogStop::kMoving);
  c = r.at_ms(240.5);
  EXPECT_EQ(c.stop, JogStop::kTimeout);
  EXPECT_EQ(c.velocity_rad_s, (std::array<double, kMaxJogJoints>{}));
  EXPECT_EQ(r.input->counters().accepted, 7u);
  EXPECT_EQ(r.input->counters().rejected, 0u);
}

TEST(JogReplay, SpaceMouseSixAxisReportRejectsGarbageAndStopsWhenGone) {
  Replay r("spacemouse_six_axis.rec", JogShaping{});
  EXPECT_EQ(r.input->layout(), ReportLayout::kSpaceMouseSixAxis);
  JogCommand c = r.at_ms(0);
  ASSERT_EQ(c.stop, JogStop::kMoving);
  EXPECT_DOUBLE_EQ(c.velocity_rad_s[0], -kMax);  // ry = +400 clamps to +1 -> world x = -max
  EXPECT_EQ(r.input->reading().axes[4], 1.0);
  // The short and the empty report are rejected, the battery report ignored; the reading stays.
  c = r.at_ms(14);
  EXPECT_DOUBLE_EQ(c.velocity_rad_s[0], -kMax);
  EXPECT_EQ(r.input->counters().rejected, 2u);
  EXPECT_EQ(r.input->counters().ignored, 1u);
  // rz = -350, rx = 100 -> world z = +max, world y = -max * shaped(100/350).
  c = r.at_ms(25);
  EXPECT_DOUBLE_EQ(c.velocity_rad_s[2], kMax);
  EXPECT_DOUBLE_EQ(c.velocity_rad_s[1], -kMax * formula(100.0 / 350.0, 0.1, 0.3));
  EXPECT_EQ(c.velocity_rad_s[0], 0.0);
  EXPECT_EQ(c.pressed, bit(JogAction::kDeleteLast));
  EXPECT_EQ(c.buttons, bit(JogAction::kDeleteLast));
  // The receiver is unplugged: stopped for good, with hidapi's words.
  c = r.at_ms(40);
  EXPECT_EQ(c.stop, JogStop::kGone);
  EXPECT_EQ(c.velocity_rad_s, (std::array<double, kMaxJogJoints>{}));
  EXPECT_EQ(c.buttons, 0u);
  EXPECT_EQ(r.input->stop_reason(c.stop), "device vanished: No such device");
  EXPECT_EQ(r.at_ms(60).stop, JogStop::kGone);
  EXPECT_EQ(r.input->counters().accepted, 3u);
}

// Rejected and ignored reports are not fresh: the dead-man counts from the last accepted one.
TEST(JogReplay, OnlyAcceptedReportsFeedTheDeadMan) {
  double now = 0.0;
  test::JogRecording rec{{0x256F, 0xC62E}, {}};
  rec.records.push_back({0.0, {1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0x5e, 0x01}, false, {}});
  for (const double t : {0.05, 0.1, 0.15, 0.199}) rec.records.push_back({t, {1, 0, 0}, false, {}});
  rec.records.push_back({0.2, {0x17, 0x64}, false, {}});
  JogInput in(std::make_unique<test::ReplaySource>(std::move(rec), now),
              JogDecoder::spacemouse(ReportLayout::kSpaceMouseSixAxis), JogShaping{});
  EXPECT_EQ(in.poll(now).stop, JogStop::kMoving);
  for (const double t : {0.05, 0.1, 0.15, 0.199, 0.2}) {
    now = t;
    EXPECT_EQ(in.poll(now).stop, JogStop::kMoving) << t;
  }
  now = 0.201;
  EXPECT_EQ(in.poll(now).stop, JogStop::kTimeout);
  EXPECT_EQ(in.counters().rejected, 4u);
  EXPECT_EQ(in.counters().ignored, 1u);
}

// The gamepad of gamepad.rec, driving two joints.
GamepadMapping pad_mapping() {
  GamepadMapping m;
  m.axes.push_back({1, 1, 8, false, 0, 255, JogChannel::kRz, true});
  m.axes.push_back({1, 3, 16, true, -32768, 32767, JogChannel::kRx, false});
  m.buttons.push_back({1, 5, 0, JogAction::kRecord});
  m.buttons.push_back({1, 5, 1, JogAction::kFaster});
  return m;
}

TEST(JogReplay, GamepadMappedToJoints) {
  JogShaping s;
  s.target = JogTarget::kJoints;
  s.joint_count = 2;
  s.joint_max_rad_s = {60.0 * kRadPerDeg, 45.0 * kRadPerDeg};
  Replay r("gamepad.rec", s, pad_mapping());
  EXPECT_EQ(r.at_ms(0).stop, JogStop::kIdle);  // 127 of 0..255 is inside the deadband
  // Stick at 255 -> +1, inverted by the mapping -> rz = -1; joint 0 follows -rz: +60 deg/s.
  // rx = (16384 - (-0.5)) / 32767.5; joint 1 follows -rx.
  JogCommand c = r.at_ms(10);
  ASSERT_EQ(c.stop, JogStop::kMoving);
  EXPECT_EQ(c.target, JogTarget::kJoints);
  EXPECT_DOUBLE_EQ(c.velocity_rad_s[0], 60.0 * kRadPerDeg);
  EXPECT_DOUBLE_EQ(c.velocity_rad_s[1], -45.0 * kRadPerDeg * formula(16384.5 / 32767.5, 0.1, 0.3));
  EXPECT_EQ(c.velocity_rad_s[2], 0.0);
  EXPECT_EQ(c.buttons, bit(JogAction::kRecord));
  EXPECT_EQ(c.pressed, bit(JogAction::kRecord));
  c = r.at_ms(25);  // the short report rejected, report 2 ignored
  EXPECT_DOUBLE_EQ(c.velocity_rad_s[0], 60.0 * kRadPerDeg);
  EXPECT_EQ(r.input->counters().rejected, 1u);
  EXPECT_EQ(r.input->counters().ignored, 1u);
  c = r.at_ms(30);
  EXPECT_DOUBLE_EQ(c.velocity_rad_s[0], -60.0 * kRadPerDeg);
  EXPECT_DOUBLE_EQ(c.velocity_rad_s[1], 45.0 * kRadPerDeg * formula(16383.5 / 32767.5, 0.1, 0.3));
  EXPECT_EQ(c.buttons, bit(JogAction::kFaster));
  EXPECT_EQ(c.pressed, bit(JogAction::kFaster));
  EXPECT_EQ(r.at_ms(231).stop, JogStop::kTimeout);
}

// Random bytes of every length into every decoder: nothing is read outside the span (the
// sanitizer build checks), and the reading stays normalised.
TEST(JogDecode, RandomReportsNeverLeaveTheReportOrTheRange) {
  auto rng = test::seeded_rng();
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<std::size_t> length(0, kMaxReportBytes);
  std::vector<JogDecoder> decoders{JogDecoder::spacemouse(ReportLayout::kSpaceMouseSeparate),
                                   JogDecoder::spacemouse(ReportLayout::kSpaceMouseSixAxis),
                                   *JogDecoder::gamepad(pad_mapping())};
  for (int i = 0; i < 20 * test::iterations(); ++i) {
    std::vector<std::uint8_t> report(length(rng));
    for (auto& b : report) b = static_cast<std::uint8_t>(byte(rng));
    if (!report.empty() && i % 2 == 0) report[0] = static_cast<std::uint8_t>(1 + i % 3);  // ids in use
    for (JogDecoder& d : decoders) {
      (void)d.feed(report);
      for (const double a : d.reading().axes) ASSERT_TRUE(a >= -1.0 && a <= 1.0) << a;
    }
  }
  for (const JogDecoder& d : decoders) EXPECT_GT(d.counters().rejected, 0u);
}

TEST(JogDecode, ShortReportsAreRejectedAndLeaveTheReading) {
  JogDecoder d = JogDecoder::spacemouse(ReportLayout::kSpaceMouseSeparate);
  const std::vector<std::uint8_t> good{2, 0x5e, 0x01, 0, 0, 0, 0};
  EXPECT_EQ(d.feed(good), DecodeResult::kAccepted);
  EXPECT_EQ(d.feed(std::span<const std::uint8_t>(good).first(6)), DecodeResult::kRejected);
  EXPECT_EQ(d.feed({}), DecodeResult::kRejected);
  EXPECT_EQ(d.feed(std::vector<std::uint8_t>{3}), DecodeResult::kRejected);
  EXPECT_EQ(d.feed(std::vector<std::uint8_t>{9, 1, 2}), DecodeResult::kIgnored);
  EXPECT_EQ(d.reading().axes[3], 1.0);
  EXPECT_EQ(d.counters().rejected, 3u);
}

TEST(JogDecode, MappingsAndSelectorsAreValidatedOnce) {
  auto bad = [](auto change) {
    GamepadMapping m = pad_mapping();
    change(m);
    const auto v = validate(m);
    return v ? std::string("(valid)") : v.error().what();
  };
  EXPECT_EQ(bad([](GamepadMapping&) {}), "(valid)");
  EXPECT_EQ(bad([](GamepadMapping& m) { m.axes[0].bits = 12; }), "axes[0].bits: must be 8 or 16");
  EXPECT_EQ(bad([](GamepadMapping& m) { m.axes[0].raw_max = 300; }),
            "axes[0].max: must be in 0..255 for an unsigned 8-bit value");
  EXPECT_EQ(bad([](GamepadMapping& m) { m.axes[1].raw_min = 40000; }),
            "axes[1].min: must be in -32768..32767 for a signed 16-bit value");
  EXPECT_EQ(bad([](GamepadMapping& m) { m.axes[0].raw_min = 255; }), "axes[0].max: must be above min");
  EXPECT_EQ(bad([](GamepadMapping& m) { m.axes[1].offset = 63; }),
            "axes[1].offset: must leave the value inside a 64-byte report");
  EXPECT_EQ(bad([](GamepadMapping& m) { m.buttons[1].bit = 8; }), "buttons[1].bit: must be in 0..7");
  EXPECT_EQ(bad([](GamepadMapping& m) { m.axes.clear(); }), "axes: a gamepad mapping needs at least one axis");

  EXPECT_EQ(parse_device_selector("256F:C62E")->id, (UsbId{0x256F, 0xC62E}));
  EXPECT_EQ(parse_device_selector("/dev/hidraw3")->path, "/dev/hidraw3");
  EXPECT_EQ(parse_device_selector("")->kind, DeviceSelector::Kind::kFirstSpaceMouse);
  for (const char* t : {"256f:c62", "256fc62e", "spacemouse", "0x256f:0xc62e", "256f:c62e:1"})
    EXPECT_FALSE(parse_device_selector(t)) << t;
  EXPECT_EQ(to_string(UsbId{0x046D, 0xC626}), "046d:c626");

  EXPECT_EQ(spacemouse_layout({0x256F, 0xC652}), ReportLayout::kSpaceMouseSixAxis);
  EXPECT_EQ(spacemouse_layout({0x046D, 0xC626}), ReportLayout::kSpaceMouseSeparate);
  EXPECT_FALSE(spacemouse_layout({0x046D, 0xC52B}));  // a Logitech receiver, not a SpaceMouse

  JogShaping s;
  s.deadband = 1.0;
  EXPECT_EQ(validate(s).error().what(), "deadband: must be in [0, 1)");
  s = {};
  s.target = JogTarget::kJoints;
  EXPECT_EQ(validate(s).error().what(), "joint_count: must be in 1..6");
}

}  // namespace
}  // namespace qservo::jog
