#include "qservo/sim/pelco_d_head.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "qservo/base/units.hpp"

namespace qservo::sim {

Expected<std::unique_ptr<PelcoDHead>> PelcoDHead::create(const DeviceModel& model, const SimParams& params,
                                                         std::uint8_t address, const pelco_d::HeadSettings& settings,
                                                         const FaultPlan& faults) {
  if (model.kinematics != Kinematics::kPanTilt || model.axes.size() != 2)
    return fail_at("kinematics", "a Pelco-D head is a pan-tilt head (two axes)");
  if (address == 0) return fail_at("address", "a Pelco-D head's address is 1..255");
  auto s = pelco_d::validate(settings);
  if (!s) return s.error().within("pelco_d");
  // A head has no heartbeat watchdog: it holds its last position.
  SimParams p = params;
  p.watchdog_ms = 0;
  auto valid = validate(p, model);
  if (!valid) return valid.error();
  auto f = validate(faults);
  if (!f) return f.error();
  if (f->fault_unit != 0) return fail_at("fault_unit", "a Pelco-D head is one device: fault_unit must be 0");
  return std::unique_ptr<PelcoDHead>(new PelcoDHead(model, *valid, address, *s, *f));
}

PelcoDHead::PelcoDHead(const DeviceModel& model, const SimParams& params, std::uint8_t address,
                       const pelco_d::HeadSettings& settings, const FaultPlan& faults)
    : model_(model), address_(address), settings_(settings), drive_(model, params), injector_(faults) {
  // Powered and following from the start, towards where it stands: no move until told.
  command_.control = bits(ControlBit::kEnable);
  for (std::size_t i = 0; i < 2; ++i) command_.position_rad[i] = drive_.feedback().position_rad[i];
  drive_.command(DeviceTime{0}, command_);
  logged_state_ = drive_.state();  // powered from the start: not news
}

void PelcoDHead::receive(DeviceTime t, std::span<const std::uint8_t> in, ByteReplies& out) {
  injector_.advance(drive_, t);
  pelco_d::Frame f;
  while (!in.empty()) {
    in = in.subspan(parser_.feed(in));
    while (parser_.next(f) == pelco_d::Parsed::kFrame) handle(f, t, out);
  }
}

void PelcoDHead::handle(const pelco_d::Frame& f, DeviceTime t, ByteReplies& out) {
  if (f.address != address_) {
    ++foreign_;  // another head's frame on the shared line
    return;
  }
  const pelco_d::Meaning m = pelco_d::classify(f);
  const std::size_t i = static_cast<std::size_t>(m.axis);
  switch (m.kind) {
    case pelco_d::Kind::kSetPosition: {
      const double near_deg = command_.position_rad[i] * kDegPerRad;
      double joint_deg = pelco_d::joint_from_head(settings_, m.axis, pelco_d::from_hundredths(f.value()), near_deg);
      const AxisSpec& a = model_.axes[i];
      if (!a.continuous) {
        const double lo = a.min_rad * kDegPerRad;
        const double hi = a.max_rad * kDegPerRad;
        if (joint_deg < lo || joint_deg > hi) ++clamped_;
        joint_deg = std::clamp(joint_deg, lo, hi);
      }
      command_.position_rad[i] = joint_deg * kRadPerDeg;
      command_.velocity_rad_s[i] = 0.0;
      drive_.command(t, command_);
      ++executed_;
      return;
    }
    case pelco_d::Kind::kQueryPosition: {
      const double joint_deg = drive_.feedback().position_rad[i] * kDegPerRad;
      const std::uint16_t h = pelco_d::to_hundredths(pelco_d::head_from_joint(settings_, m.axis, joint_deg));
      out.emit(pelco_d::encode(pelco_d::position_response(address_, m.axis, h)));
      ++executed_;
      return;
    }
    case pelco_d::Kind::kPositionResponse:
    case pelco_d::Kind::kOther: ++ignored_; return;
  }
}

void PelcoDHead::advance(DeviceTime t, ByteReplies&) { injector_.advance(drive_, t); }

void PelcoDHead::report() {
  const DriveState state = drive_.state();
  const FaultCode fault = drive_.fault();
  if (state != logged_state_ || fault != logged_fault_) {
    if (fault != FaultCode::kNone && fault != logged_fault_)
      spdlog::warn("head {} -> {}: fault {} ({}); it no longer follows positions", to_string(logged_state_),
                   to_string(state), static_cast<int>(fault), to_string(fault));
    else
      spdlog::info("head {} -> {}", to_string(logged_state_), to_string(state));
    logged_state_ = state;
    logged_fault_ = fault;
  }
  const FaultPlan& plan = injector_.plan();
  const bool frozen = plan.freeze_feedback_at && drive_.now() >= *plan.freeze_feedback_at;
  if (frozen && !logged_frozen_) spdlog::warn("fault injection: feedback frozen");
  logged_frozen_ = frozen;
  if (foreign_ != logged_foreign_ && logged_foreign_ == 0)
    spdlog::info("frames for other addresses on the line: ignored (this head is address {})", address_);
  logged_foreign_ = foreign_;
  if (ignored_ != logged_ignored_)
    spdlog::debug("{} frames this head does not serve: ignored", ignored_ - logged_ignored_);
  logged_ignored_ = ignored_;
  if (clamped_ != logged_clamped_) spdlog::warn("a position beyond an axis's travel: clamped to it");
  logged_clamped_ = clamped_;
  if (parser_.discarded() != logged_discarded_)
    spdlog::debug("discarded {} bytes that were not frames", parser_.discarded() - logged_discarded_);
  logged_discarded_ = parser_.discarded();
}

}  // namespace qservo::sim
