#pragma once
// Internal to core's interpolators: how a program splits into pieces, and the table-driven
// trajectory that every method shares.
//
// A validated program is a sequence of pieces: *runs* of moving segments and *holds*.
// Every run starts and ends at rest (the program's ends, or the ends of a hold), so each
// method interpolates each run on its own with rest-to-rest end conditions.
#include <algorithm>
#include <cstdint>
#include <optional>
#include <type_traits>
#include <vector>

#include "qservo/interpolation/trajectory.hpp"
#include "qservo/rotation/quat_jet.hpp"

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

/// q, ω and α of a unit quaternion jet: ω = 2 q̇ q*, α = vec(2 q̈ q*) (quat_jet.hpp).
inline TrajectorySample to_sample(const QuatJet& q) noexcept {
  const Quat qc = q.v.conjugate();
  return {q.v, 2.0 * (q.d * qc).vec(), 2.0 * (q.dd * qc).vec()};
}

/// The rest state at q.
inline TrajectorySample at_rest(const Quat& q) noexcept { return {q, Vec3::Zero(), Vec3::Zero()}; }

/// A trajectory made of segments, each with its own start time. Segment types provide
/// `TrajectorySample eval(double t) const noexcept`; hold intervals are stored as such.
/// Segment boundaries (`bounds_`) may be denser than the key times (spring streams through
/// its dense frames).
template <class Segment>
class PiecewiseTrajectory final : public Trajectory {
 public:
  struct Slot {
    bool hold = false;
    Quat hold_q = Quat::Identity();
    Segment segment{};
  };

  PiecewiseTrajectory(Method method, std::vector<double> key_times, std::vector<double> bounds, std::vector<Slot> slots)
      : method_(method), bounds_(std::move(bounds)), slots_(std::move(slots)) {
    knots_ = std::move(key_times);
    first_ = slots_.front().hold ? slots_.front().hold_q : slots_.front().segment.eval(bounds_.front()).q;
    last_ = slots_.back().hold ? slots_.back().hold_q : slots_.back().segment.eval(bounds_.back()).q;
    // Bucket table: bucket k starts at start + k·width; table_[k] is the segment holding it.
    const std::size_t buckets = 2 * slots_.size();
    inv_width_ = static_cast<double>(buckets) / (bounds_.back() - bounds_.front());
    table_.resize(buckets + 1);
    std::size_t seg = 0;
    for (std::size_t k = 0; k <= buckets; ++k) {
      const double t = bounds_.front() + static_cast<double>(k) / inv_width_;
      while (seg + 1 < slots_.size() && bounds_[seg + 1] <= t) ++seg;
      table_[k] = static_cast<std::uint32_t>(seg);
    }
  }

  [[nodiscard]] TrajectorySample sample(double t) const noexcept override {
    if (!(t > bounds_.front())) return at_rest(first_);  // also catches NaN
    if (t >= bounds_.back()) return at_rest(last_);
    const Slot& s = slots_[locate(t)];
    return s.hold ? at_rest(s.hold_q) : s.segment.eval(t);
  }

  [[nodiscard]] VelocitySample sample_velocity(double t) const noexcept override {
    if (!(t > bounds_.front())) return {first_, Vec3::Zero()};
    if (t >= bounds_.back()) return {last_, Vec3::Zero()};
    const Slot& s = slots_[locate(t)];
    if (s.hold) return {s.hold_q, Vec3::Zero()};
    if constexpr (requires { s.segment.eval_velocity(t); }) {
      return s.segment.eval_velocity(t);
    } else {
      const TrajectorySample full = s.segment.eval(t);
      return {full.q, full.omega};
    }
  }

  [[nodiscard]] Method method() const noexcept override { return method_; }

 private:
  // The segment holding t (start < t < end): the bucket narrows it to a few candidates.
  [[nodiscard]] std::size_t locate(double t) const noexcept {
    const auto k = std::min(table_.size() - 2, static_cast<std::size_t>((t - bounds_.front()) * inv_width_));
    std::size_t lo = table_[k], hi = table_[k + 1] + 1;  // the answer is in [lo, hi)
    while (hi - lo > 1) {
      const std::size_t mid = (lo + hi) / 2;
      if (bounds_[mid] <= t)
        lo = mid;
      else
        hi = mid;
    }
    return lo;
  }

  Method method_;
  std::vector<double> bounds_;
  std::vector<Slot> slots_;
  std::vector<std::uint32_t> table_;
  double inv_width_ = 1.0;
  Quat first_, last_;
};

