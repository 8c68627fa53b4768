#include "qservo/interpolation/refit.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <optional>
#include <string>

#include "qservo/interpolation/program_rounding.hpp"
#include "qservo/interpolation/trajectory.hpp"

namespace qservo {
namespace {

// Samples closer than this to a key (or a hold's end) never become keys: rounding to whole
// milliseconds then still leaves every interval at least kMinInterval.
constexpr double kKeyGap = 2.0 * kMinInterval;

std::string degrees_text(double rad) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", rad * kDegPerRad);
  return buf;
}

std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", s);
  return buf;
}

bool is_local(Method m) {
  return m == Method::kSquad || m == Method::kSquadShoemake || m == Method::kSlerp || m == Method::kNlerp ||
         m == Method::kEuler;
}

// A key of the refit: a sample, or a rest from `sample` to `end` held at q.
struct Node {
  std::size_t sample = 0;
  std::size_t end = 0;  // == sample unless the key holds
  Quat q;
};

struct Rest {
  std::size_t first = 0;
  std::size_t last = 0;
  Quat mean;
};

class Refit {
 public:
  Refit(std::vector<double> t, std::vector<Quat> q, const RefitOptions& o)
      : t_(std::move(t)), q_(std::move(q)), o_(o), error_(t_.size(), 0.0), blocked_(t_.size(), 0) {}

  Expected<RefitResult> run();
  /// One greedy refit with key times rounded to no fewer than `coarsest_decimals` places;
  /// `stuck`: it failed because the worst sample could not become a key.
  Expected<RefitResult> attempt(int coarsest_decimals, bool& stuck);

 private:
  std::vector<double> speeds() const;
  std::optional<Rest> rest_over(std::size_t first, std::size_t last) const;
  std::vector<Rest> rests() const;
  bool may_become_key(std::size_t k) const;
  Program program() const;

  std::vector<double> t_;  // from 0 at the first sample
  std::vector<Quat> q_;    // unit, hemisphere-aligned along the recording
  RefitOptions o_;
  std::vector<double> error_;
  std::vector<char> blocked_;  // a key already, or inside a hold
  std::vector<Node> nodes_;    // in time order
};

// Speed at each sample, measured between the samples min_rest_s / 4 before and after it (at
// least its neighbours): over that window the noise of a resting sensor averages out.
std::vector<double> Refit::speeds() const {
  const std::size_t n = t_.size();
  const double half = o_.min_rest_s / 4.0;
  std::vector<double> v(n, 0.0);
  std::size_t lo = 0;
  std::size_t hi = 0;
  for (std::size_t k = 0; k < n; ++k) {
    while (t_[lo] < t_[k] - half) ++lo;
    if (hi < k) hi = k;
    while (hi + 1 < n && t_[hi + 1] <= t_[k] + half) ++hi;
    const std::size_t i = std::min(lo, k > 0 ? k - 1 : k);
    const std::size_t j = std::max(hi, k + 1 < n ? k + 1 : k);
    v[k] = angle_between(q_[i], q_[j]) / (t_[j] - t_[i]);
  }
  return v;
}

// The rest over [first, last], when every sample lies within the tolerance of their mean.
std::optional<Rest> Refit::rest_over(std::size_t first, std::size_t last) const {
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  for (std::size_t k = first; k <= last; ++k) sum += q_[k].coeffs();
  Quat mean(sum.normalized());
  for (std::size_t k = first; k <= last; ++k)
    if (angle_between(q_[k], mean) > o_.tolerance_rad) return std::nullopt;
  return Rest{first, last, mean};
}

std::vector<Rest> Refit::rests() const {
  const std::size_t n = t_.size();
  const std::vector<double> v = speeds();
  std::vector<Rest> found;
  std::size_t k = 0;
  while (k < n) {
    if (!(v[k] < o_.rest_speed_rad_s)) {
      ++k;
      continue;
    }
    std::size_t first = k;
    std::size_t last = k;
    while (last + 1 < n && v[last + 1] < o_.rest_speed_rad_s) ++last;
    k = last + 1;
    if (t_[last] - t_[first] < o_.min_rest_s) continue;
    // A rest that nearly touches an end, or the previous rest, takes the gap in: no key could
    // sit in it.
    if (t_[first] < kKeyGap) first = 0;
    if (t_[n - 1] - t_[last] < kKeyGap) last = n - 1;
    if (!found.empty() && t_[first] - t_[found.back().last] < kKeyGap) {
      if (auto merged = rest_over(found.back().first, last)) found.back() = *merged;
      continue;
    }
    if (auto r = rest_over(first, last)) found.push_back(*r);
  }
  return found;
}

