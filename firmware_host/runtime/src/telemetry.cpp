#include "qservo/runtime/telemetry.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "qservo/base/units.hpp"

namespace qservo::runtime {
namespace {
constexpr std::size_t kBins = 100'000;  // 1 µs bins up to 100 ms; later values share the last bin

double deg(double rad) { return rad * kDegPerRad; }
}  // namespace

Histogram::Histogram() : bins_(kBins + 1, 0) {}

void Histogram::add(double us) noexcept {
  if (!std::isfinite(us)) return;
  const double v = std::max(0.0, us);
  const auto bin = static_cast<std::size_t>(std::min(v, static_cast<double>(kBins)));
  ++bins_[bin];
  ++count_;
  max_ = std::max(max_, v);
}

double Histogram::percentile(double p) const noexcept {
  if (count_ == 0) return 0.0;
  const auto rank = static_cast<std::uint64_t>(std::ceil(std::clamp(p, 0.0, 1.0) * static_cast<double>(count_)));
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < bins_.size(); ++i) {
    seen += bins_[i];
    if (seen >= std::max<std::uint64_t>(rank, 1)) return std::min(static_cast<double>(i) + 0.5, max_);
  }
  return max_;
}

TraceWriter::TraceWriter(const std::string& path, const DeviceModel& model) : out_(path, std::ios::trunc) {
  if (!out_) return;
  out_ << "t,state";
  for (const AxisSpec& a : model.axes) out_ << "," << a.name << "_cmd_deg," << a.name << "_fb_deg";
  out_ << ",pointing_error_deg,late_us,exchange_us,io,program_t,keyframe\n";
}

void TraceWriter::write(const CycleRecord& r) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.6f,%s", r.t_s, to_string(r.state));
  out_ << buf;
  for (std::size_t i = 0; i < r.axis_count; ++i) {
    std::snprintf(buf, sizeof buf, ",%.5f,%.5f", deg(r.command_rad[i]), deg(r.feedback_rad[i]));
    out_ << buf;
  }
  if (r.playing_sample) {
    std::snprintf(buf, sizeof buf, ",%.6f", deg(r.pointing_error_rad));
    out_ << buf;
  } else {
    out_ << ",";
  }
  std::snprintf(buf, sizeof buf, ",%.1f,%.1f,%s,%.4f,%d\n", r.late_us, r.exchange_us, to_string(r.io), r.program_t_s,
                r.keyframe);
  out_ << buf;
}

std::string describe_fault(FaultCause cause, FaultCode code, const FaultDetail& detail,
                           const std::vector<std::string>& axis_names) {
  if (cause != FaultCause::kDeviceFault) return to_string(cause);
  std::string s =
      std::string("device fault: ") + to_string(code) + " (code " + std::to_string(static_cast<int>(code)) + ")";
  if (detail.axis >= 0) {
    const auto i = static_cast<std::size_t>(detail.axis);
    s += " on axis " + (i < axis_names.size() ? axis_names[i] : std::to_string(i));
    if (detail.unit != 0) s += " (unit " + std::to_string(detail.unit) + ")";
  }
  if (detail.step != nullptr) s += std::string(": ") + detail.step + " not confirmed";
  if (detail.state != nullptr) s += std::string(detail.step != nullptr ? ", the drive reports " : ": ") + detail.state;
  if (detail.code != 0) {
    char hex[16];
    std::snprintf(hex, sizeof hex, "0x%04X", static_cast<unsigned>(detail.code));
    s += std::string(", error code ") + hex;
  }
  return s;
}

namespace {
std::vector<std::string> axis_names_of(const DeviceModel& model) {
  std::vector<std::string> names;
  for (const AxisSpec& a : model.axes) names.push_back(a.name);
  return names;
}
}  // namespace

nlohmann::json status_json(const CycleRecord& r, const DeviceModel& model, const std::string& program) {
  nlohmann::json j;
  j["state"] = to_string(r.state);
  j["program"] = program.empty() ? nlohmann::json(nullptr) : nlohmann::json(program);
  j["t"] = r.program_t_s;
  j["keyframe"] = r.keyframe;
  j["duration"] = r.program_duration_s;
  nlohmann::json joints = nlohmann::json::array();
  nlohmann::json cmd = nlohmann::json::array();
  for (std::size_t i = 0; i < r.axis_count && i < model.axes.size(); ++i) {
    joints.push_back(r.feedback_valid ? deg(r.feedback_rad[i]) : 0.0);
    cmd.push_back(deg(r.command_rad[i]));
  }
  j["joints_deg"] = joints;
  j["command_deg"] = cmd;
  j["fault"] = r.state == LoopState::kFault
                   ? nlohmann::json(describe_fault(r.cause, r.device_fault, r.fault_detail, axis_names_of(model)))
                   : nlohmann::json(nullptr);
  if (r.state == LoopState::kFault && r.cause == FaultCause::kDeviceFault && r.fault_detail.axis >= 0) {
    // Where the fault sits, for scripts: the axis, its drive's unit id and the drive's own code.
    const auto i = static_cast<std::size_t>(r.fault_detail.axis);
    j["fault_drive"] = {{"axis", i < model.axes.size() ? model.axes[i].name : std::to_string(i)},
                        {"unit", r.fault_detail.unit},
                        {"error_code", r.fault_detail.code}};
  }
  j["pointing_error_deg"] = r.playing_sample ? deg(r.pointing_error_rad) : 0.0;
  j["waiting_for_start"] = r.waiting_for_start;
  j["last_result"] = to_string(r.last_result);
  if (r.has_start_error) j["start_error_s"] = r.start_error_s;
  j["io"] = to_string(r.io);
  j["link_state"] = to_string(r.link_state);
  j["deadline_misses"] = r.deadline_misses;
  j["missed_replies"] = r.missed_replies;
  return j;
}

