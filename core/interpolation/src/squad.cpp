// Squad (Shoemake 1987; seed report §6.2.1):
//   Squad(h) = Slerp(Slerp(q_i, q_{i+1}; h), Slerp(a_i, b_{i+1}; h); 2h(1-h))
// with a_i the outgoing control point at key i and b_{i+1} the incoming one at key i+1.
// Evaluated in the frame of q_i as q_i · P(h) · (P* Q)^{g(h)}, P = exp(h L1),
// Q = q_i* a_i exp(h L2), g = 2h(1-h); every stage is a jet, so ω and α are analytic.
//
// Control points, with L_f = log(q_i* q_{i+1}), L_b = log(q_i* q_{i-1}), X± = log(q_i* s±):
//  - the curve leaves key i with half-angle rate (L_f + 2X+)/Δt_i and arrives with
//    -(L_b + 2X-)/Δt_{i-1}; choosing one tangent T_i for both gives C1 for any spacing:
//    X+ = (T Δt_i - L_f)/2, X- = (-T Δt_{i-1} - L_b)/2;
//  - weighted tangents use non-uniform Catmull-Rom (Bessel) weights,
//    T = (Δt_i · (-L_b/Δt_{i-1}) + Δt_{i-1} · (L_f/Δt_i)) / (Δt_{i-1} + Δt_i), which with equal
//    spacing is (L_f - L_b)/(2Δt) and reproduces Shoemake's X+ = X- = -(L_f + L_b)/4 exactly;
//  - Shoemake's classic rule uses X± = -(L_f + L_b)/4 whatever the spacing (C1 only when equal);
//  - rest ends: X+ = -L_f/2 at the first key and X- = -L_b/2 at the last make the rate zero;
//    plain ends (s = q) are kept for the reference figures of docs/reference/interpolation.md.
#include <cmath>

#include "piecewise.hpp"
#include "qservo/rotation/jet_series.hpp"

namespace qservo::detail {
namespace {

struct SquadSegment {
  double t0 = 0, inv_dt = 1;
  Quat qi = Quat::Identity();
  AxisAngleHalf l1;                   // log(q_i* q_{i+1})
  Quat c = Quat::Identity();          // q_i* a_i
  AxisAngleHalf l2;                   // log(a_i* b_{i+1})
  Vec3 omega_pq = Vec3::Zero();       // ω_Q - ω_P (constant), in q_i's frame [rad/s]
  Vec3 omega_p_world = Vec3::Zero();  // ω_P in the world frame [rad/s]
  Quat qi_n1 = Quat(0, 0, 0, 0);      // q_i [0, n1]: q_i P = cos·q_i + sin·q_i [0, n1]
  Quat c_n2 = Quat(0, 0, 0, 0);       // c [0, n2]:   Q = c exp(h L2) = cos·c + sin·c [0, n2]

  SquadSegment() = default;
  SquadSegment(double t_start, double dt, const Quat& q_i, const Quat& q_next, const Quat& a, const Quat& b)
      : t0(t_start),
        inv_dt(1.0 / dt),
        qi(q_i),
        l1(AxisAngleHalf::of(quat_log(q_i.conjugate() * q_next))),
        c(q_i.conjugate() * a),
        l2(AxisAngleHalf::of(quat_log(a.conjugate() * b))) {
    const Vec3 omega_p = 2.0 * l1.theta * inv_dt * l1.axis;  // ω of P (constant), in q_i's frame [rad/s]
    omega_pq = rotate(c, 2.0 * l2.theta * inv_dt * l2.axis) - omega_p;
    omega_p_world = rotate(qi, omega_p);
    qi_n1 = qi * Quat(0, l1.axis.x(), l1.axis.y(), l1.axis.z());
    c_n2 = c * Quat(0, l2.axis.x(), l2.axis.y(), l2.axis.z());
  }

