// The control loop never touches the heap after start: the counting allocator
// (tests/support/counting_allocator.hpp; Eigen's own allocator guarded by
// EIGEN_RUNTIME_NO_MALLOC, with core, sim and runtime compiled in under it) watches every
// cycle over a whole program with a splice (a second program loaded mid-segment), a pause, a
// goto, a stop mid-move, the whole program again, a world jog and its dead-man stop, and a
// shutdown.
#include <gtest/gtest.h>

#include "runtime/loop_fixture.hpp"
#include "support/counting_allocator.hpp"

namespace qservo {
namespace {
using runtime::CommandKind;
using runtime::LoopState;

TEST(LoopAllocation, NoneAfterStartOverAProgramWithASpliceAndAStop) {
  test::LoopRig rig;
  rig.keep_records = false;  // the test's own bookkeeping would allocate
  rig.records.reserve(1);
  rig.acks.reserve(256);
  const auto demo = rig.plan("programs/demo.yaml", true);
  const auto zenith = rig.plan("programs/zenith_pass.yaml", true);
  long cycles = 0;
  int operator_new = 0, eigen = 0;
  // Runs `seconds` of cycles under watch, popping records into a fixed local.
  auto watched = [&](double seconds) {
    const auto n = static_cast<long>(std::ceil(seconds / rig.period_s()));
    test::start_counting();
    for (long i = 0; i < n; ++i) {
      rig.loop->cycle(rig.clock.t);
      rig.clock.t += DeviceTime{rig.period_ns};
      runtime::CycleRecord r;
      while (rig.loop->records().pop(r)) {
      }
      runtime::CommandAck a;
      while (rig.loop->acks().pop(a)) {
      }
      ++cycles;
    }
    const test::AllocationCount c = test::stop_counting();
    operator_new += c.operator_new;
    eigen += c.eigen;
  };
  auto command = [&](runtime::LoopCommand c) { ASSERT_TRUE(rig.loop->commands().push(c)); };
  runtime::LoopCommand load;
  load.kind = CommandKind::kLoad;
  load.plan = demo.get();
  runtime::LoopCommand start;
  start.kind = CommandKind::kStart;

  watched(0.1);
  command(load);
  command(start);
  watched(4.0);  // approach and into the whip pan
  EXPECT_EQ(rig.loop->state(), LoopState::kPlaying);
  load.plan = zenith.get();
  command(load);  // splice mid-segment
  watched(3.0);
  runtime::LoopCommand pause;
  pause.kind = CommandKind::kPause;
  command(pause);
  watched(1.0);
  pause.kind = CommandKind::kResume;
  command(pause);
  watched(1.0);
  runtime::LoopCommand g;
  g.kind = CommandKind::kGoto;
  g.target_rad = {0.4, 0.1, -0.2};
  command(g);
  watched(0.3);
  runtime::LoopCommand stop;
  stop.kind = CommandKind::kStop;
  command(stop);  // mid-move
  watched(2.0);
  EXPECT_EQ(rig.loop->state(), LoopState::kHolding);
  load.plan = demo.get();
  command(load);
  command(start);
  watched(demo->duration_s + 5.0);  // the whole program again, to the end
  // A jog in the world frame (the Jacobian solve each cycle), then its dead-man stop.
  runtime::LoopCommand jog;
  jog.kind = CommandKind::kJog;
  jog.jog_world = true;
  jog.jog = {0.0, 0.3, 0.2};
  for (int i = 0; i < 5; ++i) {
    command(jog);
    watched(0.1);
  }
  EXPECT_EQ(rig.loop->state(), LoopState::kJogging);
  watched(1.0);
  EXPECT_EQ(rig.loop->state(), LoopState::kHolding);
  runtime::LoopCommand shutdown;
  shutdown.kind = CommandKind::kShutdown;
  command(shutdown);
  watched(1.0);
  EXPECT_TRUE(rig.loop->finished());
  EXPECT_EQ(operator_new, 0) << "over " << cycles << " cycles";
  EXPECT_EQ(eigen, 0) << "over " << cycles << " cycles";
  EXPECT_GT(cycles, 5000);

  // The counters themselves work.
  const test::AllocationCount seen = test::allocations_in([] {
    std::vector<int> v(100, 1);
    test::keep(v.data());
    EXPECT_EQ(v.size(), 100u);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(50);
    EXPECT_EQ(x.size(), 50);
  });
  EXPECT_GT(seen.operator_new, 0);
  EXPECT_GT(seen.eigen, 0);
}

}  // namespace
}  // namespace qservo