/// Builds a PiecewiseTrajectory: `build_run(run, slots_out, bounds_out)` appends, for each
/// segment of a run, its slot and its end time; holds are appended here. A `build_run` that
/// can fail returns std::optional<Error> (the error, or nullopt), and then so does the build
/// (as an Expected); one that cannot returns void.
template <class Segment, class BuildRun>
auto build_piecewise(Method method, const std::vector<Piece>& pieces, BuildRun&& build_run) {
  using Traj = PiecewiseTrajectory<Segment>;
  using RunResult =
      std::invoke_result_t<BuildRun&, const Run&, std::vector<typename Traj::Slot>&, std::vector<double>&>;
  constexpr bool kCanFail = !std::is_void_v<RunResult>;
  using Result =
      std::conditional_t<kCanFail, Expected<std::unique_ptr<const Trajectory>>, std::unique_ptr<const Trajectory>>;
  // Sized once: a build of n keys writes each table once, with no regrowth copies (the
  // reallocations and their fresh pages were most of a Squad build's time).
  std::size_t knots = 1;
  for (const Piece& p : pieces) knots += p.hold ? 1 : p.run.t.size() - 1;
  std::vector<double> keys, bounds;
  std::vector<typename Traj::Slot> slots;
  keys.reserve(knots);
  bounds.reserve(knots);
  slots.reserve(knots - 1);
  for (const Piece& p : pieces) {
    const double start = p.hold ? p.t0 : p.run.t.front();
    if (keys.empty()) {
      keys.push_back(start);
      bounds.push_back(start);
    }
    if (p.hold) {
      keys.push_back(p.t1);
      bounds.push_back(p.t1);
      slots.push_back({true, p.q, Segment{}});
      continue;
    }
    keys.insert(keys.end(), p.run.t.begin() + 1, p.run.t.end());
    if constexpr (kCanFail) {
      if (std::optional<Error> error = build_run(p.run, slots, bounds)) return Result(std::move(*error));
    } else {
      build_run(p.run, slots, bounds);
    }
  }
  return Result(std::unique_ptr<const Trajectory>(
      std::make_unique<Traj>(method, std::move(keys), std::move(bounds), std::move(slots))));
}

/// The common case: one segment per knot interval of the run, made by `make(run, i)`.
template <class Segment, class MakeSegment>
std::unique_ptr<const Trajectory> build_per_interval(Method method, const std::vector<Piece>& pieces,
                                                     MakeSegment&& make) {
  using Slot = typename PiecewiseTrajectory<Segment>::Slot;
  return build_piecewise<Segment>(method, pieces,
                                  [&](const Run& r, std::vector<Slot>& slots, std::vector<double>& bounds) {
                                    for (std::size_t i = 0; i + 1 < r.t.size(); ++i) {
                                      slots.push_back({false, Quat::Identity(), make(r, i)});
                                      bounds.push_back(r.t[i + 1]);
                                    }
                                  });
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

/// Squad end conditions: rest (zero ω, the product's) or plain s = q (docs/reference/interpolation.md reference
/// figures).
enum class SquadEnds : std::uint8_t { kRest = 0, kPlain = 1 };
/// Control point rule: interval-weighted (C1 for any spacing) or Shoemake's classic s_i.
enum class SquadTangents : std::uint8_t { kWeighted = 0, kShoemake = 1 };
std::unique_ptr<const Trajectory> build_squad(const std::vector<Piece>& pieces, SquadTangents tangents, SquadEnds ends);

/// C2 rotation-vector cubic: per segment q(τ) = q_i exp(r_i(τ)/2) with r_i a cubic, the rates
/// at interior keys solved so that α is continuous. Rates are in each key's own frame.
struct C2Segment {
  double t0 = 0;
  Quat qi = Quat::Identity();
  Vec3 a1 = Vec3::Zero(), a2 = Vec3::Zero(), a3 = Vec3::Zero();  // r(τ) = a1 τ + a2 τ² + a3 τ³

  [[nodiscard]] TrajectorySample eval(double t) const noexcept;
  [[nodiscard]] VelocitySample eval_velocity(double t) const noexcept;
};
/// Solves one run with the given angular rates at its first and last key (zero for rest).
using C2Slot = PiecewiseTrajectory<C2Segment>::Slot;
/// Appends one slot per knot interval of the run to `slots`. Fails (and appends nothing) when
/// the rate iteration does not converge: α would not be continuous, so the curve would not be
/// what the method promises.
/// The rate iteration is Newton's method: 5 or 6 steps to 1e-13 on 0.7 rad key steps (a
/// fixed-point iteration took about 30); 100 is the most it may take.
inline constexpr int kC2MaxIterations = 100;
std::optional<Error> solve_c2_run(const Run& run, const Vec3& rate_first, const Vec3& rate_last,
                                  std::vector<C2Slot>& slots, int max_iterations = kC2MaxIterations);
Expected<std::unique_ptr<const Trajectory>> build_c2(const std::vector<Piece>& pieces);

/// Spring: dense frames minimising Σ |tangential second difference|², keys fixed, then a C2
/// spline through the frames. `frames_per_interval` is the mean frame count per key interval.
struct SpringOptions {
  double frames_per_interval = 110.0;
  double key_weight = 1.2;
  int max_iterations = 1000;  ///< per level; about 10 are needed (a level that hits it fails the build)
  /// Long runs are solved in windows of `window_core` key intervals plus `window_overlap` more
  /// (spring.cpp); a run of at most their sum is one window, solved whole.
  std::size_t window_core = 64;
  std::size_t window_overlap = 16;
  /// Each level stops when the step's predicted decrease is below this fraction of E.
  double decrease_tolerance = 1e-12;
};
Expected<std::unique_ptr<const Trajectory>> build_spring(const std::vector<Piece>& pieces,
                                                         const SpringOptions& options);

}  // namespace qservo::detail
