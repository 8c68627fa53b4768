// C2 rotation-vector cubic spline.
//
// Per segment i, q(τ) = q_i · exp(r(τ)/2), τ = t - t_i, with r a cubic rotation vector in the
// frame of q_i: r(0) = 0, r(Δ_i) = ρ_i = rotvec(q_i* q_{i+1}). In that frame the angular
// velocity is ω = J(r) ṙ, with J the left Jacobian of SO(3),
//   J(r) = I + a(θ) [r]× + b(θ) [r]×²,  a = (1 - cos θ)/θ²,  b = (θ - sin θ)/θ³,  θ = |r|,
// and the angular acceleration α = J(r) r̈ + dJ[ṙ] ṙ, where
//   dJ[v] v = (r·v) (a'/θ · r×v + b'/θ · r×(r×v)) + b · v×(r×v).
// Let w_k be the angular rate at key k in key k's frame. Then ṙ_i(0) = w_i and
// ṙ_i(Δ_i) = B_i w_{i+1} with B_i = J(ρ_i)⁻¹ R(ρ_i), which fixes each cubic (Hermite).
// Continuity of α at an interior key k, written in key k's frame, is linear in w except for
// the dJ term (R_{k-1} = R(ρ_{k-1}), C = R_{k-1}ᵀ J(ρ_{k-1}); uses J(ρ)ρ = R(ρ)ρ = ρ):
//   (2/Δ_{k-1}) C w_{k-1} + 4 (1/Δ_{k-1} + 1/Δ_k) w_k + (2/Δ_k) B_k w_{k+1}
//     = 6 ρ_{k-1}/Δ_{k-1}² + 6 ρ_k/Δ_k² - R_{k-1}ᵀ dJ_{k-1}[B_{k-1} w_k] B_{k-1} w_k.
// It is solved by Newton's method (the dJ term is quadratic in w_k), each step a
// block-tridiagonal solve (diagonally dominant: |4(1/Δa + 1/Δb)| > 2/Δa + 2/Δb, and the dJ
// term's derivative is small against it), until the rates move less than 1e-13 (1 + |w|). This is the formulation
// behind scipy's RotationSpline, which fixes the end rates at the first and last segment's mean rates; qservo fixes
// them at zero (rest).
#include <array>
#include <cmath>
#include <cstdio>

#include "piecewise.hpp"
#include "qservo/rotation/conversions.hpp"
#include "qservo/rotation/jet_series.hpp"

