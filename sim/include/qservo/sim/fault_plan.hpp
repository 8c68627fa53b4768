#pragma once
// Fault injection for the simulated device: what to break, when, and the seeded dice that
// decide which replies break, so a failing test replays exactly with the same seed.
//
// Conventions:
//  - Times are DeviceTime on the simulated device's clock: for SimDevice the caller's clock,
//    for the Modbus server the time since it started serving.
//  - Reply faults model the wire and the drive's communication processor: a dropped reply
//    means the request was executed but its answer lost; "stop answering" means requests are
//    no longer executed nor answered (a hung interface; the drive's watchdog then trips).
//  - CRC corruption exists only where frames carry a CRC (Modbus RTU).
//  - The drive fault applies to the drive of `fault_unit` on a line of CiA 402 drives; 0 means
//    every drive (and is the only value the single-unit generic device takes, besides its own
//    unit id).
#include <chrono>
#include <cstdint>
#include <optional>
#include <random>

#include "qservo/base/expected.hpp"
#include "qservo/device/device.hpp"

namespace qservo::sim {

class Drive;

struct FaultPlan {
  double drop_reply_percent = 0.0;              ///< [%] of replies withheld (requests still executed)
  std::chrono::microseconds reply_delay{0};     ///< every reply leaves this much later [µs]
  double corrupt_crc_percent = 0.0;             ///< [%] of RTU replies sent with a broken CRC
  std::optional<DeviceTime> close_at;           ///< drop the connection once at this time
  std::optional<DeviceTime> stop_answering_at;  ///< from this time on, ignore every request
  /// With stop_answering_at: answer again from this time on (a silence of the difference: a
  /// busy interface, a stalled gateway), as if nothing had been received meanwhile.
  std::optional<DeviceTime> resume_answering_at;
  std::optional<DeviceTime> drive_fault_at;      ///< latch a drive fault (generic: fault 4) at this time
  std::uint8_t fault_unit = 0;                   ///< the unit the drive fault hits; 0 = every drive
  std::optional<DeviceTime> freeze_feedback_at;  ///< from this time on, positions/velocities stop updating
  std::uint64_t seed = 1;                        ///< seed of the drop and corruption dice
};

/// Checks ranges: percentages in [0, 100], delay at most 10 s, times not negative, fault_unit
/// 0..247 (whether the device has that unit is the device's check).
/// The message starts with the field name.
[[nodiscard]] Expected<FaultPlan> validate(FaultPlan plan);

/// Rolls the dice of a plan and fires its timed faults once each.
class FaultInjector {
 public:
  explicit FaultInjector(FaultPlan plan = {}) : plan_(plan), rng_(plan.seed) {}

  /// True for the reply that is to be lost (one draw per reply).
  [[nodiscard]] bool drop_reply() noexcept { return roll(plan_.drop_reply_percent); }
  /// True for the reply whose CRC is to be broken (one draw per reply).
  [[nodiscard]] bool corrupt_reply() noexcept { return roll(plan_.corrupt_crc_percent); }
  [[nodiscard]] std::chrono::microseconds reply_delay() const noexcept { return plan_.reply_delay; }
  [[nodiscard]] bool answering(DeviceTime t) const noexcept {
    return !plan_.stop_answering_at || t < *plan_.stop_answering_at ||
           (plan_.resume_answering_at && t >= *plan_.resume_answering_at);
  }
  /// True once, at the first call at or after close_at.
  [[nodiscard]] bool take_close(DeviceTime t) noexcept;
  /// Advances the drive to t, firing the drive fault and the feedback freeze at their own
  /// times on the way, so their effects land on the simulated clock exactly.
  void advance(Drive& drive, DeviceTime t) noexcept;
  /// The same for any target with advance_to(DeviceTime), raise_drive_fault(std::uint8_t unit)
  /// (the plan's fault_unit) and freeze_feedback(bool): a line of drives.
  template <class Target>
  void advance_target(Target& target, DeviceTime t) noexcept {
    for (;;) {
      const bool fault_due = !drive_fault_fired_ && plan_.drive_fault_at && *plan_.drive_fault_at <= t;
      const bool freeze_due = !freeze_fired_ && plan_.freeze_feedback_at && *plan_.freeze_feedback_at <= t;
      if (!fault_due && !freeze_due) break;
      if (fault_due && (!freeze_due || *plan_.drive_fault_at <= *plan_.freeze_feedback_at)) {
        target.advance_to(*plan_.drive_fault_at);
        target.raise_drive_fault(plan_.fault_unit);
        drive_fault_fired_ = true;
      } else {
        target.advance_to(*plan_.freeze_feedback_at);
        target.freeze_feedback(true);
        freeze_fired_ = true;
      }
    }
    target.advance_to(t);
  }

  [[nodiscard]] const FaultPlan& plan() const noexcept { return plan_; }

 private:
  bool roll(double percent) noexcept {
    if (percent <= 0.0) return false;
    return std::uniform_real_distribution<double>(0.0, 100.0)(rng_) < percent;
  }

  FaultPlan plan_;
  std::mt19937_64 rng_;
  bool closed_ = false;
  bool drive_fault_fired_ = false;
  bool freeze_fired_ = false;
};

}  // namespace qservo::sim
