#include "qservo/teach/recorder.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>

#include "qservo/base/units.hpp"
#include "qservo/config/program_file.hpp"
#include "qservo/config/program_writer.hpp"
#include "qservo/planning/joint_move.hpp"
#include "qservo/rotation/quaternion.hpp"
#include "qservo/runtime/play_plan.hpp"

namespace qservo::teach {
namespace {

// Two poses this close are the same place (the drive's own resolution is 1 mdeg).
constexpr double kSamePose_rad = 0.01 * kRadPerDeg;

std::string utc_now() {
  const time_t now = time(nullptr);
  tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  strftime(text, sizeof text, "%Y-%m-%d %H:%M UTC", &utc);
  return text;
}

bool finite(const JointVector& x) { return x.allFinite(); }

}  // namespace

Recorder::Recorder(const KinematicChain& chain, DeviceModel model, Method method)
    : chain_(&chain), model_(std::move(model)), method_(method) {}

double Recorder::next_time(const JointVector& joints_rad) const {
  if (keys_.empty()) return 0.0;
  const Keyframe& last = keys_.back();
  const double end = last.t_s + last.hold_s;
  // Twice as long as the fastest rest-to-rest move: half the velocity, a quarter of the
  // acceleration. The interpolated path between keys is not that move, but with this margin
  // a program of such keys is within the limits in all but contrived cases (save() checks).
  JointLimits gentle = chain_->limits();
  for (Eigen::Index i = 0; i < gentle.size(); ++i) {
    gentle[i].max_vel_rad_s *= 0.5;
    gentle[i].max_acc_rad_s2 *= 0.25;
  }
  const JointState from{joints_.back(), JointVector::Zero(joints_rad.size())};
  double move_s = 0.0;
  if (auto m = JointMove::plan(from, joints_rad, gentle)) move_s = m->duration();
  const double spacing = std::ceil(std::max(kMinKeySpacing_s, move_s) * 10.0 - 1e-9) / 10.0;
  return std::round((end + spacing) * 1000.0) / 1000.0;
}

Expected<Keyframe> Recorder::record(const JointVector& measured_rad, std::optional<double> t_s, double hold_s) {
  if (measured_rad.size() != chain_->axis_count() || !finite(measured_rad))
    return fail_at("joints", "no valid measured pose (is the device answering?)");
  if (!std::isfinite(hold_s) || hold_s < 0.0 || hold_s > kMaxProgramDuration)
    return fail_at("hold", "must be a number of seconds >= 0");
  Keyframe k;
  k.q = chain_->forward(measured_rad);
  k.hold_s = hold_s;
  if (t_s) {
    if (!std::isfinite(*t_s) || *t_s < 0.0 || *t_s > kMaxProgramDuration)
      return fail_at("t", "must be a number of seconds >= 0");
    if (!keys_.empty()) {
      const double end = keys_.back().t_s + keys_.back().hold_s;
      if (*t_s < end + kMinInterval) {
        char why[160];
        std::snprintf(why, sizeof why, "must come after the previous keyframe's end (%.3f s) by at least %.3f s", end,
                      kMinInterval);
        return fail_at("t", why);
      }
    }
    k.t_s = *t_s;
  } else {
    k.t_s = next_time(measured_rad);
  }
  keys_.push_back(k);
  joints_.push_back(measured_rad);
  return k;
}

bool Recorder::remove_last() {
  if (keys_.empty()) return false;
  keys_.pop_back();
  joints_.pop_back();
  return true;
}

void Recorder::clear() {
  keys_.clear();
  joints_.clear();
  tolerance_rad_.reset();
  time_decimals_ = 2;
  live_ = false;
  samples_.clear();
  sample_joints_.clear();
}

void Recorder::begin_live() {
  live_ = true;
  live_truncated_ = false;
  samples_.clear();
  sample_joints_.clear();
}

void Recorder::add_live_sample(double t_s, const JointVector& measured_rad) {
  if (!live_ || !std::isfinite(t_s) || measured_rad.size() != chain_->axis_count() || !finite(measured_rad)) return;
  if (!samples_.empty()) {
    if (t_s < samples_.back().t_s + 1.0 / kLiveRate_hz - 1e-9) return;  // faster than kept
    if (t_s - samples_.front().t_s > kMaxLiveDuration_s) {
      live_truncated_ = true;
      return;
    }
  }
  samples_.push_back(PoseSample{t_s, chain_->forward(measured_rad)});
  sample_joints_.push_back(measured_rad);
}

Expected<LiveSummary> Recorder::end_live(double tolerance_rad) {
  if (!live_) return fail("no live recording is running (record live: true starts one)");
  live_ = false;
  std::vector<PoseSample> samples = std::move(samples_);
  std::vector<JointVector> joints = std::move(sample_joints_);
  samples_.clear();
  sample_joints_.clear();
  if (samples.size() < 2) return fail("the live recording holds fewer than two poses: nothing to keep");
  RefitOptions options;
  options.method = method_;
  options.tolerance_rad = tolerance_rad;
  auto fitted = refit_recording(samples, options);
  if (!fitted) return fitted.error();
  const Program& move = fitted->program;
  const double t0 = samples.front().t_s;
  // The joints a reduced key came from: those of the sample nearest its time.
  auto joints_at = [&](double t_rel) {
    const auto it = std::lower_bound(samples.begin(), samples.end(), t0 + t_rel - 1e-9,
                                     [](const PoseSample& s, double t) { return s.t_s < t; });
    const auto k = static_cast<std::size_t>(
        std::min<std::ptrdiff_t>(it - samples.begin(), static_cast<std::ptrdiff_t>(samples.size()) - 1));
    return joints[k];
  };
  std::size_t first = 0;
  double offset = 0.0;
  if (!keys_.empty()) {
    Keyframe& last = keys_.back();
    if (angle_between(last.q, move.keyframes.front().q) <= kSamePose_rad) {
      // The move starts where the last key is: it continues from there (the key's rest
      // grows by the recording's opening rest).
      offset = last.t_s + last.hold_s;
      last.hold_s += move.keyframes.front().hold_s;
      first = 1;
    } else {
      offset = next_time(joints.front());
    }
  }
  for (std::size_t i = first; i < move.keyframes.size(); ++i) {
    Keyframe k = move.keyframes[i];
    joints_.push_back(joints_at(k.t_s));
    k.t_s += offset;
    keys_.push_back(k);
  }
  tolerance_rad_ = std::max(tolerance_rad_.value_or(0.0), fitted->max_error_rad);
  time_decimals_ = std::max(time_decimals_, fitted->time_decimals < 0 ? 4 : fitted->time_decimals);
  LiveSummary s;
  s.samples = samples.size();
  s.keys = move.keyframes.size();
  s.max_error_rad = fitted->max_error_rad;
  s.duration_s = samples.back().t_s - samples.front().t_s;
  s.first_t_s = samples.front().t_s;
  s.last_t_s = samples.back().t_s;
  if (live_truncated_) return fail("the live recording was longer than 30 minutes; only its first 30 were kept");
  return s;
}

Expected<Program> Recorder::program(const std::string& name) const {
  if (keys_.empty()) return fail("no keyframes recorded yet");
  Program p;
  p.name = name;
  p.method = method_;
  p.keyframes = keys_;
  if (p.keyframes.size() == 1 && p.keyframes.front().hold_s == 0.0) {
    // One pose is a program that goes there and rests: give it a hold so it validates.
    p.keyframes.front().hold_s = 1.0;
  }
  return validate(std::move(p));
}

Expected<SaveResult> Recorder::save(const std::string& path, const std::string& name, const std::string& how) const {
  auto p = program(name);
  if (!p) return p.error();
  Program program = std::move(*p);
  host::ProgramHeader header;
  header.device = model_.name;
  header.created = utc_now();
  header.how = how;
  if (tolerance_rad_) header.tolerance_deg = *tolerance_rad_ * kDegPerRad;
  // Checked as `qservo check` does, on the file as written (its times as rounded): retimed
  // only if the recorded timing would break a limit.
  for (int attempt = 0; attempt < 2; ++attempt) {
    auto written = host::write_program_file(path, program, header, time_decimals_);
    if (!written) return written.error();
    auto reloaded = host::load_program_file(*written);
    if (!reloaded) return fail("the saved program does not load back: " + reloaded.error().what(), ErrorKind::kFailed);
    const runtime::PlanResult checked =
        runtime::prepare_plan(*reloaded, *chain_, model_, model_.rate_hz, false, *written);
    if (checked.ok()) {
      SaveResult r;
      r.path = *written;
      r.keys = reloaded->keyframes.size();
      r.duration_s = checked.plan->duration_s;
      r.retime = reloaded->retime;
      r.tolerance_rad = tolerance_rad_;
      return r;
    }
    if (program.retime)
      return fail("the recorded program cannot be played: " + checked.refusal.message, ErrorKind::kFailed);
    program.retime = true;
  }
  return fail("the recorded program cannot be played", ErrorKind::kFailed);
}

}  // namespace qservo::teach
