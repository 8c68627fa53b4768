#pragma once
// Retiming: stretches a program's time, segment by segment, until its joint plan keeps
// every limit of a device, and reports the new duration.
//
// Conventions (tested in tests/core/joint_planner_test.cpp):
//  - A motion segment is the time between a key (after its hold) and the next key. Holds are
//    kept as they are; stretching segment i by f makes it f times longer and moves every
//    later key by the difference. Orientations never change.
//  - Each round plans and checks the program, then stretches only the segments a violation
//    overlaps (a violation during a hold or after the end counts against the motion before
//    it): by the ratio value/limit for velocity, its square root for acceleration (a path
//    taken f times slower needs f times less speed and f² less acceleration), both with a
//    margin, and by value/tolerance clamped to [1.2, 3] for pointing (the lag near a
//    singularity shrinks with speed, but not in a known proportion).
//  - Travel cannot be fixed by time: a travel violation ends retiming at once, unfixed.
//  - Interpolators couple neighbouring segments (Squad's and the C2 spline's tangents depend
//    on the key spacing), so rounds repeat until no violation is left or max_rounds is spent.
#include <vector>

#include "qservo/core/expected.hpp"
#include "qservo/core/joint_planner.hpp"
#include "qservo/core/program.hpp"

namespace qservo {

struct RetimeOptions {
  int max_rounds = 40;  ///< plan-check-stretch rounds before giving up
  double margin = 0.03; ///< stretch by this much more than the ratio asks (discrete effects)
};

struct RetimeResult {
  Program program;                 ///< the retimed program (retime flag cleared)
  std::vector<double> stretch;     ///< per motion segment (key i to key i+1), total factor >= 1
  double original_duration_s = 0.0;
  double duration_s = 0.0;
  int rounds = 0;                  ///< plan-check rounds run
  JointPlan plan;                  ///< the plan of the retimed program
  std::vector<Violation> remaining;  ///< what is still violated; empty when every limit holds

  [[nodiscard]] bool feasible() const noexcept { return remaining.empty(); }
};

/// Retimes `program` (trajectory built with `method`) for `chain`. Errors only when the
/// program cannot be built at all; an unfixable program returns remaining violations.
[[nodiscard]] Expected<RetimeResult> retime(const Program& program, Method method, const KinematicChain& chain,
                                            const PlannerOptions& planner, const RetimeOptions& options = {});

/// The program's end: the last key's time plus its hold [s].
[[nodiscard]] double program_duration(const Program& program) noexcept;

}  // namespace qservo
