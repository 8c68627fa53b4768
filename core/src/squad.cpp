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
//    plain ends (s = q) are kept for the reference figures of MATH.md.
#include "piecewise.hpp"

namespace qservo::detail {
namespace {

struct SquadSegment {
  double t0 = 0, inv_dt = 1;
  Quat qi = Quat::Identity();
  Vec3 l1 = Vec3::Zero();        // log(q_i* q_{i+1})
  Quat c = Quat::Identity();     // q_i* a_i
  Vec3 l2 = Vec3::Zero();        // log(a_i* b_{i+1})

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

std::unique_ptr<const Trajectory> build_squad(const std::vector<Piece>& pieces, SquadTangents tangents, SquadEnds ends) {
  using Slot = PiecewiseTrajectory<SquadSegment>::Slot;
  const Method method = tangents == SquadTangents::kShoemake ? Method::kSquadShoemake : Method::kSquad;
  return build_piecewise<SquadSegment>(method, pieces, [&](const Run& r, std::vector<Slot>& out,
                                                           std::vector<double>& bounds) {
    const std::size_t n = r.q.size();
    std::vector<Quat> s_in(n), s_out(n);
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
      s_out[k] = q * quat_exp(x_out);
      s_in[k] = q * quat_exp(x_in);
    }
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const Quat& qi = r.q[i];
      out.push_back({false, Quat::Identity(),
                     {r.t[i], 1.0 / (r.t[i + 1] - r.t[i]), qi, quat_log(qi.conjugate() * r.q[i + 1]),
                      qi.conjugate() * s_out[i], quat_log(s_out[i].conjugate() * s_in[i + 1])}});
      bounds.push_back(r.t[i + 1]);
    }
  });
}

}  // namespace qservo::detail