bool Refit::may_become_key(std::size_t k) const {
  if (blocked_[k]) return false;
  // The nodes before and after sample k.
  const auto after = std::lower_bound(nodes_.begin(), nodes_.end(), k,
                                      [](const Node& node, std::size_t s) { return node.sample < s; });
  if (after != nodes_.end() && t_[after->sample] - t_[k] < kKeyGap) return false;
  if (after != nodes_.begin() && t_[k] - t_[std::prev(after)->end] < kKeyGap) return false;
  return true;
}

Program Refit::program() const {
  Program p;
  p.method = o_.method;
  p.keyframes.reserve(nodes_.size());
  for (const Node& node : nodes_)
    p.keyframes.push_back(
        Keyframe{t_[node.sample], node.q, node.end > node.sample ? t_[node.end] - t_[node.sample] : 0.0});
  return p;
}

Expected<RefitResult> Refit::run() {
  // Rounding a key's time moves it along the path (5 ms at 0.01 s, 25 deg/s: 0.125 deg), and a
  // key's own sample cannot take another key: when that is what breaks the tolerance, the
  // refit runs again on a finer grid (1 ms, then the recorded times themselves).
  Expected<RefitResult> result = fail("no attempt");
  for (int coarsest : {2, 3, 4}) {
    bool stuck = false;
    result = attempt(coarsest, stuck);
    if (result || !stuck) return result;
  }
  return result;
}

Expected<RefitResult> Refit::attempt(int coarsest_decimals, bool& stuck) {
  stuck = false;
  const std::size_t n = t_.size();
  nodes_.clear();
  std::fill(error_.begin(), error_.end(), 0.0);
  std::fill(blocked_.begin(), blocked_.end(), 0);
  const std::vector<Rest> rest_list = rests();
  if (rest_list.empty() || rest_list.front().first > 0) nodes_.push_back({0, 0, q_[0]});
  for (const Rest& r : rest_list) {
    nodes_.push_back({r.first, r.last, r.mean});
    for (std::size_t k = r.first; k <= r.last; ++k) blocked_[k] = 1;
  }
  if (rest_list.empty() || rest_list.back().last < n - 1) nodes_.push_back({n - 1, n - 1, q_[n - 1]});
  blocked_[0] = blocked_[n - 1] = 1;
  if (nodes_.size() > o_.max_keys)
    return fail("the recording's ends and rests alone need " + std::to_string(nodes_.size()) +
                    " keyframes, more than max_keys (" + std::to_string(o_.max_keys) + ")",
                ErrorKind::kFailed);

  const bool local = is_local(o_.method);
  int decimals_before = -2;
  bool full = true;
  std::size_t lo = 0;
  std::size_t hi = n - 1;
  for (;;) {
    auto rounded = round_key_times(program(), coarsest_decimals);
    if (!rounded) return fail("refit built an invalid program: " + rounded.error().what(), ErrorKind::kFailed);
    auto built = build_trajectory(rounded->program);
    if (!built) return fail("refit could not build its trajectory: " + built.error().what(), ErrorKind::kFailed);
    const Trajectory& trajectory = **built;
    // A change of rounding moves every key: evaluate everything then.
    if (!local || rounded->decimals != decimals_before) full = true;
    decimals_before = rounded->decimals;
    if (full) {
      lo = 0;
      hi = n - 1;
    }
    for (std::size_t k = lo; k <= hi; ++k) error_[k] = angle_between(q_[k], trajectory.sample_velocity(t_[k]).q);

    std::size_t worst = 0;
    std::optional<std::size_t> pick;
    for (std::size_t k = 0; k < n; ++k) {
      if (error_[k] > error_[worst]) worst = k;
      if (error_[k] > o_.tolerance_rad && (!pick || error_[k] > error_[*pick]) && may_become_key(k)) pick = k;
    }
    if (error_[worst] <= o_.tolerance_rad) {
      if (full) return RefitResult{std::move(rounded->program), error_[worst], n, rounded->decimals};
      full = true;  // confirm over every sample before answering
      continue;
    }
    const std::string where = degrees_text(error_[worst]) + " deg at t = " + seconds_text(t_[worst]) + " s";
    stuck = !pick;
    if (!pick)
      return fail("cannot meet the pointing tolerance of " + degrees_text(o_.tolerance_rad) +
                      " deg: the largest error, " + where +
                      ", is at samples that cannot become keyframes (inside a rest or within " + seconds_text(kKeyGap) +
                      " s of a keyframe)",
                  ErrorKind::kFailed);
    if (nodes_.size() >= o_.max_keys)
      return fail("cannot meet the pointing tolerance of " + degrees_text(o_.tolerance_rad) + " deg with max_keys (" +
                      std::to_string(o_.max_keys) + ") keyframes: the largest error is still " + where,
                  ErrorKind::kFailed);
    const std::size_t s = *pick;
    const auto at = std::lower_bound(nodes_.begin(), nodes_.end(), s,
                                     [](const Node& node, std::size_t v) { return node.sample < v; });
    const auto j = static_cast<std::size_t>(at - nodes_.begin());
    nodes_.insert(at, Node{s, s, q_[s]});
    blocked_[s] = 1;
    // A new key changes the control points of its neighbours: squad's segments depend on the
    // keys one before to two after; three keys either side cover every method that is local.
    lo = nodes_[j >= 3 ? j - 3 : 0].sample;
    hi = nodes_[std::min(j + 3, nodes_.size() - 1)].end;
    full = false;
  }
}

}  // namespace

