// Spring: the seed report's own method (§6.3). The curve through the keys that minimises
// tangential curvature on S³ — ½|α| — i.e. ∫|α|², in discrete form:
//   frames q_0..q_M in time, keys held fixed at their times, frames per key interval in
//   proportion to its chord (angle), evenly spaced in time inside the interval;
//   D_j = non-uniform second difference of the frames, κ_j = D_j - (D_j·q_j) q_j;
//   E = Σ_j c_j |κ_j|² with c_j = w_j (h_{j-1} + h_j)/2 (quadrature), w_j = key weight at keys.
// Rest ends: a ghost frame mirroring the first inner frame (zero velocity at the end) enters D.
// Frames are parameterised as unconstrained 4-vectors p_j with q_j = p_j/|p_j| (no penalty
// term needed) and E is minimised by L-BFGS, coarse to fine (1/25, 1/5, all frames), each
// level started from a C2 spline through the previous one. The dense frames are then streamed
// through a C2 spline with rest ends, so the product path is smooth (C2) and analytic.
//
// Cost: linear in keys and frames. E is a sum of local terms (three neighbouring frames), so
// one evaluation is one pass; its stiffness between two keys spans ~frames⁴ per interval, which
// plain L-BFGS pays in iterations (it stopped at its cap, unconverged, from 6 keys up). Scaled
// by the inverse of the banded Hessian of the unprojected energy (see Preconditioner), each
// level converges in about 10 iterations whatever the key count. A level that does not
// converge fails the build with the solver's reason (ErrorKind::kFailed).
//
// Memory (issue 9): at 110 frames per key interval a 10 000-key run has 1.1 M frames. Solved
// at once, the solver's vectors (x, gradients, direction, 3 correction pairs: ~350 B a frame),
// then the C2 rate solve (~440 B a frame) and a C2 segment table (~160 B a frame) peaked at
// ~540 MB. Two changes bound it:
//  - Windows. A run longer than window_core + window_overlap key intervals (SpringOptions:
//    64 + 16) is solved window by window, left to right: each window solves the keys of its
//    core plus window_overlap more (a rest end at its last key), keeps the core's frames and
//    drops the rest. Its left side joins exactly: the last frame before the core is held fixed
//    (the context frame, which enters the curvature at the core's first key), and its C2
//    spline starts kJunctionFrames frames before that key with the previous window's rate
//    there, solving those frames' rates anew, so q, ω and α are continuous where windows
//    meet. Its right side is cut: a change at one key moves the curve by a factor of ~0.27 less
//    per key further on (as a cubic spline's end condition), so the cut moves the core by
//    ~0.27^16 of the rest-end perturbation. Measured (spring_window_test, 150 keys): windows
//    vs the whole-run solve 1.4e-7 rad, the floor of the solves themselves, while the
//    whole-run solve at the default tolerance is 1.2e-6 rad from its own tighter solve (the
//    stop test is relative to E, which grows with the run; a window's is a window's). The
//    transient memory is a window's, a constant; the cost grows by (core + overlap) / core.
//    A run that fits one window is solved exactly as before (one window, rest at both ends).
//  - A compact table. Per frame only its orientation and its C2 rate are kept (56 B); a
//    sample rebuilds the frame segment's cubic from its two end frames (the relative rotation
//    ρ and B w_{i+1} = J(ρ)⁻¹ R(ρ) w_{i+1}, c2_spline.cpp) in a few tens of ns. Frame times
//    are not stored: they are the layout's t_i + Δ_i k / n_i, recomputed the same way.
// A 10 000-key build now peaks at ~69 MB of heap, linear in keys (spring_memory_test).
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <optional>
#include <span>
#include <string>

#include "lbfgs.hpp"
#include "piecewise.hpp"
#include "qservo/rotation/jet_series.hpp"

