#pragma once
// A simulated Pelco-D pan-tilt head (docs/devices/pelco_d.md): the ByteDevice
// that answers a host's 7-byte frames over the simulated Drive's dynamics, served by
// ByteServer on a pty.
//
// Conventions:
//  - The head is always powered and always follows: there is no enable in Pelco-D. Set pan
//    (0x4B) and set tilt (0x4D) move that axis to the position at the head's own speed (the
//    model's max_vel_dps and max_acc_dps2, the Drive's profile); query pan (0x51) and tilt
//    (0x53) are answered with the current position (0x59, 0x5B).
//  - Head angles map to joint angles with the device file's pelco_d settings
//    (pelco_d::joint_from_head, unwrapped near the axis's current target); a position beyond an
//    axis's travel is clamped to it (a real head's own end stops), and logged.
//  - Frames for another address are ignored, as on a shared RS-485 line; so is any command
//    qservo does not use (zoom, presets, speeds), counted and logged.
//  - No watchdog (a head holds its last position); the fault plan's drive fault stops the head
//    where it is (it then ignores positions), frozen feedback answers queries with the frozen
//    position.
#include <cstdint>
#include <memory>

#include "qservo/base/expected.hpp"
#include "qservo/device/device_model.hpp"
#include "qservo/protocol/pelco_d.hpp"
#include "qservo/sim/byte_device.hpp"
#include "qservo/sim/drive.hpp"
#include "qservo/sim/fault_plan.hpp"
#include "qservo/sim/sim_params.hpp"

namespace qservo::sim {

class PelcoDHead final : public ByteDevice {
 public:
  /// A pan_tilt model (two axes), the head's address 1..255 and settings; the plan's fault_unit
  /// must be 0 (one head).
  [[nodiscard]] static Expected<std::unique_ptr<PelcoDHead>> create(const DeviceModel& model, const SimParams& params,
                                                                    std::uint8_t address,
                                                                    const pelco_d::HeadSettings& settings,
                                                                    const FaultPlan& faults);

  void receive(DeviceTime t, std::span<const std::uint8_t> in, ByteReplies& out) override;
  void advance(DeviceTime t, ByteReplies& out) override;
  void report() override;
  [[nodiscard]] DeviceFeedback feedback() const noexcept override { return drive_.feedback(); }
  [[nodiscard]] const char* describe() const noexcept override { return "Pelco-D pan-tilt head"; }

  /// Counters, for tests: frames for this head that it executed, frames for other addresses,
  /// frames it does not serve.
  [[nodiscard]] std::uint64_t executed() const noexcept { return executed_; }
  [[nodiscard]] std::uint64_t foreign() const noexcept { return foreign_; }
  [[nodiscard]] std::uint64_t ignored() const noexcept { return ignored_; }
  [[nodiscard]] const Drive& drive() const noexcept { return drive_; }

 private:
  PelcoDHead(const DeviceModel& model, const SimParams& params, std::uint8_t address,
             const pelco_d::HeadSettings& settings, const FaultPlan& faults);
  void handle(const pelco_d::Frame& f, DeviceTime t, ByteReplies& out);

  DeviceModel model_;
  std::uint8_t address_;
  pelco_d::HeadSettings settings_;
  Drive drive_;
  FaultInjector injector_;
  pelco_d::Parser parser_;
  DeviceCommand command_;
  std::uint64_t executed_ = 0;
  std::uint64_t foreign_ = 0;
  std::uint64_t ignored_ = 0;
  std::uint64_t clamped_ = 0;
  // What report() last logged.
  DriveState logged_state_ = DriveState::kDisabled;
  FaultCode logged_fault_ = FaultCode::kNone;
  bool logged_frozen_ = false;
  std::uint64_t logged_foreign_ = 0;
  std::uint64_t logged_ignored_ = 0;
  std::uint64_t logged_clamped_ = 0;
  std::uint64_t logged_discarded_ = 0;
};

}  // namespace qservo::sim