Expected<RefitResult> refit_recording(const std::vector<PoseSample>& samples, const RefitOptions& options) {
  if (!(options.tolerance_rad > 0.0) || !std::isfinite(options.tolerance_rad))
    return fail_at("tolerance_rad", "must be a positive angle");
  if (!(options.rest_speed_rad_s >= 0.0) || !std::isfinite(options.rest_speed_rad_s))
    return fail_at("rest_speed_rad_s", "must be a finite, non-negative speed");
  if (!(options.min_rest_s > 0.0) || !std::isfinite(options.min_rest_s))
    return fail_at("min_rest_s", "must be a positive duration");
  if (options.max_keys < 2) return fail_at("max_keys", "must be at least 2");
  if (samples.size() < 2)
    return fail_at("samples", "a recording needs at least two samples, got " + std::to_string(samples.size()));
  std::vector<double> t(samples.size());
  std::vector<Quat> q(samples.size());
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const std::string f = "samples[" + std::to_string(k) + "]";
    const PoseSample& s = samples[k];
    if (!std::isfinite(s.t_s)) return fail_at(f + ".t", "time is not finite");
    if (k > 0 && !(s.t_s > samples[k - 1].t_s))
      return fail_at(f + ".t", "times must increase strictly (" + std::to_string(s.t_s) + " s follows " +
                                   std::to_string(samples[k - 1].t_s) + " s)");
    const double norm = s.q.norm();
    if (!s.q.coeffs().allFinite() || !(norm > 1e-12)) return fail_at(f + ".q", "orientation is zero or not finite");
    t[k] = s.t_s - samples.front().t_s;
    q[k] = Quat(s.q.coeffs() / norm);
    if (k > 0 && dot(q[k - 1], q[k]) < 0.0) q[k].coeffs() = -q[k].coeffs();
  }
  const double duration = t.back();
  if (duration < kMinInterval)
    return fail_at("samples",
                   "the recording lasts " + seconds_text(duration) + " s, shorter than 1 ms, the shortest program");
  if (duration > kMaxProgramDuration)
    return fail_at("samples", "the recording lasts " + seconds_text(duration) + " s, longer than a program may");
  return Refit(std::move(t), std::move(q), options).run();
}

}  // namespace qservo