namespace qservo::detail {
namespace {

constexpr std::array<double, 3> kSpringLevels{25.0, 5.0, 1.0};  // frame-count divisors, coarse to fine
// Converged when the step's predicted decrease is below 1e-12·E (SpringOptions): far above the
// rounding of E (a blocked sum; the solver meets rounding a few iterations later), and the
// frames are then within ~5e-7 rad of a solve to the rounding floor (measured on 30 random keys).

// At most this many times the mean frame count in one key interval (880 at the finest level):
// otherwise a long run that turns in a few of its intervals gives each of them thousands of
// frames, and a window of keys as many frames as the whole run (10 000 keys turning in 100
// intervals: 477 MB, spring_memory_test). 880 frames resolve an interval to 1/880 of its time;
// a run of at most 8 intervals never reaches the cap, so small programs keep their layouts.
constexpr double kMaxFramesPerIntervalFactor = 8.0;

// Frame counts of a run's key intervals at one level: `per_interval` on average, split by
// chord length, at least 2 and at most kMaxFramesPerIntervalFactor · per_interval. Counted over
// the whole run, so that a window lays out its intervals exactly as a solve of the whole run
// would.
std::vector<std::uint32_t> frame_counts(const std::vector<double>& chord, double per_interval) {
  const std::size_t segs = chord.size();
  const double total = std::accumulate(chord.begin(), chord.end(), 0.0);
  const double most = std::max(2.0, std::round(kMaxFramesPerIntervalFactor * per_interval));
  std::vector<std::uint32_t> n(segs);
  for (std::size_t i = 0; i < segs; ++i) {
    const double share = total > 1e-12 ? chord[i] / total : 1.0 / static_cast<double>(segs);
    n[i] =
        static_cast<std::uint32_t>(std::clamp(std::round(per_interval * static_cast<double>(segs) * share), 2.0, most));
  }
  return n;
}

// Time of frame k of n in [t0, t1] (the one expression the layout and the table share).
inline double frame_time(double t0, double t1, std::uint32_t k, std::uint32_t n) noexcept {
  return t0 + (t1 - t0) * static_cast<double>(k) / static_cast<double>(n);
}

struct FrameLayout {
  std::vector<double> t;            // frame times
  std::vector<std::uint8_t> fixed;  // key frames (and the context frame)
  std::vector<double> weight;       // key weight or 1
  std::size_t first_key = 0;        // the run's key at the first key frame
  bool context = false;             // frame 0 is a fixed left neighbour from the previous window
  Quat context_q = Quat::Identity();
};

// The frames of key intervals [a, e) of a run, counts `n`, after an optional context frame.
FrameLayout layout_frames(const Run& run, const std::vector<std::uint32_t>& n, std::size_t a, std::size_t e,
                          double key_weight, const std::optional<std::pair<double, Quat>>& context) {
  FrameLayout f;
  const std::size_t total = std::accumulate(n.begin() + static_cast<std::ptrdiff_t>(a),
                                            n.begin() + static_cast<std::ptrdiff_t>(e), std::size_t{2});
  f.t.reserve(total), f.fixed.reserve(total), f.weight.reserve(total);
  f.first_key = a;
  if (context) {
    f.context = true, f.context_q = context->second;
    f.t.push_back(context->first);
    f.fixed.push_back(true);
    f.weight.push_back(1.0);
  }
  for (std::size_t i = a; i < e; ++i) {
    for (std::uint32_t k = 0; k < n[i]; ++k) {
      f.t.push_back(frame_time(run.t[i], run.t[i + 1], k, n[i]));
      f.fixed.push_back(k == 0);
      f.weight.push_back(k == 0 && i > 0 ? key_weight : 1.0);
    }
  }
  f.t.push_back(run.t[e]);
  f.fixed.push_back(true);
  f.weight.push_back(1.0);
  return f;
}

// The discrete energy over the frames of `layout`; x holds every frame's 4 coefficients
// (fixed frames too; their gradient entries are zeroed).
class SpringEnergy {
 public:
  explicit SpringEnergy(const FrameLayout& layout) : layout_(layout) {
    const std::size_t n = layout.t.size();
    a_.resize(n), b_.resize(n), c_.resize(n), cost_.resize(n);
    for (std::size_t j = 0; j < n; ++j) {
      const double hp = j > 0 ? layout.t[j] - layout.t[j - 1] : layout.t[1] - layout.t[0];
      const double hn = j + 1 < n ? layout.t[j + 1] - layout.t[j] : hp;
      a_[j] = 2.0 / (hp * (hp + hn));
      c_[j] = 2.0 / (hn * (hp + hn));
      b_[j] = -(a_[j] + c_[j]);
      // At a rest end the ghost frame mirrors the first inner frame (zero central velocity),
      // and the end frame gets half the quadrature weight (trapezoid).
      // A context frame (a window's fixed left neighbour, see build_spring) has no term of its
      // own: its curvature involves frames outside the window; it enters its neighbour's.
      double quad = 0.5 * (hp + hn);
      if (j == 0 && !layout.context) c_[j] += a_[j], a_[j] = 0, quad = 0.5 * hn;
      if (j + 1 == n) a_[j] += c_[j], c_[j] = 0, quad = 0.5 * hp;
      cost_[j] = j == 0 && layout.context ? 0.0 : layout.weight[j] * quad;
    }
  }

