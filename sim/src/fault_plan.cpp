#include "qservo/sim/fault_plan.hpp"

#include "qservo/sim/drive.hpp"

namespace qservo::sim {

Expected<FaultPlan> validate(FaultPlan p) {
  if (!(p.drop_reply_percent >= 0.0 && p.drop_reply_percent <= 100.0))
    return fail_at("drop_reply_percent", "must be in [0, 100]");
  if (!(p.corrupt_crc_percent >= 0.0 && p.corrupt_crc_percent <= 100.0))
    return fail_at("corrupt_crc_percent", "must be in [0, 100]");
  if (p.reply_delay < std::chrono::microseconds(0) || p.reply_delay > std::chrono::seconds(10))
    return fail_at("reply_delay", "must be in 0..10 s");
  const auto negative = [](const std::optional<DeviceTime>& t) { return t && t->count() < 0; };
  if (negative(p.close_at)) return fail_at("close_at", "must not be negative");
  if (negative(p.stop_answering_at)) return fail_at("stop_answering_at", "must not be negative");
  if (p.resume_answering_at && !(p.stop_answering_at && *p.resume_answering_at > *p.stop_answering_at))
    return fail_at("resume_answering_at", "must come after stop_answering_at");
  if (negative(p.drive_fault_at)) return fail_at("drive_fault_at", "must not be negative");
  if (negative(p.freeze_feedback_at)) return fail_at("freeze_feedback_at", "must not be negative");
  if (p.fault_unit > 247) return fail_at("fault_unit", "must be 0 (every drive) or a unit id 1..247");
  return p;
}

bool FaultInjector::take_close(DeviceTime t) noexcept {
  if (closed_ || !plan_.close_at || t < *plan_.close_at) return false;
  closed_ = true;
  return true;
}

void FaultInjector::advance(Drive& drive, DeviceTime t) noexcept {
  // One device, one drive: the unit is the device's own (checked where the plan is made).
  struct OneDrive {
    Drive& d;
    void advance_to(DeviceTime at) noexcept { d.advance_to(at); }
    void raise_drive_fault(std::uint8_t) noexcept { d.raise_drive_fault(); }
    void freeze_feedback(bool f) noexcept { d.freeze_feedback(f); }
  } target{drive};
  advance_target(target, t);
}

}  // namespace qservo::sim
