#include "qservo/core/quat_jet.hpp"

#include <array>
#include <cmath>

namespace qservo {
namespace {

Quat add(const Quat& a, const Quat& b) noexcept { return Quat(a.coeffs() + b.coeffs()); }
Quat scale(double k, const Quat& a) noexcept { return Quat(k * a.coeffs()); }
Quat pure(const Vec3& v) noexcept { return Quat(0.0, v.x(), v.y(), v.z()); }

// Taylor coefficients in s = θ² of sin(θ)/θ: (-1)^k / (2k+1)!.
constexpr std::array<double, 10> sinc_coefficients() {
  std::array<double, 10> c{};
  double f = 1.0;  // (2k+1)!
  for (int k = 0; k < 10; ++k) {
    if (k > 0) f *= (2.0 * k) * (2.0 * k + 1.0);
    c[static_cast<std::size_t>(k)] = ((k % 2) ? -1.0 : 1.0) / f;
  }
  return c;
}
constexpr auto kSinc = sinc_coefficients();

// Taylor coefficients in x = 1 - w of φ = acos(w)/√(1-w²): c_0 = 1, c_k = c_{k-1} k/(2k+1).
constexpr std::array<double, 16> phi_coefficients() {
  std::array<double, 16> c{};
  c[0] = 1.0;
  for (int k = 1; k < 16; ++k) c[static_cast<std::size_t>(k)] = c[static_cast<std::size_t>(k - 1)] * k / (2.0 * k + 1.0);
  return c;
}
constexpr auto kPhi = phi_coefficients();

// Value, first and second derivative of a power series Σ c_k x^k at x (Horner).
template <std::size_t N>
void series3(const std::array<double, N>& c, double x, double& f, double& f1, double& f2) noexcept {
  f = 0, f1 = 0, f2 = 0;
  for (std::size_t k = N; k-- > 0;) {
    f2 = f2 * x + 2.0 * f1;
    f1 = f1 * x + f;
    f = f * x + c[k];
  }
}

}  // namespace

QuatJet operator*(const QuatJet& a, const QuatJet& b) noexcept {
  QuatJet r;
  r.v = a.v * b.v;
  r.d = add(a.d * b.v, a.v * b.d);
  r.dd = add(add(a.dd * b.v, scale(2.0, a.d * b.d)), a.v * b.dd);
  return r;
}

QuatJet operator*(const Quat& a, const QuatJet& b) noexcept { return {a * b.v, a * b.d, a * b.dd}; }

QuatJet conjugate(const QuatJet& a) noexcept { return {a.v.conjugate(), a.d.conjugate(), a.dd.conjugate()}; }

Vec3Jet operator*(const ScalarJet& g, const Vec3Jet& v) noexcept {
  return {g.v * v.v, g.d * v.v + g.v * v.d, g.dd * v.v + 2.0 * g.d * v.d + g.v * v.dd};
}

QuatJet exp_jet(const Vec3Jet& v) noexcept {
  // E = [C(s), S(s) V] with C = cos√s, S = sin√s/√s; C' = -S/2, C'' = -S'/2.
  const double s = v.v.squaredNorm();
  const double s1 = 2.0 * v.v.dot(v.d);
  const double s2 = 2.0 * (v.d.squaredNorm() + v.v.dot(v.dd));
  double c = 0, sv = 0, sp = 0, spp = 0;
  if (s < 0.25) {
    series3(kSinc, s, sv, sp, spp);
    c = std::cos(std::sqrt(s));
  } else {
    const double th = std::sqrt(s);
    c = std::cos(th);
    sv = std::sin(th) / th;
    sp = (c - sv) / (2.0 * s);
    spp = -(0.5 * sv + 3.0 * sp) / (2.0 * s);
  }
  const double cp = -0.5 * sv, cpp = -0.5 * sp;
  QuatJet e;
  e.v = Quat(c, 0, 0, 0);
  e.v.vec() = sv * v.v;
  e.d = Quat(cp * s1, 0, 0, 0);
  e.d.vec() = sp * s1 * v.v + sv * v.d;
  e.dd = Quat(cpp * s1 * s1 + cp * s2, 0, 0, 0);
  e.dd.vec() = (spp * s1 * s1 + sp * s2) * v.v + 2.0 * sp * s1 * v.d + sv * v.dd;
  return e;
}

Vec3Jet log_jet(const QuatJet& q) noexcept {
  // V = φ(w) r with r = vec(q); φ as a function of w, derivatives by the chain rule.
  const double w = q.v.w();
  double f = 0, f1 = 0, f2 = 0;  // φ, dφ/dw, d²φ/dw²
  const double x = 1.0 - w;
  if (x < 0.1) {
    double g1 = 0, g2 = 0;  // in x: dφ/dx = -dφ/dw, d²φ/dx² = d²φ/dw²
    series3(kPhi, x, f, g1, g2);
    f1 = -g1;
    f2 = g2;
  } else {
    const double u = 1.0 - w * w;  // sin²θ
    f = std::acos(std::min(1.0, std::max(-1.0, w))) / std::sqrt(u);
    f1 = (w * f - 1.0) / u;
    f2 = (f + 3.0 * w * f1) / u;
  }
  const double w1 = q.d.w(), w2 = q.dd.w();
  const double fd = f1 * w1;
  const double fdd = f2 * w1 * w1 + f1 * w2;
  const Vec3 r = q.v.vec(), r1 = q.d.vec(), r2 = q.dd.vec();
  return {f * r, fd * r + f * r1, fdd * r + 2.0 * fd * r1 + f * r2};
}

QuatJet exp_scaled(const Vec3& l, const ScalarJet& h) noexcept {
  // exp(h L) = [cos hθ, sin hθ n]: its h-derivative is exp(hL)·[0, L], the second -θ² exp(hL).
  const Quat e = quat_exp(h.v * l);
  const Quat el = e * pure(l);
  const double th2 = l.squaredNorm();
  QuatJet r;
  r.v = e;
  r.d = scale(h.d, el);
  r.dd = add(scale(h.dd, el), scale(-th2 * h.d * h.d, e));
  return r;
}

TrajectorySample to_sample(const QuatJet& q) noexcept {
  const Quat qc = q.v.conjugate();
  return {q.v, 2.0 * (q.d * qc).vec(), 2.0 * (q.dd * qc).vec()};
}

}  // namespace qservo