  // One pass over the frames with a window of three: κ_{j+1} is formed before ∂E/∂q_j needs
  // it, so nothing per frame is stored beyond x and the gradient.
  double operator()(std::span<const double> x, std::span<double> grad) const {
    using V4 = Eigen::Vector4d;
    const std::size_t n = cost_.size();
    double e = 0, block = 0;
    const auto load = [&](std::size_t j, V4& q, double& norm) {
      const Eigen::Map<const V4> p(x.data() + 4 * j);
      norm = p.norm();
      q = p / norm;
    };
    const auto curvature = [&](std::size_t j, const V4* prev, const V4& q, const V4* next, V4& d, double& s, V4& k) {
      d = b_[j] * q;
      if (prev) d += a_[j] * *prev;
      if (next) d += c_[j] * *next;
      s = d.dot(q);
      k = d - s * q;
      block += cost_[j] * k.squaredNorm();
      if ((j & 255) == 255) e += block, block = 0;  // blocked sum: its rounding stays far below the stop test
    };
    V4 q_cur, q_next = V4::Zero(), q_after = V4::Zero(), d_cur, d_next = V4::Zero();
    V4 k_prev = V4::Zero(), k_cur, k_next = V4::Zero();
    double n_cur = 1, n_next = 1, n_after = 1, s_cur = 0, s_next = 0;
    load(0, q_cur, n_cur);
    if (n > 1) load(1, q_next, n_next);
    curvature(0, nullptr, q_cur, n > 1 ? &q_next : nullptr, d_cur, s_cur, k_cur);
    for (std::size_t j = 0; j < n; ++j) {
      if (j + 1 < n) {
        if (j + 2 < n) load(j + 2, q_after, n_after);
        curvature(j + 1, &q_cur, q_next, j + 2 < n ? &q_after : nullptr, d_next, s_next, k_next);
      }
      V4 g = V4::Zero();
      if (!layout_.fixed[j]) {
        // ∂E/∂q_j: through D_{j-1}, D_j, D_{j+1}, and the explicit q_j in κ_j.
        g += 2.0 * cost_[j] * (b_[j] * k_cur - s_cur * d_cur);
        if (j > 0) g += 2.0 * cost_[j - 1] * c_[j - 1] * k_prev;
        if (j + 1 < n) g += 2.0 * cost_[j + 1] * a_[j + 1] * k_next;
        g = (g - q_cur * q_cur.dot(g)) / n_cur;  // through q = p/|p|
      }
      Eigen::Map<V4>(grad.data() + 4 * j) = g;
      q_cur = q_next, q_next = q_after, n_cur = n_next, n_next = n_after;
      k_prev = k_cur, k_cur = k_next, d_cur = d_next, s_cur = s_next;
    }
    return e + block;
  }