  // The velocity path composes angular velocities instead of carrying quaternion jets:
  // R = P* Q has ω_R = R(P*)(ω_Q - ω_P), so Ṙ = ½ [0, ω_R] R; then M = R^g by first-order
  // log/exp jets; and ω = R(q_i) ω_P + R(q_i P) ω_M.
  [[nodiscard]] VelocitySample eval_velocity(double t) const noexcept {
    const double u = (t - t0) * inv_dt;
    double s1 = 0, c1 = 0, s2 = 0, c2 = 0;
    sincos_small(u * l1.theta, s1, c1);
    sincos_small(u * l2.theta, s2, c2);
    const Quat p(c1, s1 * l1.axis.x(), s1 * l1.axis.y(), s1 * l1.axis.z());
    const Quat q(c2 * c.coeffs() + s2 * c_n2.coeffs());
    QuatJet1 r;
    r.v = p.conjugate() * q;
    const Vec3 omega_r = rotate(p.conjugate(), omega_pq);
    // Ṙ = ½ [0, ω_R] R: ẇ = -½ ω_R·r, ṙ = ½ (w ω_R + ω_R × r).
    r.d.w() = -0.5 * omega_r.dot(r.v.vec());
    r.d.vec() = 0.5 * (r.v.w() * omega_r + omega_r.cross(r.v.vec()));
    const Vec3Jet1 v = log_jet1(r);
    const double g = 2.0 * u * (1.0 - u), gd = 2.0 * (1.0 - 2.0 * u) * inv_dt;
    const QuatJet1 m = exp_jet1(Vec3Jet1{g * v.v, gd * v.v + g * v.d});
    const Vec3 omega_m = 2.0 * (m.d * m.v.conjugate()).vec();
    const Quat qp(c1 * qi.coeffs() + s1 * qi_n1.coeffs());
    return {qp * m.v, omega_p_world + rotate(qp, omega_m)};
  }

  [[nodiscard]] TrajectorySample eval(double t) const noexcept {
    const double u = (t - t0) * inv_dt;
    const ScalarJet h{u, inv_dt, 0.0};
    const QuatJet p = exp_scaled(l1, h);
    const QuatJet q = c * exp_scaled(l2, h);
    const Vec3Jet v = log_jet(conjugate(p) * q);
    const ScalarJet g{2.0 * u * (1.0 - u), 2.0 * (1.0 - 2.0 * u) * inv_dt, -4.0 * inv_dt * inv_dt};
    return to_sample(qi * (p * exp_jet(g * v)));
  }
};

}  // namespace

std::unique_ptr<const Trajectory> build_squad(const std::vector<Piece>& pieces, SquadTangents tangents,
                                              SquadEnds ends) {
  using Slot = PiecewiseTrajectory<SquadSegment>::Slot;
  const Method method = tangents == SquadTangents::kShoemake ? Method::kSquadShoemake : Method::kSquad;
  return build_piecewise<SquadSegment>(
      method, pieces, [&](const Run& r, std::vector<Slot>& out, std::vector<double>& bounds) {
        // One pass: segment i needs key i's outgoing and key i+1's incoming control point, so
        // only the previous key's outgoing one is carried (no per-key tables to allocate).
        const std::size_t n = r.q.size();
        Quat prev_out = Quat::Identity();
        for (std::size_t k = 0; k < n; ++k) {
          const Quat& q = r.q[k];
          const Vec3 lf = k + 1 < n ? quat_log(q.conjugate() * r.q[k + 1]) : Vec3::Zero();
          const Vec3 lb = k > 0 ? quat_log(q.conjugate() * r.q[k - 1]) : Vec3::Zero();
          Vec3 x_out = Vec3::Zero(), x_in = Vec3::Zero();
          if (k == 0) {
            x_out = ends == SquadEnds::kRest ? Vec3(-0.5 * lf) : Vec3::Zero();
          } else if (k + 1 == n) {
            x_in = ends == SquadEnds::kRest ? Vec3(-0.5 * lb) : Vec3::Zero();
          } else if (tangents == SquadTangents::kShoemake) {
            x_out = x_in = -0.25 * (lf + lb);
          } else {
            const double da = r.t[k] - r.t[k - 1], db = r.t[k + 1] - r.t[k];
            const Vec3 tangent = (db * (-lb / da) + da * (lf / db)) / (da + db);
            x_out = 0.5 * (tangent * db - lf);
            x_in = 0.5 * (-tangent * da - lb);
          }
          if (k > 0) {
            out.push_back({false, Quat::Identity(),
                           SquadSegment(r.t[k - 1], r.t[k] - r.t[k - 1], r.q[k - 1], q, prev_out, q * quat_exp(x_in))});
            bounds.push_back(r.t[k]);
          }
          prev_out = q * quat_exp(x_out);
        }
      });
}

}  // namespace qservo::detail
