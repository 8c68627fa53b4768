// The line of simulated CiA 402 drives on a simulated clock: request PDUs in, reply PDUs out,
// time passed in. Covers the state machine on the wire, CSP following in counts, the mode
// gate, faults per unit, the fault reset and the address rules.
#include "qservo/sim/cia402_line.hpp"

#include <gtest/gtest.h>

#include <array>

#include "sim/cia402_fixtures.hpp"

namespace qservo::sim {
namespace {
using namespace qservo::test;
using cia402::State;
namespace obj = cia402;

constexpr std::uint16_t kCw = obj::kControlwordIndex, kSw = obj::kStatuswordIndex, kErr = obj::kErrorCodeIndex,
                        kMode = obj::kModesOfOperationIndex, kDisplay = obj::kModesOfOperationDisplayIndex,
                        kPos = obj::kPositionActualIndex, kVel = obj::kVelocityActualIndex,
                        kTarget = obj::kTargetPositionIndex;
constexpr std::array<std::uint8_t, 3> kUnits{1, 2, 3};

struct Reply {
  Answer answer;
  Bytes pdu;
  [[nodiscard]] bool exception() const { return !pdu.empty() && (pdu[0] & 0x80) != 0; }
  [[nodiscard]] std::uint8_t code() const { return pdu.size() > 1 ? pdu[1] : 0; }
  [[nodiscard]] std::uint16_t reg(std::size_t i) const {
    return static_cast<std::uint16_t>((pdu[2 + 2 * i] << 8) | pdu[3 + 2 * i]);
  }
};

class Cia402LineTest : public ::testing::Test {
 protected:
  void SetUp() override { make({}); }
  void make(const FaultPlan& plan, cia402::Profile profile = wrist_profile()) {
    auto l = Cia402Line::create(wrist_model(), SimParams{}, profile, plan);
    ASSERT_TRUE(l) << l.error().what();
    line = std::move(*l);
  }
  Reply run(std::uint8_t unit, const Bytes& pdu) {
    Reply r;
    std::array<std::uint8_t, kMaxPduBytes> out{};
    r.answer = line->execute(unit, pdu, t, out);
    r.pdu.assign(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(r.answer.size));
    return r;
  }
  std::uint16_t read1(std::uint8_t unit, std::uint16_t addr) {
    const Reply r = run(unit, fc03(addr, 1));
    EXPECT_FALSE(r.exception()) << "reading " << addr;
    return r.exception() ? 0xFFFF : r.reg(0);
  }
  std::int32_t read32(std::uint8_t unit, std::uint16_t addr) {
    const Reply r = run(unit, fc03(addr, 2));
    return static_cast<std::int32_t>((std::uint32_t{r.reg(0)} << 16) | r.reg(1));
  }
  State state(std::uint8_t unit) { return obj::decode_state(read1(unit, kSw)); }
  void write_cw(std::uint8_t unit, obj::Command c) { EXPECT_FALSE(run(unit, fc06(kCw, obj::word(c))).exception()); }
  void pass(std::chrono::nanoseconds d) {
    t += d;
    line->advance(t);
  }
  void enable(std::uint8_t unit) {
    EXPECT_FALSE(run(unit, fc06(kMode, obj::kModeCsp)).exception());
    write_cw(unit, obj::Command::kShutdown);
    EXPECT_EQ(state(unit), State::kReadyToSwitchOn);
    write_cw(unit, obj::Command::kSwitchOn);
    EXPECT_EQ(state(unit), State::kSwitchedOn);
    write_cw(unit, obj::Command::kEnableOperation);
    EXPECT_EQ(state(unit), State::kOperationEnabled);
  }

