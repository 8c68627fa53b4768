#pragma once
// Internal to core's interpolators: how a program splits into pieces, and the table-driven
// trajectory that every method shares.
//
// A validated program is a sequence of pieces: *runs* of moving segments and *holds*.
// Every run starts and ends at rest (the program's ends, or the ends of a hold), so each
// method interpolates each run on its own with rest-to-rest end conditions.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "qservo/core/quat_jet.hpp"
#include "qservo/core/trajectory.hpp"

namespace qservo::detail {

struct Run {
  std::vector<double> t;  ///< >= 2 strictly increasing knot times [s]
  std::vector<Quat> q;    ///< hemisphere-aligned unit quaternions
};

struct Piece {
  bool hold = false;
  double t0 = 0, t1 = 0;  ///< hold: its interval
  Quat q;                 ///< hold: its orientation
  Run run;                ///< !hold
};

/// Splits a validated program into runs and holds, in time order.
std::vector<Piece> decompose(const Program& program);

/// The rest state at q.
inline TrajectorySample at_rest(const Quat& q) noexcept { return {q, Vec3::Zero(), Vec3::Zero()}; }

/// A trajectory made of one segment per knot interval. Segment types provide
/// `TrajectorySample eval(double t) const noexcept`; hold intervals are stored as such.
template <class Segment>
class PiecewiseTrajectory final : public Trajectory {
 public:
  struct Slot {
    bool hold = false;
    Quat hold_q = Quat::Identity();
    Segment segment{};
  };

  PiecewiseTrajectory(Method method, std::vector<double> knots, std::vector<Slot> slots)
      : method_(method), slots_(std::move(slots)) {
    knots_ = std::move(knots);
    first_ = slots_.front().hold ? slots_.front().hold_q : slots_.front().segment.eval(knots_.front()).q;
    last_ = slots_.back().hold ? slots_.back().hold_q : slots_.back().segment.eval(knots_.back()).q;
  }

  [[nodiscard]] TrajectorySample sample(double t) const noexcept override {
    if (!(t > knots_.front())) return at_rest(first_);  // also catches NaN
    if (t >= knots_.back()) return at_rest(last_);
    const auto it = std::upper_bound(knots_.begin(), knots_.end(), t);
    const Slot& s = slots_[static_cast<std::size_t>(it - knots_.begin()) - 1];
    return s.hold ? at_rest(s.hold_q) : s.segment.eval(t);
  }
  [[nodiscard]] Method method() const noexcept override { return method_; }

 private:
  Method method_;
  std::vector<Slot> slots_;
  Quat first_, last_;
};

/// Builds a PiecewiseTrajectory by asking `build_run(run, slots_out)` to append one slot per
/// interval of each run; holds are appended here.
template <class Segment, class BuildRun>
std::unique_ptr<const Trajectory> build_piecewise(Method method, const std::vector<Piece>& pieces, BuildRun&& build_run) {
  using Traj = PiecewiseTrajectory<Segment>;
  std::vector<double> knots;
  std::vector<typename Traj::Slot> slots;
  for (const Piece& p : pieces) {
    if (p.hold) {
      if (knots.empty()) knots.push_back(p.t0);
      knots.push_back(p.t1);
      slots.push_back({true, p.q, Segment{}});
    } else {
      if (knots.empty()) knots.push_back(p.run.t.front());
      knots.insert(knots.end(), p.run.t.begin() + 1, p.run.t.end());
      build_run(p.run, slots);
    }
  }
  return std::make_unique<Traj>(method, std::move(knots), std::move(slots));
}

/// End shaping for methods without end conditions of their own: a time warp h(τ) on the first
/// and last segment of a run, with h' = 0 at a rest end and h' = 1 where the segment meets the
/// next one, so the path is unchanged and interior segments stay exactly the method's.
enum class Warp : std::uint8_t {
  kLinear = 0,  ///< interior segment: h = τ
  kStart = 1,   ///< rest at τ = 0: h = 2τ² - τ³
  kEnd = 2,     ///< rest at τ = 1: h = 1 - 2(1-τ)² + (1-τ)³
  kBoth = 3,    ///< rest at both ends: h = 3τ² - 2τ³
};

inline Warp warp_for(std::size_t segment, std::size_t segments) noexcept {
  const bool first = segment == 0, last = segment + 1 == segments;
  return first && last ? Warp::kBoth : first ? Warp::kStart : last ? Warp::kEnd : Warp::kLinear;
}

/// h and its time derivatives for τ = (t - t0)/dt.
inline ScalarJet warp_jet(Warp w, double t, double t0, double dt) noexcept {
  const double k = 1.0 / dt;
  const double u = (t - t0) * k;
  switch (w) {
    case Warp::kLinear: return {u, k, 0.0};
    case Warp::kStart: return {u * u * (2.0 - u), (4.0 * u - 3.0 * u * u) * k, (4.0 - 6.0 * u) * k * k};
    case Warp::kEnd: {
      const double r = 1.0 - u;
      return {1.0 - r * r * (2.0 - r), (4.0 * r - 3.0 * r * r) * k, -(4.0 - 6.0 * r) * k * k};
    }
    case Warp::kBoth: return {u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u) * k, (6.0 - 12.0 * u) * k * k};
  }
  return {u, k, 0.0};
}

// Method builders (one file each). Each takes a validated program's pieces.
std::unique_ptr<const Trajectory> build_slerp(const std::vector<Piece>& pieces);
std::unique_ptr<const Trajectory> build_nlerp(const std::vector<Piece>& pieces);
std::unique_ptr<const Trajectory> build_euler_linear(const std::vector<Piece>& pieces);

/// Squad end conditions: rest (zero ω, the product's) or plain s = q (MATH.md reference figures).
enum class SquadEnds : std::uint8_t { kRest = 0, kPlain = 1 };
/// Control point rule: interval-weighted (C1 for any spacing) or Shoemake's classic s_i.
enum class SquadTangents : std::uint8_t { kWeighted = 0, kShoemake = 1 };
std::unique_ptr<const Trajectory> build_squad(const std::vector<Piece>& pieces, SquadTangents tangents, SquadEnds ends);

}  // namespace qservo::detail