  // The preconditioner H0 = M⁻¹ with M = 2 Lᵀ C L, the Hessian of Σ c_j |D_j|² (the energy
  // without the tangent projection; L the second-difference rows a, b, c; C the costs),
  // restricted to the free frames and shared by the 4 coordinates. M's eigenvalues span the
  // stiffness of the shortest and the longest wave between two keys (a factor ~frames⁴ per
  // interval); L-BFGS on M⁻¹-scaled steps converges in a number of iterations that depends on
  // neither the frame nor the key count. M is pentadiagonal: a banded LDLᵀ, O(frames).
  class Preconditioner {
   public:
    explicit Preconditioner(const SpringEnergy& e) {
      const std::size_t n = e.cost_.size();
      // The band of M: m0 = M[i][i], m1 = M[i][i-1], m2 = M[i][i-2].
      std::vector<double> m0(n, 0.0), m1(n, 0.0), m2(n, 0.0);
      for (std::size_t j = 0; j < n; ++j) {  // row j of L touches columns j-1, j, j+1
        const double w = 2.0 * e.cost_[j], a = e.a_[j], b = e.b_[j], c = e.c_[j];
        m0[j] += w * b * b;
        if (j > 0) m0[j - 1] += w * a * a, m1[j] += w * a * b;
        if (j + 1 < n) m0[j + 1] += w * c * c, m1[j + 1] += w * b * c;
        if (j > 0 && j + 1 < n) m2[j + 1] += w * a * c;
      }
      const auto& fixed = e.layout_.fixed;
      for (std::size_t i = 0; i < n; ++i) {
        if (fixed[i]) m0[i] = 1.0, m1[i] = m2[i] = 0.0;
        if (i >= 1 && fixed[i - 1]) m1[i] = 0.0;
        if (i >= 2 && fixed[i - 2]) m2[i] = 0.0;
      }
      // LDLᵀ: l1[i] = L[i][i-1], l2[i] = L[i][i-2].
      d_.assign(n, 0.0), l1_.assign(n, 0.0), l2_.assign(n, 0.0);
      for (std::size_t i = 0; i < n; ++i) {
        if (i >= 2) l2_[i] = m2[i] / d_[i - 2];
        if (i >= 1) l1_[i] = (m1[i] - (i >= 2 ? l2_[i] * d_[i - 2] * l1_[i - 1] : 0.0)) / d_[i - 1];
        d_[i] = m0[i] - (i >= 1 ? l1_[i] * l1_[i] * d_[i - 1] : 0.0) - (i >= 2 ? l2_[i] * l2_[i] * d_[i - 2] : 0.0);
      }
    }

    // v <- M⁻¹ v, the 4 coordinates of each frame interleaved.
    void operator()(std::span<double> v) const noexcept {
      const std::size_t n = d_.size();
      using V4 = Eigen::Map<Eigen::Vector4d>;
      for (std::size_t i = 1; i < n; ++i) {
        V4 vi(v.data() + 4 * i);
        vi -= l1_[i] * V4(v.data() + 4 * (i - 1));
        if (i >= 2) vi -= l2_[i] * V4(v.data() + 4 * (i - 2));
      }
      for (std::size_t i = 0; i < n; ++i) V4(v.data() + 4 * i) /= d_[i];
      for (std::size_t i = n - 1; i-- > 0;) {
        V4 vi(v.data() + 4 * i);
        vi -= l1_[i + 1] * V4(v.data() + 4 * (i + 1));
        if (i + 2 < n) vi -= l2_[i + 2] * V4(v.data() + 4 * (i + 2));
      }
    }

   private:
    std::vector<double> d_, l1_, l2_;
  };