namespace qservo::detail {
namespace {

using Mat3 = Eigen::Matrix3d;

// Taylor series in s = θ² of a, b, a'/θ and b'/θ: (-1)^k/(2k+2)!, (-1)^k/(2k+3)!,
// 2(k+1)(-1)^(k+1)/(2k+4)!, 2(k+1)(-1)^(k+1)/(2k+5)!.
struct JacobianSeries {
  std::array<double, 12> a{}, b{}, da{}, db{};  // 10 terms, padded for poly()
};
constexpr JacobianSeries make_series() {
  JacobianSeries s;
  auto fact = [](int n) {
    double f = 1;
    for (int i = 2; i <= n; ++i) f *= i;
    return f;
  };
  for (int k = 0; k < 10; ++k) {
    const double sign = (k % 2) ? -1.0 : 1.0;
    const auto i = static_cast<std::size_t>(k);
    s.a[i] = sign / fact(2 * k + 2);
    s.b[i] = sign / fact(2 * k + 3);
    s.da[i] = -2.0 * (k + 1) * sign / fact(2 * k + 4);
    s.db[i] = -2.0 * (k + 1) * sign / fact(2 * k + 5);
  }
  return s;
}
constexpr JacobianSeries kSeries = make_series();

// a, b, a'/θ, b'/θ at θ² = s, and the half-angle sine and cosine of θ.
struct JacobianTerms {
  double a, b, da, db, half_sin_over_theta, half_cos;
};
// Below θ² = 0.25 the series (10 terms, truncation < 1e-22) replace the closed forms, whose
// cancellation would cost ~1e-16/θ⁴ there.
JacobianTerms jacobian_terms(double s) noexcept {
  const double th = std::sqrt(s);
  const double hs = std::sin(0.5 * th), hc = std::cos(0.5 * th);
  JacobianTerms j{};
  j.half_cos = hc;
  if (s < 0.25) {
    j.a = poly(kSeries.a, s);
    j.b = poly(kSeries.b, s);
    j.da = poly(kSeries.da, s);
    j.db = poly(kSeries.db, s);
    j.half_sin_over_theta = 0.5 * poly(kSincTaylor, 0.25 * s);  // sin(θ/2)/θ = ½ sinc(θ/2)
  } else {
    const double sin_th = 2.0 * hs * hc, cos_th = hc * hc - hs * hs;
    j.a = (1.0 - cos_th) / s;
    j.b = (th - sin_th) / (s * th);
    j.da = (sin_th / th - 2.0 * j.a) / s;
    j.db = (j.a - 3.0 * j.b) / s;
    j.half_sin_over_theta = hs / th;
  }
  return j;
}

Mat3 skew(const Vec3& v) {
  Mat3 m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

Mat3 left_jacobian(const Vec3& r, const JacobianTerms& j) {
  const Mat3 k = skew(r);
  return Mat3::Identity() + j.a * k + j.b * k * k;
}

// The rate iteration contracts because the dJ term is small against the diagonally dominant
// linear part; it stops below this change.
constexpr double kC2RateTolerance = 1e-13;  // on |Δw| / (1 + |w|), per component

// dJ[v] v at r.
Vec3 jacobian_rate_term(const Vec3& r, const Vec3& v, const JacobianTerms& j) noexcept {
  const Vec3 rv = r.cross(v);
  return r.dot(v) * (j.da * rv + j.db * r.cross(rv)) + j.b * v.cross(rv);
}

// The derivative of dJ[v] v in v at r: with K = [r]×, M = a'/θ K + b'/θ K²,
// dJ[v] v = (r·v) M v + b v × (K v), so its derivative is M v rᵀ + (r·v) M + b ([v]× K - [K v]×).
Mat3 jacobian_rate_term_derivative(const Vec3& r, const Vec3& v, const JacobianTerms& j) noexcept {
  const Mat3 k = skew(r);
  const Mat3 m = j.da * k + j.db * k * k;
  return (m * v) * r.transpose() + r.dot(v) * m + j.b * (skew(v) * k - skew(r.cross(v)));
}

}  // namespace

VelocitySample C2Segment::eval_velocity(double t) const noexcept {
  const double tau = t - t0;
  const Vec3 r = ((a3 * tau + a2) * tau + a1) * tau;
  const Vec3 rd = (3.0 * a3 * tau + 2.0 * a2) * tau + a1;
  const double s = r.squaredNorm();
  double a = 0, b = 0, half_sin_over_theta = 0, half_cos = 0;
  if (s < 0.25) {  // series only: no square root, no transcendental call
    a = poly(kSeries.a, s);
    b = poly(kSeries.b, s);
    half_cos = poly(kCosTaylor, 0.25 * s);
    half_sin_over_theta = 0.5 * poly(kSincTaylor, 0.25 * s);
  } else {
    const double th = std::sqrt(s);
    double hs = 0;
    sincos_small(0.5 * th, hs, half_cos);
    a = 2.0 * hs * hs / s;                      // (1 - cos θ)/θ²
    b = (th - 2.0 * hs * half_cos) / (s * th);  // (θ - sin θ)/θ³
    half_sin_over_theta = hs / th;
  }
  const Vec3 xyz = half_sin_over_theta * r;
  const Vec3 rv = r.cross(rd);
  return {qi * Quat(half_cos, xyz.x(), xyz.y(), xyz.z()), rotate(qi, Vec3(rd + a * rv + b * r.cross(rv)))};
}

TrajectorySample C2Segment::eval(double t) const noexcept {
  const double tau = t - t0;
  const Vec3 r = ((a3 * tau + a2) * tau + a1) * tau;
  const Vec3 rd = (3.0 * a3 * tau + 2.0 * a2) * tau + a1;
  const Vec3 rdd = 6.0 * a3 * tau + 2.0 * a2;
  const JacobianTerms j = jacobian_terms(r.squaredNorm());
  const Vec3 xyz = j.half_sin_over_theta * r;
  const Quat e(j.half_cos, xyz.x(), xyz.y(), xyz.z());
  const auto jac = [&](const Vec3& v) {
    const Vec3 rv = r.cross(v);
    return Vec3(v + j.a * rv + j.b * r.cross(rv));
  };
  const Vec3 omega = jac(rd);
  const Vec3 alpha = jac(rdd) + jacobian_rate_term(r, rd, j);
  return {qi * e, rotate(qi, omega), rotate(qi, alpha)};
}

std::optional<Error> solve_c2_run(const Run& run, const Vec3& rate_first, const Vec3& rate_last,
                                  std::vector<C2Slot>& slots, int max_iterations) {
  const std::size_t n = run.q.size();
  const std::size_t segs = n - 1;
  // Per segment: what the iteration reads on every step, computed once (the series or the
  // closed forms of J's coefficients cost a square root and a sincos each).
  struct SegmentTerms {
    double dt;
    Vec3 rho;
    Mat3 rot, b;  // R(ρ) and B = J(ρ)⁻¹ R(ρ)
    JacobianTerms j;
  };
  std::vector<SegmentTerms> seg(segs);
  for (std::size_t i = 0; i < segs; ++i) {
    SegmentTerms& g = seg[i];
    g.dt = run.t[i + 1] - run.t[i];
    const Quat rel = run.q[i].conjugate() * run.q[i + 1];
    g.rho = 2.0 * quat_log(rel);  // keys are aligned, so |ρ| <= π
    g.rot = rel.toRotationMatrix();
    g.j = jacobian_terms(g.rho.squaredNorm());
    g.b = left_jacobian(g.rho, g.j).partialPivLu().solve(g.rot);
  }
  std::vector<Vec3> w(n, Vec3::Zero());
  w.front() = rate_first;
  w.back() = rate_last;

  const std::size_t m = n - 2;  // unknowns w_1 .. w_{n-2}
  if (m > 0) {
    // Equation e (key k = e + 1): lower L_e (of w_{k-1}), diagonal 4 (1/Δ_{k-1} + 1/Δ_k) I plus
    // the dJ term, which depends on w_k alone, upper U_e = (2/Δ_k) B_k (of w_{k+1}). Solved by
    // Newton's method: F(w) = 0 with F_e = L_e w_{k-1} + D_e w_k + U_e w_{k+1} + N_e(w_k) - rhs_e,
    // N_e(w) = R_{k-1}ᵀ dJ_{k-1}[B_{k-1} w] B_{k-1} w; its Jacobian is block-tridiagonal with the
    // diagonal D_e + R_{k-1}ᵀ G B_{k-1} (G the derivative of dJ[v] v in v), factored on every
    // step: D'_e = D_e - L_e D'_{e-1}⁻¹ U_{e-1}, keeping D'_e⁻¹ for the back substitution. From w = 0
    // (N = 0: the first step is the linear solve) it converges quadratically: 5 or 6 steps
    // where the fixed-point iteration on N took about 30 (1000 keys, 0.7 rad steps).
    struct Equation {
      Mat3 lower, dinv;
      Vec3 rhs0, y;
    };
    std::vector<Equation> eq(m);  // freed before the output is written (scope)
    for (std::size_t e = 0; e < m; ++e) {
      const std::size_t k = e + 1;
      const SegmentTerms &sa = seg[k - 1], &sb = seg[k];
      Equation& q = eq[e];
      q.lower = (2.0 / sa.dt) * sa.rot.transpose() * left_jacobian(sa.rho, sa.j);
      q.rhs0 = 6.0 * sa.rho / (sa.dt * sa.dt) + 6.0 * sb.rho / (sb.dt * sb.dt);
      if (e == 0) q.rhs0 -= q.lower * w.front();  // known end rates move to the right-hand side
      if (e + 1 == m) q.rhs0 -= (2.0 / sb.dt) * sb.b * w.back();
    }
    double change = 0.0;
    int iteration = 0;
    for (; iteration < max_iterations; ++iteration) {
      change = 0.0;
      for (std::size_t e = 0; e < m; ++e) {  // F and the Jacobian at w, factored, forward sweep
        const std::size_t k = e + 1;
        const SegmentTerms &sa = seg[k - 1], &sb = seg[k];
        Equation& q = eq[e];
        const double diagonal = 4.0 * (1.0 / sa.dt + 1.0 / sb.dt);
        const Vec3 v = sa.b * w[k];  // ṙ_{k-1}(Δ)
        Vec3 f = diagonal * w[k] + sa.rot.transpose() * jacobian_rate_term(sa.rho, v, sa.j) - q.rhs0;
        if (e > 0) f += q.lower * w[k - 1];
        if (e + 1 < m) f += (2.0 / sb.dt) * (sb.b * w[k + 1]);
        Mat3 dprime =
            diagonal * Mat3::Identity() + sa.rot.transpose() * jacobian_rate_term_derivative(sa.rho, v, sa.j) * sa.b;
        q.y = f;
        if (e > 0) {
          const Mat3 ld = q.lower * eq[e - 1].dinv;
          dprime -= ld * ((2.0 / sa.dt) * sa.b);  // U_{e-1} = (2/Δ_{k-1}) B_{k-1}
          q.y -= ld * eq[e - 1].y;
        }
        q.dinv = dprime.inverse();
      }
      Vec3 step_next = Vec3::Zero();  // the Newton step of w_{k+1}
      for (std::size_t e = m; e-- > 0;) {
        Vec3 rhs = eq[e].y;
        if (e + 1 < m) rhs -= (2.0 / seg[e + 1].dt) * (seg[e + 1].b * step_next);
        const Vec3 step = eq[e].dinv * rhs;
        const Vec3 next = w[e + 1] - step;
        const double moved = (step.cwiseAbs().array() / (1.0 + next.cwiseAbs().array())).maxCoeff();
        if (std::isnan(moved) || moved > change) change = moved;  // a NaN sticks (std::max would drop it)
        w[e + 1] = next;
        step_next = step;
      }
      if (change < kC2RateTolerance) break;
    }
    // Not converged (or NaN): the rates do not make α continuous, so the curve is not what
    // the method promises; say so rather than stream it.
    if (!(change < kC2RateTolerance)) {
      char text[160];
      std::snprintf(text, sizeof text,
                    "c2: the angular rates at the keys did not converge (%d iterations, last relative change %.2g)",
                    iteration, change);
      return fail(text, ErrorKind::kFailed);
    }
  }

  // Appended in place (no intermediate table: at spring's frame counts every table counts);
  // capacity grows geometrically when the caller did not reserve.
  if (slots.capacity() < slots.size() + segs) slots.reserve(std::max(2 * slots.capacity(), slots.size() + segs));
  for (std::size_t i = 0; i < segs; ++i) {
    const double d = seg[i].dt;
    const Vec3 m0 = w[i], m1 = seg[i].b * w[i + 1], rho = seg[i].rho;
    slots.push_back(
        {false, Quat::Identity(),
         C2Segment{run.t[i], run.q[i], m0, (3.0 * rho / d - 2.0 * m0 - m1) / d, (-2.0 * rho / d + m0 + m1) / (d * d)}});
  }
  return std::nullopt;
}

Expected<std::unique_ptr<const Trajectory>> build_c2(const std::vector<Piece>& pieces) {
  return build_piecewise<C2Segment>(
      Method::kC2, pieces,
      [](const Run& r, std::vector<C2Slot>& slots, std::vector<double>& bounds) -> std::optional<Error> {
        if (auto error = solve_c2_run(r, Vec3::Zero(), Vec3::Zero(), slots)) return error;
        bounds.insert(bounds.end(), r.t.begin() + 1, r.t.end());
        return std::nullopt;
      });
}

}  // namespace qservo::detail
