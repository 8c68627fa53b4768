// CiA 402 in core/protocol: the statusword's states, the drive-side transitions one by one, the
// host's enable sequence with its timeout, the object map's checks and the wire budget.
// Statusword values are the spec's patterns (masks 0x4F / 0x6F) with the bits a real drive adds
// (bit 9 remote, bit 4 voltage enabled) set, so the masks are what is tested.
#include "qservo/protocol/cia402.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include "qservo/base/units.hpp"

namespace qservo::cia402 {
namespace {

using namespace std::chrono_literals;

TEST(Cia402State, StatuswordsDecodeToTheirStates) {
  EXPECT_EQ(decode_state(0x0000), State::kNotReadyToSwitchOn);
  EXPECT_EQ(decode_state(0x0250), State::kSwitchOnDisabled);  // remote + voltage bits ignored by the mask
  EXPECT_EQ(decode_state(0x0231), State::kReadyToSwitchOn);
  EXPECT_EQ(decode_state(0x0233), State::kSwitchedOn);
  EXPECT_EQ(decode_state(0x0637), State::kOperationEnabled);  // with target reached
  EXPECT_EQ(decode_state(0x0217), State::kQuickStopActive);
  EXPECT_EQ(decode_state(0x021F), State::kFaultReactionActive);
  EXPECT_EQ(decode_state(0x0218), State::kFault);
  EXPECT_EQ(decode_state(0x0238), State::kFault);  // fault with the quick-stop bit set: still fault (mask 0x4F)
  EXPECT_EQ(decode_state(0x0001), State::kUnknown);
}

TEST(Cia402State, StateBitsAreTheInverseOfDecoding) {
  for (const State s :
       {State::kNotReadyToSwitchOn, State::kSwitchOnDisabled, State::kReadyToSwitchOn, State::kSwitchedOn,
        State::kOperationEnabled, State::kQuickStopActive, State::kFaultReactionActive, State::kFault}) {
    EXPECT_EQ(decode_state(state_bits(s)), s) << to_string(s);
    EXPECT_EQ(decode_state(static_cast<std::uint16_t>(state_bits(s) | kSwRemote | kSwTargetReached)), s);
  }
  EXPECT_NE(state_bits(State::kOperationEnabled) & kSwVoltageEnabled, 0);
  EXPECT_EQ(state_bits(State::kSwitchOnDisabled) & kSwVoltageEnabled, 0);
}

// Each numbered transition of the CiA 402 state machine, and commands a state ignores.
TEST(Cia402Transitions, EveryTransitionByItsCommand) {
  const std::uint16_t shutdown = word(Command::kShutdown);
  const std::uint16_t switch_on = word(Command::kSwitchOn);
  const std::uint16_t enable = word(Command::kEnableOperation);
  const std::uint16_t off = word(Command::kDisableVoltage);
  const std::uint16_t quick = word(Command::kQuickStop);
  struct Row {
    int transition;
    State from;
    std::uint16_t cw;
    State to;
  };
  const Row rows[] = {
      {2, State::kSwitchOnDisabled, shutdown, State::kReadyToSwitchOn},
      {3, State::kReadyToSwitchOn, switch_on, State::kSwitchedOn},
      {4, State::kSwitchedOn, enable, State::kOperationEnabled},
      {5, State::kOperationEnabled, switch_on, State::kSwitchedOn},
      {6, State::kSwitchedOn, shutdown, State::kReadyToSwitchOn},
      {7, State::kReadyToSwitchOn, off, State::kSwitchOnDisabled},
      {7, State::kReadyToSwitchOn, quick, State::kSwitchOnDisabled},
      {8, State::kOperationEnabled, shutdown, State::kReadyToSwitchOn},
      {9, State::kOperationEnabled, off, State::kSwitchOnDisabled},
      {10, State::kSwitchedOn, off, State::kSwitchOnDisabled},
      {10, State::kSwitchedOn, quick, State::kSwitchOnDisabled},
      {11, State::kOperationEnabled, quick, State::kQuickStopActive},
      {12, State::kQuickStopActive, off, State::kSwitchOnDisabled},
      {16, State::kQuickStopActive, enable, State::kOperationEnabled},
      // Commands without a transition leave the state as it is.
      {0, State::kSwitchOnDisabled, switch_on, State::kSwitchOnDisabled},
      {0, State::kSwitchOnDisabled, enable, State::kSwitchOnDisabled},
      {0, State::kFault, shutdown, State::kFault},
      {0, State::kFaultReactionActive, off, State::kFaultReactionActive},
      {0, State::kOperationEnabled, enable, State::kOperationEnabled},
      {0, State::kOperationEnabled, word(Command::kFaultReset), State::kOperationEnabled},
  };
  for (const Row& r : rows)
    EXPECT_EQ(next_state(r.from, r.cw, 0), r.to)
        << "transition " << r.transition << " from " << to_string(r.from) << " with 0x" << std::hex << r.cw;
}

TEST(Cia402Transitions, FaultResetNeedsARisingEdgeOfBit7) {
  EXPECT_EQ(next_state(State::kFault, 0x0080, 0x0000), State::kSwitchOnDisabled);  // 15
  EXPECT_EQ(next_state(State::kFault, 0x0080, 0x0080), State::kFault);             // held high: no edge
  EXPECT_EQ(next_state(State::kFault, 0x0000, 0x0080), State::kFault);             // falling edge
}

TEST(Cia402DriveMachine, FaultReactionThenFaultThenReset) {
  DriveMachine m;
  EXPECT_EQ(m.state(), State::kSwitchOnDisabled);
  m.command(0x06);
  m.command(0x07);
  m.command(0x0F);
  ASSERT_TRUE(m.following());
  EXPECT_TRUE(m.powered());
  m.fault();
  EXPECT_EQ(m.state(), State::kFaultReactionActive);
  EXPECT_TRUE(m.powered());  // the fault reaction brakes with the power stage on
  m.command(0x0080);         // a reset during the reaction does nothing
  EXPECT_EQ(m.state(), State::kFaultReactionActive);
  m.reaction_done();
  EXPECT_EQ(m.state(), State::kFault);
  EXPECT_FALSE(m.powered());
  m.command(0x0080);  // bit 7 was already high: no edge
  EXPECT_EQ(m.state(), State::kFault);
  m.command(0x0000);
  m.command(0x0080);
  EXPECT_EQ(m.state(), State::kSwitchOnDisabled);
}

// The host's sequence from switch on disabled, one confirmed step at a time.
TEST(Cia402Sequencer, EnablesStepByStepEachConfirmedByTheStatusword) {
  Sequencer s(100ms);
  s.begin(Goal::kOperationEnabled, 0ns);
  DriveMachine drive;
  std::vector<std::uint16_t> written;
  std::chrono::nanoseconds t{0};
  for (int cycle = 0; cycle < 10; ++cycle, t += 4ms) {
    const Sequencer::Result r = s.next(t, state_bits(drive.state()));
    if (r.status == SequenceStatus::kDone) break;
    ASSERT_EQ(r.status, SequenceStatus::kInProgress) << to_string(r.status);
    written.push_back(r.controlword);
    drive.command(r.controlword);
  }
  EXPECT_EQ(written, (std::vector<std::uint16_t>{0x06, 0x07, 0x0F}));
  EXPECT_TRUE(drive.following());
  // Disabling: shutdown, once.
  s.begin(Goal::kShutdown, t);
  Sequencer::Result r = s.next(t, state_bits(drive.state()));
  ASSERT_EQ(r.status, SequenceStatus::kInProgress);
  EXPECT_EQ(r.controlword, 0x06);
  drive.command(r.controlword);
  EXPECT_EQ(s.next(t + 4ms, state_bits(drive.state())).status, SequenceStatus::kDone);
  EXPECT_EQ(drive.state(), State::kReadyToSwitchOn);
}

TEST(Cia402Sequencer, AStepNotConfirmedInTimeNamesTheStepAndTheStateReached) {
  Sequencer s(100ms);
  s.begin(Goal::kOperationEnabled, 0ns);
  const std::uint16_t ready = state_bits(State::kReadyToSwitchOn);  // a drive that never switches on
  EXPECT_EQ(s.next(0ms, ready).status, SequenceStatus::kInProgress);
  EXPECT_EQ(s.next(100ms, ready).status, SequenceStatus::kInProgress);  // exactly at the timeout: still waiting
  const Sequencer::Result r = s.next(101ms, ready);
  EXPECT_EQ(r.status, SequenceStatus::kTimedOut);
  EXPECT_EQ(r.step, Command::kSwitchOn);
  EXPECT_EQ(r.reached, State::kReadyToSwitchOn);
  EXPECT_STREQ(to_string(r.step), "switch on");
}

TEST(Cia402Sequencer, AFaultNeedsTheOperatorsReset) {
  Sequencer s;
  s.begin(Goal::kOperationEnabled, 0ns);
  EXPECT_EQ(s.next(0ms, state_bits(State::kFault)).status, SequenceStatus::kFault);
  EXPECT_EQ(s.next(0ms, state_bits(State::kFaultReactionActive)).status, SequenceStatus::kFault);
  // Quick stop active leaves by disable voltage, then the normal sequence.
  const Sequencer::Result r = s.next(0ms, state_bits(State::kQuickStopActive));
  EXPECT_EQ(r.controlword, word(Command::kDisableVoltage));
}

Profile three_drives() {
  Profile p;
  p.drives = {{1, 364.0888889, 364.0888889}, {2, 364.0888889, 364.0888889}, {3, -364.0888889, 364.0888889}};
  return p;
}

TEST(Cia402Layout, DefaultsSplitTheCycleAndAProcessImageIsOneFc23) {
  Profile p = three_drives();
  auto l = layout(p, 3);
  ASSERT_TRUE(l) << l.error().what();
  EXPECT_EQ(l->write.start, kTargetPositionIndex);
  EXPECT_EQ(l->write.count, 2);
  EXPECT_EQ(l->read.start, kStatuswordIndex);
  EXPECT_EQ(l->read.count, kVelocityActualIndex + 2 - kStatuswordIndex);  // the span, gaps read and ignored
  EXPECT_FALSE(l->fc23);
  EXPECT_EQ(l->transactions(), 2);

  p.objects.statusword = 100;
  p.objects.position_actual = 101;
  p.objects.velocity_actual = 103;
  p.objects.target_position = 110;
  p.objects.velocity_offset = 112;
  l = layout(p, 3);
  ASSERT_TRUE(l) << l.error().what();
  EXPECT_TRUE(l->fc23);
  EXPECT_EQ(l->write.count, 4);
  EXPECT_EQ(l->read.count, 5);
  p.fc23 = false;  // a drive without FC23
  EXPECT_FALSE(layout(p, 3)->fc23);
}

TEST(Cia402Layout, BadRowsAreRefusedWithTheirField) {
  struct Case {
    const char* what;
    void (*edit)(Profile&);
    const char* field;
  };
  const Case cases[] = {
      {"a unit id twice", [](Profile& p) { p.drives[2].unit_id = 1; }, "axes[2].unit_id"},
      {"unit id 0", [](Profile& p) { p.drives[0].unit_id = 0; }, "axes[0].unit_id"},
      {"unit id 248", [](Profile& p) { p.drives[1].unit_id = 248; }, "axes[1].unit_id"},
      {"counts 0", [](Profile& p) { p.drives[1].counts_per_deg = 0.0; }, "axes[1].counts_per_deg"},
      {"counts NaN", [](Profile& p) { p.drives[1].counts_per_deg = std::nan(""); }, "axes[1].counts_per_deg"},
      {"velocity counts inf",
       [](Profile& p) { p.drives[0].velocity_counts_per_dps = std::numeric_limits<double>::infinity(); },
       "axes[0].velocity_counts_per_dps"},
      {"two objects on one register", [](Profile& p) { p.objects.statusword = p.objects.controlword; },
       "objects.statusword"},
      {"an int32 half over another", [](Profile& p) { p.objects.target_position = kPositionActualIndex + 1; },
       "objects.target_position"},
      {"velocity offset apart from the target", [](Profile& p) { p.objects.velocity_offset = kVelocityOffsetIndex; },
       "objects.velocity_offset"},
      {"a read span over 125 registers", [](Profile& p) { p.objects.velocity_actual = 40000; }, "objects"},
      {"past register 65535", [](Profile& p) { p.objects.position_actual = 65535; }, "objects.position_actual"},
  };
  for (const Case& c : cases) {
    Profile p = three_drives();
    c.edit(p);
    auto l = layout(p, 3);
    ASSERT_FALSE(l) << c.what;
    EXPECT_EQ(l.error().field, c.field) << c.what << ": " << l.error().what();
  }
  Profile p = three_drives();
  EXPECT_EQ(layout(p, 2).error().field, "axes");  // a row per axis
}

// The wire budget by hand: one FC23 writing 4 and reading 5 registers at 115200 8N1 is a
// 21-byte request (unit, function, 2+2+2+2 address and counts, byte count, 8 data bytes, CRC)
// and a 15-byte reply (unit, function, byte count, 10 data bytes, CRC): 36 characters of 10
// bits, 3.125 ms, plus two 1.75 ms gaps = 6.625 ms per drive; three drives 19.875 ms, 50.3 Hz.
TEST(Cia402WireBudget, ThreeDrivesOnOneLine) {
  Profile p = three_drives();
  p.objects.statusword = 100;
  p.objects.position_actual = 101;
  p.objects.velocity_actual = 103;
  p.objects.target_position = 110;
  p.objects.velocity_offset = 112;
  const CycleLayout l = *layout(p, 3);
  const codec::CharFormat f{115200, 'N', 8, 1};
  const codec::WireCycle c = drive_cycle(l, f);
  EXPECT_EQ(c.request_bytes, 21u);
  EXPECT_EQ(c.reply_bytes, 15u);
  EXPECT_NEAR(c.time_s, 6.625e-3, 1e-9);
  EXPECT_NEAR(wire_limit_hz(l, 3, f), 1.0 / 19.875e-3, 1e-6);

  TransportSpec rtu;
  rtu.kind = TransportKind::kModbusRtu;
  rtu.device = "/dev/ttyUSB0";
  EXPECT_TRUE(check_rate(l, 3, rtu, 50.0));
  auto refused = check_rate(l, 3, rtu, 60.0);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().field, "rate_hz");
  EXPECT_NE(refused.error().message.find("50.3 Hz"), std::string::npos) << refused.error().message;
  TransportSpec tcp;
  tcp.kind = TransportKind::kModbusTcp;
  EXPECT_TRUE(check_rate(l, 3, tcp, 1000.0));  // no wire limit on TCP
}

TEST(Cia402Scaling, CountsRoundSaturateAndReverse) {
  const double cpd = 364.0888889;
  EXPECT_EQ(to_counts(90.0 * kRadPerDeg, cpd), 32768);
  EXPECT_EQ(to_counts(-90.0 * kRadPerDeg, -cpd), 32768);  // a negative scale reverses the axis
  EXPECT_NEAR(from_counts(32768, cpd), 90.0 * kRadPerDeg, 1e-7);
  EXPECT_EQ(to_counts(1e12, cpd), std::numeric_limits<std::int32_t>::max());
  EXPECT_EQ(to_counts(-1e12, cpd), std::numeric_limits<std::int32_t>::min());
}

}  // namespace
}  // namespace qservo::cia402