 private:
  const FrameLayout& layout_;
  std::vector<double> a_, b_, c_, cost_;
};

struct LevelResult {
  Run frames;  // the context frame first, when the layout has one
  LbfgsResult solver;
};

// Minimises the energy on `layout`, starting from samples of `start` at the frame times.
LevelResult solve_level(const FrameLayout& layout, const Trajectory& start, const Run& keys,
                        const SpringOptions& options) {
  const std::size_t n = layout.t.size();
  const auto fixed_q = [&, key = layout.first_key](std::size_t j) mutable {
    return j == 0 && layout.context ? layout.context_q : keys.q[key++];
  };
  std::vector<double> x(4 * n);
  Quat prev = layout.context ? layout.context_q : keys.q[layout.first_key];
  {
    auto next_fixed = fixed_q;
    for (std::size_t j = 0; j < n; ++j) {
      Quat q = layout.fixed[j] ? next_fixed(j) : start.sample_velocity(layout.t[j]).q;
      if (dot(prev, q) < 0) q.coeffs() = -q.coeffs();  // keep the frames in one hemisphere chain
      x[4 * j] = q.w(), x[4 * j + 1] = q.x(), x[4 * j + 2] = q.y(), x[4 * j + 3] = q.z();
      prev = q;
    }
  }
  SpringEnergy energy(layout);
  const SpringEnergy::Preconditioner h0(energy);
  LbfgsOptions opt;
  opt.max_iterations = options.max_iterations;
  opt.memory = 3;                // with H0 = M⁻¹ more pairs buy nothing (measured: same iterations with 3, 5 and 8)
  opt.gradient_tolerance = 0.0;  // the predicted decrease is the scale-free test here
  opt.decrease_tolerance = options.decrease_tolerance;
  opt.relative_decrease = 0.0;
  LevelResult out;
  out.solver = minimise_lbfgs(std::span<double>(x), energy, opt, h0);
  out.frames.t = layout.t;
  out.frames.q.reserve(n);
  auto next_fixed = fixed_q;
  for (std::size_t j = 0; j < n; ++j) {
    const Eigen::Vector4d p = Eigen::Map<const Eigen::Vector4d>(x.data() + 4 * j).normalized();
    out.frames.q.push_back(layout.fixed[j] ? next_fixed(j) : Quat(p[0], p[1], p[2], p[3]));
  }
  for (std::size_t j = 1; j < n; ++j)
    if (dot(out.frames.q[j - 1], out.frames.q[j]) < 0) out.frames.q[j].coeffs() = -out.frames.q[j].coeffs();
  return out;
}

// A C2 trajectory through a run (for level starts).
Expected<std::unique_ptr<const Trajectory>> c2_through(const Run& run) {
  return build_c2({Piece{false, 0, 0, Quat::Identity(), run}});
}

// (1 - (θ/2) cot(θ/2)) / θ² as a series in s = θ² (from the Bernoulli numbers): 1/12 + s/720 + ...
constexpr std::array<double, 8> kInverseJacobianSeries{
    1.0 / 12.0, 1.0 / 720.0, 1.0 / 30240.0, 1.0 / 1209600.0, 1.0 / 47900160.0, 691.0 / 1307674368000.0, 0, 0};

// J(ρ)⁻¹ v for the left Jacobian J = I + a [ρ]× + b [ρ]×² of c2_spline.cpp:
// J⁻¹ = I - ½ [ρ]× + c [ρ]×², c = (1 - (θ/2) cot(θ/2)) / θ² (|ρ| = θ < 2π).
Vec3 inverse_jacobian_times(const Vec3& rho, const Vec3& v) noexcept {
  const double s = rho.squaredNorm();
  double c = 0;
  if (s < 0.25) {  // series: truncation < 1e-17; the closed form cancels here
    c = poly(kInverseJacobianSeries, s);
  } else {
    const double th = std::sqrt(s);
    c = (1.0 - 0.5 * th * std::cos(0.5 * th) / std::sin(0.5 * th)) / s;
  }
  const Vec3 rv = rho.cross(v);
  return v - 0.5 * rv + c * rho.cross(rv);
}

// The product: per key interval its frames' range; per frame its orientation and its C2 rate
// (in its own frame, as solve_c2_run's w). A frame segment's cubic is rebuilt on demand with
// the formulas of solve_c2_run; everything else is PiecewiseTrajectory's bucket search, over
// key intervals, then the frame index by arithmetic.
class SpringTrajectory final : public Trajectory {
 public:
  struct Interval {
    double t0 = 0, t1 = 0;
    std::size_t first = 0;    // index of its first frame (a hold: unused)
    std::uint32_t count = 0;  // frame segments; 0 for a hold
    Quat hold_q = Quat::Identity();
  };