  std::unique_ptr<Cia402Line> line;
  DeviceTime t{0};
};

TEST_F(Cia402LineTest, EveryUnitWalksTheEnableSequence) {
  for (const std::uint8_t u : kUnits) {
    EXPECT_EQ(state(u), State::kSwitchOnDisabled);
    EXPECT_EQ(read1(u, kSw), obj::state_bits(State::kSwitchOnDisabled));
    enable(u);
    EXPECT_EQ(read1(u, kDisplay), obj::kModeCsp) << "writing the mode sets the display";
  }
  // The record the simulator logs from: every step of every unit, in order.
  std::array<Cia402Transition, 32> tr{};
  const std::size_t n = line->take_transitions(tr);
  ASSERT_EQ(n, 9u);
  for (std::size_t u = 0; u < 3; ++u) {
    EXPECT_EQ(tr[3 * u].unit, u + 1);
    EXPECT_EQ(tr[3 * u].from, State::kSwitchOnDisabled);
    EXPECT_EQ(tr[3 * u].to, State::kReadyToSwitchOn);
    EXPECT_EQ(tr[3 * u + 1].to, State::kSwitchedOn);
    EXPECT_EQ(tr[3 * u + 2].to, State::kOperationEnabled);
  }
  EXPECT_EQ(line->take_transitions(tr), 0u);
}

TEST_F(Cia402LineTest, ThePowerStageIsOnOnlyFromSwitchedOn) {
  write_cw(1, obj::Command::kShutdown);
  EXPECT_EQ(read1(1, kSw) & obj::kSwVoltageEnabled, 0) << "ready to switch on: power stage off";
  write_cw(1, obj::Command::kSwitchOn);
  EXPECT_NE(read1(1, kSw) & obj::kSwVoltageEnabled, 0);
  write_cw(1, obj::Command::kDisableVoltage);
  EXPECT_EQ(state(1), State::kSwitchOnDisabled);
  EXPECT_EQ(state(2), State::kSwitchOnDisabled) << "other units are untouched";
}

TEST_F(Cia402LineTest, CspTargetsMoveTheAxisInCountsWithTheSignOfTheScale) {
  for (const std::uint8_t u : kUnits) enable(u);
  // 10° on a1 and a3 (a3 reversed: -100 counts per degree), -20° on a2.
  const std::int32_t c1 = obj::to_counts(10 * kRadPerDeg, kCountsPerDeg);
  const std::int32_t c2 = obj::to_counts(-20 * kRadPerDeg, kCountsPerDeg);
  EXPECT_EQ(run(1, fc16(kTarget, i32(c1))).pdu, (Bytes{0x10, 0x60, 0x7A, 0x00, 0x02}));
  (void)run(2, fc16(kTarget, i32(c2)));
  (void)run(3, fc16(kTarget, i32(-1000)));
  pass(2s);
  EXPECT_NEAR(line->axis(0).position_rad(), 10 * kRadPerDeg, 1e-4);
  EXPECT_NEAR(line->axis(1).position_rad(), -20 * kRadPerDeg, 1e-4);
  EXPECT_NEAR(line->axis(2).position_rad(), 10 * kRadPerDeg, 1e-3) << "-1000 counts at -100/deg is +10 deg";
  EXPECT_NEAR(read32(1, kPos), c1, 1);
  EXPECT_NEAR(read32(2, kPos), c2, 1);
  EXPECT_NEAR(read32(3, kPos), -1000, 1);
  EXPECT_NE(read1(1, kSw) & obj::kSwTargetReached, 0) << "at rest on the target";
  EXPECT_EQ(read32(1, kVel), 0);
  // While moving: velocity_actual in counts/s, with the scale's sign, and no target reached.
  (void)run(3, fc16(kTarget, i32(0)));
  pass(50ms);
  EXPECT_GT(read32(3, kVel), 0) << "moving toward -10 deg on a reversed axis: counts rise";
  EXPECT_EQ(read1(3, kSw) & obj::kSwTargetReached, 0);
}

TEST_F(Cia402LineTest, OneFc23CarriesTheCycle) {
  enable(1);
  const std::int32_t c = obj::to_counts(5 * kRadPerDeg, kCountsPerDeg);
  std::vector<std::uint16_t> w = i32(c);
  const std::vector<std::uint16_t> off = i32(0);
  w.insert(w.end(), off.begin(), off.end());
  const std::uint16_t span = kVel + 2 - kSw;  // statusword .. velocity_actual
  Reply r;
  for (int k = 0; k < 100; ++k) {
    r = run(1, fc23(kSw, span, kTarget, w));
    pass(10ms);
  }
  ASSERT_FALSE(r.exception());
  ASSERT_EQ(r.pdu[1], 2 * span);
  EXPECT_EQ(obj::decode_state(r.reg(0)), State::kOperationEnabled);
  EXPECT_EQ(r.reg(1), 0) << "a gap inside the read span reads as 0";
  const std::size_t pos = kPos - kSw;
  EXPECT_NEAR(static_cast<std::int32_t>((std::uint32_t{r.reg(pos)} << 16) | r.reg(pos + 1)), c, 1);
}

TEST_F(Cia402LineTest, VelocityOffsetIsFeedforward) {
  enable(1);
  // A ramp at 20 °/s streamed every 10 ms with its velocity as the offset: tracked with
  // almost no lag, the velocity reported in counts/s.
  const double v_dps = 20.0;
  std::vector<std::uint16_t> w;
  for (int k = 1; k <= 50; ++k) {
    const double deg = v_dps * 0.01 * k;
    w = i32(obj::to_counts(deg * kRadPerDeg, kCountsPerDeg));
    const std::vector<std::uint16_t> off = i32(static_cast<std::int32_t>(std::lround(v_dps * kCountsPerDeg)));
    w.insert(w.end(), off.begin(), off.end());
    (void)run(1, fc16(kTarget, w));
    pass(10ms);
  }
  // CSP holds each target until the next: sampled at a cycle's end, the speed is that of the
  // stream within the demand's catch-up.
  EXPECT_NEAR(read32(1, kVel), v_dps * kCountsPerDeg, 0.15 * v_dps * kCountsPerDeg);
  EXPECT_NEAR(line->axis(0).position_rad(), 10 * kRadPerDeg, 0.3 * kRadPerDeg);
}

TEST_F(Cia402LineTest, NotInCspTheAxisDoesNotFollow) {
  write_cw(1, obj::Command::kShutdown);
  write_cw(1, obj::Command::kSwitchOn);
  write_cw(1, obj::Command::kEnableOperation);
  EXPECT_EQ(state(1), State::kOperationEnabled);
  EXPECT_EQ(read1(1, kDisplay), 0) << "no mode written";
  (void)run(1, fc16(kTarget, i32(obj::to_counts(10 * kRadPerDeg, kCountsPerDeg))));
  pass(1s);
  EXPECT_NEAR(line->axis(0).position_rad(), 0.0, 1e-6);
  EXPECT_EQ(read1(1, kSw) & obj::kSwTargetReached, 0);
  EXPECT_FALSE(run(1, fc06(kMode, 1)).exception());  // profile position: not this drive's mode
  pass(1s);
  EXPECT_NEAR(line->axis(0).position_rad(), 0.0, 1e-6);
  EXPECT_FALSE(run(1, fc06(kMode, obj::kModeCsp)).exception());
  pass(1s);
  EXPECT_NEAR(line->axis(0).position_rad(), 10 * kRadPerDeg, 1e-4);
}

TEST_F(Cia402LineTest, QuickStopDeceleratesAndHolds) {
  enable(1);
  (void)run(1, fc16(kTarget, i32(obj::to_counts(90 * kRadPerDeg, kCountsPerDeg))));
  pass(300ms);
  ASSERT_GT(std::abs(line->axis(0).velocity_rad_s()), 10 * kRadPerDeg);
  write_cw(1, obj::Command::kQuickStop);
  EXPECT_EQ(state(1), State::kQuickStopActive);
  pass(1s);
  const double held = line->axis(0).position_rad();
  EXPECT_LT(std::abs(line->axis(0).velocity_rad_s()), 1e-3);
  pass(1s);
  EXPECT_NEAR(line->axis(0).position_rad(), held, 1e-6);
  EXPECT_LT(held, 80 * kRadPerDeg);
  write_cw(1, obj::Command::kDisableVoltage);
  EXPECT_EQ(state(1), State::kSwitchOnDisabled);
}

TEST_F(Cia402LineTest, AnInjectedFaultHitsItsUnitOnlyAndResets) {
  FaultPlan plan;
  plan.drive_fault_at = 500ms;
  plan.fault_unit = 2;
  make(plan);
  for (const std::uint8_t u : kUnits) enable(u);
  (void)run(2, fc16(kTarget, i32(obj::to_counts(-80 * kRadPerDeg, kCountsPerDeg))));  // a2: -90..30 deg
  pass(490ms);
  EXPECT_EQ(state(2), State::kOperationEnabled);
  pass(11ms);
  EXPECT_EQ(state(2), State::kFaultReactionActive) << "the axis was moving: it brakes first";
  EXPECT_EQ(read1(2, kErr), static_cast<std::uint16_t>(Cia402Error::kDriveFault));
  pass(1s);
  EXPECT_EQ(state(2), State::kFault) << "at rest: fault, power stage off";
  EXPECT_EQ(read1(2, kSw) & obj::kSwVoltageEnabled, 0);
  EXPECT_GT(line->axis(1).position_rad(), -79 * kRadPerDeg) << "stopped short of the target";
  for (const std::uint8_t u : {std::uint8_t{1}, std::uint8_t{3}}) {
    EXPECT_EQ(state(u), State::kOperationEnabled) << "unit " << int(u);
    EXPECT_EQ(read1(u, kErr), 0);
  }
  // Controlwords other than a reset's rising edge leave the fault.
  write_cw(2, obj::Command::kEnableOperation);
  EXPECT_EQ(state(2), State::kFault);
  write_cw(2, obj::Command::kDisableVoltage);
  write_cw(2, obj::Command::kFaultReset);
  EXPECT_EQ(state(2), State::kSwitchOnDisabled);
  EXPECT_EQ(read1(2, kErr), 0);
  enable(2);
}

TEST_F(Cia402LineTest, FaultOnEveryDriveWithUnitZero) {
  FaultPlan plan;
  plan.drive_fault_at = 10ms;
  make(plan);
  pass(20ms);
  for (const std::uint8_t u : kUnits) {
    EXPECT_EQ(state(u), State::kFault) << "unpowered: the reaction ends at once";
    EXPECT_EQ(read1(u, kErr), 0x2310);
  }
}

TEST_F(Cia402LineTest, ATargetBeyondTheTravelIsALimitFault) {
  enable(2);  // a2: -90..30 deg
  (void)run(2, fc16(kTarget, i32(obj::to_counts(40 * kRadPerDeg, kCountsPerDeg))));
  pass(5ms);
  EXPECT_TRUE(obj::is_fault(state(2)));
  EXPECT_EQ(read1(2, kErr), static_cast<std::uint16_t>(Cia402Error::kTravelLimit));
}

TEST_F(Cia402LineTest, AFollowingErrorTripsWithItsCode) {
  SimParams weak;
  weak.torque_limit_nm = 0.001;  // too weak to follow its own profile
  auto l = Cia402Line::create(wrist_model(), weak, wrist_profile());
  ASSERT_TRUE(l);
  line = std::move(*l);
  enable(1);
  (void)run(1, fc16(kTarget, i32(obj::to_counts(90 * kRadPerDeg, kCountsPerDeg))));
  pass(2s);
  EXPECT_TRUE(obj::is_fault(state(1)));
  EXPECT_EQ(read1(1, kErr), static_cast<std::uint16_t>(Cia402Error::kFollowingError));
  EXPECT_NE(read1(1, kSw) & obj::kSwFollowingError, 0);
}

TEST_F(Cia402LineTest, AddressRules) {
  const auto code = [&](const Bytes& pdu) {
    const Reply r = run(1, pdu);
    return r.exception() ? r.code() : 0;
  };
  constexpr std::uint8_t kAddr = 0x02;
  EXPECT_EQ(code(fc06(kSw, 0)), kAddr) << "statusword is read-only";
  EXPECT_EQ(code(fc06(kErr, 0)), kAddr);
  EXPECT_EQ(code(fc06(kDisplay, 8)), kAddr);
  EXPECT_EQ(code(fc16(kPos, {0, 0})), kAddr);
  EXPECT_EQ(code(fc16(kVel, {0, 0})), kAddr);
  EXPECT_EQ(code(fc06(kSw + 1, 0)), kAddr) << "a gap is not writable";
  EXPECT_EQ(code(fc03(kSw + 1, 1)), 0) << "a gap inside the read span reads";
  EXPECT_EQ(code(fc03(kVel + 2, 1)), kAddr) << "past the read span";
  EXPECT_EQ(code(fc03(0, 1)), kAddr);
  EXPECT_EQ(code(fc03(kTarget - 1, 1)), kAddr) << "between objects, outside the read span";
  EXPECT_EQ(code(fc03(kCw, 2)), 0) << "controlword and statusword together";
  EXPECT_EQ(code(fc03(kErr, 3)), 0);
  EXPECT_EQ(code(fc03(kSw, 2, 0x04)), 0) << "FC04 reads the same registers";
  EXPECT_EQ(code(Bytes{0x01, 0x00, 0x00, 0x00, 0x01}), 0x01) << "FC01 is not served";
  // A write refused whole: the controlword in it does not act.
  EXPECT_EQ(code(fc16(kCw, {obj::word(obj::Command::kShutdown), 0})), kAddr);
  EXPECT_EQ(state(1), State::kSwitchOnDisabled);
  // FC23 writes first, then reads: the reply shows the state the write made.
  const Reply r = run(1, fc23(kCw, 2, kCw, {obj::word(obj::Command::kShutdown)}));
  ASSERT_FALSE(r.exception());
  EXPECT_EQ(r.reg(0), obj::word(obj::Command::kShutdown));
  EXPECT_EQ(obj::decode_state(r.reg(1)), State::kReadyToSwitchOn);
}

TEST_F(Cia402LineTest, LowWordFirstProfilesSwapTheWords) {
  cia402::Profile p = wrist_profile();
  p.word_order = WordOrder::kLowFirst;
  make({}, p);
  const Reply r = run(1, fc16(kTarget, {0xF000, 0xFFFF}));  // -4096: low word 0xF000, then 0xFFFF
  ASSERT_FALSE(r.exception());
  const Reply back = run(1, fc03(kTarget, 2));
  EXPECT_EQ(back.reg(0), 0xF000);
  EXPECT_EQ(back.reg(1), 0xFFFF);
  enable(1);
  pass(1s);
  EXPECT_NEAR(line->axis(0).position_rad(), obj::from_counts(-4096, kCountsPerDeg), 1e-4);
}

TEST_F(Cia402LineTest, BroadcastExecutesOnEveryUnitWithoutReply) {
  const Reply r = run(0, fc06(kCw, obj::word(obj::Command::kShutdown)));
  EXPECT_EQ(r.answer.kind, AnswerKind::kNoAnswer);
  EXPECT_TRUE(r.pdu.empty());
  for (const std::uint8_t u : kUnits) EXPECT_EQ(state(u), State::kReadyToSwitchOn);
  EXPECT_FALSE(line->serves(4));
  EXPECT_FALSE(line->sole_unit());
}

TEST_F(Cia402LineTest, FrozenFeedbackKeepsPositionsStatusStaysLive) {
  FaultPlan plan;
  plan.freeze_feedback_at = 100ms;
  make(plan);
  enable(1);
  (void)run(1, fc16(kTarget, i32(obj::to_counts(10 * kRadPerDeg, kCountsPerDeg))));
  pass(1s);
  EXPECT_EQ(read32(1, kPos), read32(1, kPos));
  EXPECT_LT(read32(1, kPos), obj::to_counts(5 * kRadPerDeg, kCountsPerDeg));
  EXPECT_NEAR(line->axis(0).position_rad(), 10 * kRadPerDeg, 1e-4) << "the axis moved";
  write_cw(1, obj::Command::kShutdown);
  EXPECT_EQ(state(1), State::kReadyToSwitchOn);
}

TEST(Cia402LineCreate, RefusesWhatLayoutRefusesAndUnknownFaultUnits) {
  cia402::Profile p = wrist_profile();
  p.drives[1].unit_id = 1;
  auto dup = Cia402Line::create(wrist_model(), SimParams{}, p);
  ASSERT_FALSE(dup);
  EXPECT_NE(dup.error().field.find("unit_id"), std::string::npos) << dup.error().what();
  FaultPlan plan;
  plan.fault_unit = 9;
  auto bad = Cia402Line::create(wrist_model(), SimParams{}, wrist_profile(), plan);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().field, "fault_unit");
}

}  // namespace
}  // namespace qservo::sim
