#pragma once
// sim::SimDevice: the simulated drive behind core's Device port, in process, on the caller's
// clock. Tests step it deterministically and faster than real time; the daemon uses it for
// `transport: {kind: sim}`.
//
// Conventions:
//  - Every call advances the simulated drive to the time it is given (whole dynamics steps).
//  - Fault injection (FaultPlan, times on the caller's clock): dropped replies and "stop
//    answering" make exchange() return kMissed (a dropped reply's command is still executed,
//    as on a wire where only the answer is lost); close_at makes the next call return kLost
//    until configure() runs again; the drive fault and the feedback freeze act on the drive.
//    Reply delay and CRC corruption only exist on a wire (ModbusServer).
//  - exchange() returns kHold while the drive reports a fault or a quick stop.
//  - link_counters() counts as a wire would see it: a reply that does not come is a timeout,
//    a close a disconnect.
#include <memory>

#include "qservo/base/expected.hpp"
#include "qservo/device/device.hpp"
#include "qservo/device/device_model.hpp"
#include "qservo/sim/drive.hpp"
#include "qservo/sim/fault_plan.hpp"
#include "qservo/sim/sim_params.hpp"

namespace qservo::sim {

class SimDevice final : public DeviceAdapter {
 public:
  /// Validates the parameters and the plan against the model; the error names the field.
  [[nodiscard]] static Expected<std::unique_ptr<SimDevice>> create(const DeviceModel& model, SimParams params,
                                                                   FaultPlan faults = {},
                                                                   DeviceTime start = DeviceTime{0});

  [[nodiscard]] Expected<DeviceInfo> configure(DeviceTime t, const DeviceSettings& settings) override;
  [[nodiscard]] IoResult activate(DeviceTime t) override;
  [[nodiscard]] IoResult deactivate(DeviceTime t) override;
  [[nodiscard]] IoResult exchange(DeviceTime t, const DeviceCommand& command,
                                  DeviceFeedback& feedback) noexcept override;
  [[nodiscard]] std::size_t axis_count() const noexcept override { return drive_.axis_count(); }

  /// The drive itself, to inspect the true physics or to inject a fault by hand.
  [[nodiscard]] Drive& drive() noexcept { return drive_; }
  [[nodiscard]] const Drive& drive() const noexcept { return drive_; }

 private:
  SimDevice(const DeviceModel& model, const SimParams& params, const FaultPlan& faults, DeviceTime start);
  /// Advances to t and decides whether this exchange gets through.
  [[nodiscard]] IoResult reach(DeviceTime t) noexcept;

  Drive drive_;
  FaultInjector faults_;
};

}  // namespace qservo::sim