  SpringTrajectory(std::vector<double> key_times, std::vector<Interval> intervals, std::vector<Quat> q,
                   std::vector<Vec3> w)
      : intervals_(std::move(intervals)), q_(std::move(q)), w_(std::move(w)) {
    knots_ = std::move(key_times);
    const Interval &front = intervals_.front(), &back = intervals_.back();
    first_ = front.count == 0 ? front.hold_q : q_[front.first];
    last_ = back.count == 0 ? back.hold_q : q_[back.first + back.count];
    const std::size_t buckets = 2 * intervals_.size();
    inv_width_ = static_cast<double>(buckets) / (back.t1 - front.t0);
    table_.resize(buckets + 1);
    std::size_t seg = 0;
    for (std::size_t k = 0; k <= buckets; ++k) {
      const double t = front.t0 + static_cast<double>(k) / inv_width_;
      while (seg + 1 < intervals_.size() && intervals_[seg + 1].t0 <= t) ++seg;
      table_[k] = static_cast<std::uint32_t>(seg);
    }
  }

  [[nodiscard]] TrajectorySample sample(double t) const noexcept override {
    if (!(t > intervals_.front().t0)) return at_rest(first_);  // also catches NaN
    if (t >= intervals_.back().t1) return at_rest(last_);
    const Interval& iv = intervals_[locate(t)];
    return iv.count == 0 ? at_rest(iv.hold_q) : segment(iv, t).eval(t);
  }

  [[nodiscard]] VelocitySample sample_velocity(double t) const noexcept override {
    if (!(t > intervals_.front().t0)) return {first_, Vec3::Zero()};
    if (t >= intervals_.back().t1) return {last_, Vec3::Zero()};
    const Interval& iv = intervals_[locate(t)];
    if (iv.count == 0) return {iv.hold_q, Vec3::Zero()};
    return segment(iv, t).eval_velocity(t);
  }

  [[nodiscard]] Method method() const noexcept override { return Method::kSpring; }

 private:
  // The key interval holding t (start < t < end).
  [[nodiscard]] std::size_t locate(double t) const noexcept {
    const auto k = std::min(table_.size() - 2, static_cast<std::size_t>((t - intervals_.front().t0) * inv_width_));
    std::size_t lo = table_[k], hi = table_[k + 1] + 1;  // the answer is in [lo, hi)
    while (hi - lo > 1) {
      const std::size_t mid = (lo + hi) / 2;
      if (intervals_[mid].t0 <= t)
        lo = mid;
      else
        hi = mid;
    }
    return lo;
  }

  // The frame segment of `iv` holding t (t0 <= t < t1), as solve_c2_run would have made it.
  [[nodiscard]] C2Segment segment(const Interval& iv, double t) const noexcept {
    const std::uint32_t n = iv.count;
    auto k = static_cast<std::uint32_t>(std::clamp((t - iv.t0) / (iv.t1 - iv.t0) * n, 0.0, n - 1.0));
    while (k + 1 < n && frame_time(iv.t0, iv.t1, k + 1, n) <= t) ++k;  // rounding of the guess
    while (k > 0 && frame_time(iv.t0, iv.t1, k, n) > t) --k;
    const double ta = frame_time(iv.t0, iv.t1, k, n), d = frame_time(iv.t0, iv.t1, k + 1, n) - ta;
    const std::size_t f = iv.first + k;
    const Quat rel = q_[f].conjugate() * q_[f + 1];
    const Vec3 rho = 2.0 * quat_log(rel);
    const Vec3& m0 = w_[f];
    const Vec3 m1 = inverse_jacobian_times(rho, rotate(rel, w_[f + 1]));  // B w_{f+1}, B = J(ρ)⁻¹ R(ρ)
    return C2Segment{ta, q_[f], m0, (3.0 * rho / d - 2.0 * m0 - m1) / d, (-2.0 * rho / d + m0 + m1) / (d * d)};
  }