void RunSummary::add(const CycleRecord& r) {
  if (cycles_ == 0) first_t_ = r.t_s;
  last_t_ = r.t_s;
  ++cycles_;
  late_.add(r.late_us);
  if (r.io == IoResult::kOk || r.io == IoResult::kHold) exchange_.add(r.exchange_us);
  compute_.add(r.compute_us);
  if (r.playing_sample) {
    const double e = deg(r.pointing_error_rad);
    sum_sq_ += e * e;
    max_err_ = std::max(max_err_, e);
    ++playing_samples_;
  }
  deadline_misses_ = r.deadline_misses;
  missed_replies_ = r.missed_replies;
  dropped_ = r.dropped_records;
  if (r.state == LoopState::kFault && r.cause != last_cause_) {
    char at[48];
    std::snprintf(at, sizeof at, "t=%.3f s: ", r.t_s);
    faults_.push_back(at + describe_fault(r.cause, r.device_fault, r.fault_detail, axis_names_));
  }
  last_cause_ = r.state == LoopState::kFault ? r.cause : FaultCause::kNone;
  if (r.last_result != PlayResult::kNone) last_result_ = r.last_result;
  ended_in_fault_ = r.state == LoopState::kFault;
  if (r.has_start_error) {
    has_start_error_ = true;
    start_error_s_ = r.start_error_s;
  }
}

PlayResult RunSummary::result() const noexcept {
  if (ended_in_fault_ || !faults_.empty()) return PlayResult::kFault;
  if (last_result_ == PlayResult::kCompleted) return PlayResult::kCompleted;
  return PlayResult::kStopped;
}

nlohmann::json RunSummary::to_json() const {
  nlohmann::json j;
  j["result"] = to_string(result());
  if (!program_.empty()) j["program"] = program_;
  j["duration_s"] = last_t_ - first_t_;
  j["cycles"] = cycles_;
  const double rms = playing_samples_ ? std::sqrt(sum_sq_ / static_cast<double>(playing_samples_)) : 0.0;
  j["pointing_error_deg"] = {{"rms", rms}, {"max", max_err_}, {"samples", playing_samples_}};
  j["late_us"] = {{"p50", late_.percentile(0.5)}, {"p99", late_.percentile(0.99)}, {"max", late_.max()}};
  j["deadline_misses"] = deadline_misses_;
  j["exchange_us"] = {{"p50", exchange_.percentile(0.5)}, {"p99", exchange_.percentile(0.99)}};
  j["compute_us"] = {{"p50", compute_.percentile(0.5)}, {"p99", compute_.percentile(0.99)}};
  j["missed_replies"] = missed_replies_;
  j["dropped_records"] = dropped_;
  j["faults"] = faults_;
  if (has_start_error_) j["start_error_s"] = start_error_s_;
  return j;
}

std::string RunSummary::text() const {
  const nlohmann::json j = to_json();
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "result: %s after %.3f s, %llu cycles\n"
                "tracking error: rms %.4f deg, max %.4f deg (%llu playing samples)\n"
                "wake-up lateness: p50 %.0f us, p99 %.0f us, max %.0f us; deadline misses %llu\n"
                "exchange: p50 %.0f us, p99 %.0f us; missed replies %llu\n",
                j["result"].get<std::string>().c_str(), j["duration_s"].get<double>(),
                static_cast<unsigned long long>(cycles_), j["pointing_error_deg"]["rms"].get<double>(), max_err_,
                static_cast<unsigned long long>(playing_samples_), late_.percentile(0.5), late_.percentile(0.99),
                late_.max(), static_cast<unsigned long long>(deadline_misses_), exchange_.percentile(0.5),
                exchange_.percentile(0.99), static_cast<unsigned long long>(missed_replies_));
  std::string s = buf;
  if (faults_.empty()) {
    s += "faults: none\n";
  } else {
    for (const std::string& f : faults_) s += "fault: " + f + "\n";
  }
  return s;
}

}  // namespace qservo::runtime
