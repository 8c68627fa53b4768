#pragma once
// The register map `generic` (or an inline map with its fields, docs/reference/generic-register-map.md) over one
// simulated Drive: one Modbus unit, a RegisterDevice for the shared Modbus wire.
//
// Conventions:
//  - Served: FC03 and FC04 (read), FC06 and FC16 (write), FC23 (write, then read), with the
//    exception replies of RegisterAccess. Feedback is mirrored into the holding registers
//    (FC23 reads holding registers on every implementation) and into the input registers.
//  - A write is applied to the drive before the same request's read part is rendered, so an
//    FC23 reply echoes the heartbeat it carried.
//  - The plan's timed faults (drive fault 4, frozen feedback) fire on the device's clock; its
//    reply faults belong to the wire.
#include <cstdint>
#include <vector>

#include "qservo/device/device_model.hpp"
#include "qservo/sim/drive.hpp"
#include "qservo/sim/fault_plan.hpp"
#include "qservo/sim/register_device.hpp"

namespace qservo::sim {

class GenericMapDevice final : public RegisterDevice {
 public:
  /// Preconditions: model, params and map validated for each other (ModbusServer::create).
  GenericMapDevice(const DeviceModel& model, const SimParams& params, const RegisterMap& map, std::uint8_t unit_id,
                   const FaultPlan& faults);

  [[nodiscard]] bool serves(std::uint8_t unit) const noexcept override { return unit == unit_; }
  [[nodiscard]] std::optional<std::uint8_t> sole_unit() const noexcept override { return unit_; }
  [[nodiscard]] Answer execute(std::uint8_t unit, std::span<const std::uint8_t> pdu, DeviceTime t,
                               std::span<std::uint8_t> reply) noexcept override;
  void advance(DeviceTime t) noexcept override;
  void report() override;
  [[nodiscard]] DeviceFeedback feedback() const noexcept override { return drive_.feedback(); }
  [[nodiscard]] std::optional<std::uint16_t> heartbeat() const noexcept override { return holding_[map_.heartbeat]; }

  [[nodiscard]] const Drive& drive() const noexcept { return drive_; }

 private:
  void mirror() noexcept;
  void apply_writes(const ModbusRequest& r, DeviceTime t) noexcept;
  [[nodiscard]] codec::RegisterImage holding() noexcept { return {holding_, 0}; }
  [[nodiscard]] codec::RegisterImage input() noexcept { return {input_, 0}; }

  RegisterMap map_;
  std::size_t axes_ = 0;
  std::uint8_t unit_ = 1;
  RegisterAccess access_;
  std::vector<bool> is_target_;  // per address: a target_pos/target_vel register
  Drive drive_;
  FaultInjector injector_;
  std::vector<std::uint16_t> holding_;
  std::vector<std::uint16_t> input_;
  // What report() last logged.
  DriveState logged_state_ = DriveState::kDisabled;
  FaultCode logged_fault_ = FaultCode::kNone;
  bool logged_frozen_ = false;
};

}  // namespace qservo::sim