  std::vector<Interval> intervals_;
  std::vector<Quat> q_;
  std::vector<Vec3> w_;
  std::vector<std::uint32_t> table_;
  double inv_width_ = 1.0;
  Quat first_, last_;
};

// A run's state carried from one window to the next.
// A C2 spline's rates depend on the far end of its run by a factor of ~0.27 per frame (even
// spacing; the tridiagonal system of solve_c2_run): 32 frames make that 1e-18.
constexpr std::size_t kJunctionFrames = 32;

struct Junction {
  // The last frames before the window's first key as stored (their rates are not yet, except
  // the first one's): the next window's spline starts at t.front() with that rate, so it
  // solves the rates of these frames and α is continuous across the key where windows meet.
  std::vector<double> t;
  std::vector<Quat> q;
  Vec3 rate = Vec3::Zero();  // the C2 rate at t.front() (its own frame)
};

// Solves key intervals [a, e) of `keys` (a rest end at key e), coarse to fine, and streams the
// frames through a C2 spline; appends the frames of intervals [a, b) to q_out, and the rates
// of all but the last kJunctionFrames of them (after the rates of the incoming junction's
// frames) to w_out; then returns the junction for the window starting at key b (b < e), or
// (b == e) appends key e and the remaining rates. `counts` holds the frame counts per level.
Expected<std::optional<Junction>> solve_window(const Run& keys, const std::array<std::vector<std::uint32_t>, 3>& counts,
                                               std::size_t a, std::size_t b, std::size_t e,
                                               const std::optional<Junction>& in, const SpringOptions& options,
                                               std::vector<Quat>& q_out, std::vector<Vec3>& w_out) {
  Run window_keys;
  window_keys.t.assign(keys.t.begin() + static_cast<std::ptrdiff_t>(a),
                       keys.t.begin() + static_cast<std::ptrdiff_t>(e) + 1);
  window_keys.q.assign(keys.q.begin() + static_cast<std::ptrdiff_t>(a),
                       keys.q.begin() + static_cast<std::ptrdiff_t>(e) + 1);
  auto start = c2_through(window_keys);
  if (!start) return start.error();
  window_keys = Run{};
  std::optional<std::pair<double, Quat>> context;
  if (in) context.emplace(in->t.back(), in->q.back());
  Run frames;
  for (std::size_t level = 0; level < kSpringLevels.size(); ++level) {
    const FrameLayout layout = layout_frames(keys, counts[level], a, e, options.key_weight, context);
    LevelResult solved = solve_level(layout, **start, keys, options);
    *start = nullptr;  // its tables are not needed any more; the next level starts from these frames
    if (solved.solver.status != LbfgsStatus::kConverged)
      return fail("spring: the frame optimisation did not converge (" + std::string(to_string(solved.solver.status)) +
                      " after " + std::to_string(solved.solver.iterations) + " iterations, level " +
                      std::to_string(level + 1) + " of " + std::to_string(kSpringLevels.size()) + ", " +
                      std::to_string(layout.t.size()) + " frames)",
                  ErrorKind::kFailed);
    frames = std::move(solved.frames);
    if (level + 1 < kSpringLevels.size()) {
      start = c2_through(frames);
      if (!start) return start.error();
    }
  }
  // The spline's run: the junction's frames (the context frame is its last), then this
  // window's from key a on.
  const std::size_t lead = in ? in->t.size() : 0;
  if (in) {
    frames.t.erase(frames.t.begin());
    frames.q.erase(frames.q.begin());
    frames.t.insert(frames.t.begin(), in->t.begin(), in->t.end());
    frames.q.insert(frames.q.begin(), in->q.begin(), in->q.end());
  }
  std::vector<C2Slot> slots;
  if (auto error = solve_c2_run(frames, in ? in->rate : Vec3::Zero(), Vec3::Zero(), slots)) return *error;
  // Frames of intervals [a, b): run indices [lead, end); key b is at `end`.
  const std::size_t end =
      lead + std::accumulate(counts.back().begin() + static_cast<std::ptrdiff_t>(a),
                             counts.back().begin() + static_cast<std::ptrdiff_t>(b), std::size_t{0});
  const auto rate = [&](std::size_t j) { return j < slots.size() ? slots[j].segment.a1 : Vec3::Zero(); };
  for (std::size_t j = lead; j < end || (b == e && j == end); ++j) {
    Quat q = frames.q[j];
    if (!q_out.empty() && dot(q_out.back(), q) < 0) q.coeffs() = -q.coeffs();  // one hemisphere chain
    q_out.push_back(q);
  }
  if (b == e) {
    for (std::size_t j = 0; j <= end; ++j) w_out.push_back(rate(j));
    return std::optional<Junction>{};
  }
  const std::size_t held = std::min(kJunctionFrames, end);
  for (std::size_t j = 0; j < end - held; ++j) w_out.push_back(rate(j));
  Junction out;
  out.t.assign(frames.t.begin() + static_cast<std::ptrdiff_t>(end - held),
               frames.t.begin() + static_cast<std::ptrdiff_t>(end));
  out.q.assign(q_out.end() - static_cast<std::ptrdiff_t>(held), q_out.end());  // as stored
  out.rate = rate(end - held);
  return std::optional<Junction>{std::move(out)};
}

}  // namespace

Expected<std::unique_ptr<const Trajectory>> build_spring(const std::vector<Piece>& pieces,
                                                         const SpringOptions& options) {
  using Interval = SpringTrajectory::Interval;
  // Sized once: the frame tables are most of the memory, and a regrowth would copy them.
  std::size_t key_count = 1, interval_count = 0, frame_count = 0;
  for (const Piece& p : pieces) {
    if (p.hold) {
      ++key_count, ++interval_count;
      continue;
    }
    std::vector<double> chord(p.run.t.size() - 1);
    for (std::size_t i = 0; i < chord.size(); ++i) chord[i] = angle_between(p.run.q[i], p.run.q[i + 1]);
    const auto n = frame_counts(chord, options.frames_per_interval / kSpringLevels.back());
    frame_count += std::accumulate(n.begin(), n.end(), std::size_t{1});
    key_count += chord.size(), interval_count += chord.size();
  }
  std::vector<double> key_times;
  std::vector<Interval> intervals;
  std::vector<Quat> q;
  std::vector<Vec3> w;
  key_times.reserve(key_count), intervals.reserve(interval_count), q.reserve(frame_count), w.reserve(frame_count);
  for (const Piece& p : pieces) {
    if (key_times.empty()) key_times.push_back(p.hold ? p.t0 : p.run.t.front());
    if (p.hold) {
      key_times.push_back(p.t1);
      intervals.push_back({p.t0, p.t1, 0, 0, p.q});
      continue;
    }
    const Run& run = p.run;
    const std::size_t segs = run.t.size() - 1;
    key_times.insert(key_times.end(), run.t.begin() + 1, run.t.end());
    std::vector<double> chord(segs);
    for (std::size_t i = 0; i < segs; ++i) chord[i] = angle_between(run.q[i], run.q[i + 1]);
    std::array<std::vector<std::uint32_t>, 3> counts;
    for (std::size_t level = 0; level < kSpringLevels.size(); ++level)
      counts[level] = frame_counts(chord, options.frames_per_interval / kSpringLevels[level]);
    std::size_t first = q.size();
    for (std::size_t i = 0; i < segs; ++i) {
      intervals.push_back({run.t[i], run.t[i + 1], first, counts.back()[i], Quat::Identity()});
      first += counts.back()[i];
    }
    std::optional<Junction> junction;
    const std::size_t core = std::max<std::size_t>(1, options.window_core), overlap = options.window_overlap;
    for (std::size_t a = 0; a < segs;) {
      // The last window takes all that is left when it is no longer than a core and its overlap.
      const std::size_t b = segs - a <= core + overlap ? segs : a + core;
      const std::size_t e = std::min(segs, b + overlap);
      auto solved = solve_window(run, counts, a, b, e, junction, options, q, w);
      if (!solved) return solved.error();
      junction = std::move(*solved);
      a = b;
    }
  }
  return std::unique_ptr<const Trajectory>(
      std::make_unique<SpringTrajectory>(std::move(key_times), std::move(intervals), std::move(q), std::move(w)));
}

}  // namespace qservo::detail
