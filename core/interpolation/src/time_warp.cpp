#include "qservo/interpolation/time_warp.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace qservo {

Expected<std::shared_ptr<const TimeWarpedTrajectory>> TimeWarpedTrajectory::build(
    std::shared_ptr<const Trajectory> base, std::vector<double> stretch) {
  if (!base) return fail("time warp: no trajectory");
  std::vector<double> breaks(base->knot_times().begin(), base->knot_times().end());
  return build(std::move(base), std::move(breaks), std::move(stretch));
}

Expected<std::shared_ptr<const TimeWarpedTrajectory>> TimeWarpedTrajectory::build(
    std::shared_ptr<const Trajectory> base, std::vector<double> breaks, std::vector<double> stretch) {
  if (!base) return fail("time warp: no trajectory");
  if (breaks.size() < 2 || std::abs(breaks.front() - base->start_time()) > 1e-12 ||
      std::abs(breaks.back() - base->end_time()) > 1e-12)
    return fail("time warp: break times must run from the trajectory's start to its end");
  for (std::size_t i = 1; i < breaks.size(); ++i)
    if (!(breaks[i] > breaks[i - 1])) return fail("time warp: break times must increase strictly");
  const std::vector<double>& k = breaks;
  const std::size_t m = k.size() - 1;
  if (stretch.size() != m)
    return fail("time warp: expected " + std::to_string(m) + " stretch factors, got " + std::to_string(stretch.size()));
  for (double f : stretch)
    if (!std::isfinite(f) || !(f > 0.0)) return fail("time warp: stretch factors must be positive and finite");

  std::shared_ptr<TimeWarpedTrajectory> w(new TimeWarpedTrajectory());
  // Blend windows centred on interior knots, half the shorter neighbour wide, so that two
  // windows never meet inside one interval.
  std::vector<double> half(k.size(), 0.0);
  for (std::size_t j = 1; j < m; ++j) half[j] = 0.25 * std::min(k[j] - k[j - 1], k[j + 1] - k[j]);
  double t = k[0];
  for (std::size_t j = 0; j < m; ++j) {
    const double a = k[j] + half[j];
    const double b = k[j + 1] - half[j + 1];
    w->pieces_.push_back(Piece{a, b, t, stretch[j], stretch[j]});
    t += stretch[j] * (b - a);
    if (j + 1 < m) {
      const double f_next = stretch[j + 1];
      w->pieces_.push_back(Piece{b, k[j + 1] + half[j + 1], t, stretch[j], f_next});
      t += 2.0 * half[j + 1] * 0.5 * (stretch[j] + f_next);  // ∫ of the symmetric blend
    }
  }
  w->base_ = std::move(base);
  w->knots_.reserve(k.size());
  for (double u : w->base_->knot_times()) w->knots_.push_back(w->warped_time(u));
  return std::shared_ptr<const TimeWarpedTrajectory>(std::move(w));
}

double TimeWarpedTrajectory::rate(const Piece& p, double u) const noexcept {
  if (p.f0 == p.f1) return p.f0;
  const double s = std::clamp((u - p.u0) / (p.u1 - p.u0), 0.0, 1.0);
  return p.f0 + (p.f1 - p.f0) * s * s * (3.0 - 2.0 * s);
}

double TimeWarpedTrajectory::rate_slope(const Piece& p, double u) const noexcept {
  if (p.f0 == p.f1) return 0.0;
  const double s = std::clamp((u - p.u0) / (p.u1 - p.u0), 0.0, 1.0);
  return (p.f1 - p.f0) * 6.0 * s * (1.0 - s) / (p.u1 - p.u0);
}

double TimeWarpedTrajectory::elapsed(const Piece& p, double u) const noexcept {
  const double length = p.u1 - p.u0;
  if (!(length > 0.0)) return p.t0;
  const double s = std::clamp((u - p.u0) / length, 0.0, 1.0);
  return p.t0 + length * (p.f0 * s + (p.f1 - p.f0) * (s * s * s - 0.5 * s * s * s * s));
}

double TimeWarpedTrajectory::warped_time(double base_t_s) const noexcept {
  const Piece& first = pieces_.front();
  if (base_t_s <= first.u0) return base_t_s;  // before the start nothing is warped
  const Piece& last = pieces_.back();
  if (base_t_s >= last.u1) return elapsed(last, last.u1) + (base_t_s - last.u1);
  return elapsed(*piece_at(base_t_s), base_t_s);
}

const TimeWarpedTrajectory::Piece* TimeWarpedTrajectory::piece_at(double u) const noexcept {
  if (u <= pieces_.front().u0 || u >= pieces_.back().u1) return nullptr;
  const auto it =
      std::upper_bound(pieces_.begin(), pieces_.end(), u, [](double x, const Piece& p) { return x < p.u0; });
  return &*(it - 1);
}

double TimeWarpedTrajectory::base_time(double t_s) const noexcept {
  const Piece& first = pieces_.front();
  if (t_s <= first.t0) return t_s;
  const Piece& last = pieces_.back();
  const double end = elapsed(last, last.u1);
  if (t_s >= end) return last.u1 + (t_s - end);
  const auto it =
      std::upper_bound(pieces_.begin(), pieces_.end(), t_s, [](double t, const Piece& p) { return t < p.t0; });
  const Piece& p = *(it - 1);
  if (p.f0 == p.f1) return std::min(p.u1, p.u0 + (t_s - p.t0) / p.f0);
  // Newton on the quartic t'(u) = t, kept inside a bracket that bisection shrinks whenever a
  // step would leave it; the rate is positive, so t'(u) is strictly increasing.
  double lo = p.u0, hi = p.u1;
  double u = p.u0 + (t_s - p.t0) / (0.5 * (p.f0 + p.f1));
  for (int i = 0; i < 60; ++i) {
    u = std::clamp(u, lo, hi);
    const double r = elapsed(p, u) - t_s;
    if (std::abs(r) <= 1e-14 * std::max(1.0, std::abs(t_s))) break;
    (r > 0.0 ? hi : lo) = u;
    const double next = u - r / rate(p, u);
    u = (next > lo && next < hi) ? next : 0.5 * (lo + hi);
  }
  return u;
}

TrajectorySample TimeWarpedTrajectory::sample(double t_s) const noexcept {
  const double u = base_time(t_s);
  TrajectorySample s = base_->sample(u);
  const Piece* p = piece_at(u);
  if (p == nullptr) return s;  // unwarped (at rest) outside the knots
  const double f = rate(*p, u);
  const double df = rate_slope(*p, u);
  // d/dt' = (1/f) d/du: ω' = ω/f, α' = (α/f - ω f'/f²)/f.
  const Vec3 omega = s.omega / f;
  s.alpha = s.alpha / (f * f) - s.omega * (df / (f * f * f));
  s.omega = omega;
  return s;
}

VelocitySample TimeWarpedTrajectory::sample_velocity(double t_s) const noexcept {
  const double u = base_time(t_s);
  VelocitySample s = base_->sample_velocity(u);
  if (const Piece* p = piece_at(u)) s.omega /= rate(*p, u);
  return s;
}

}  // namespace qservo
