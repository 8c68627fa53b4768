#pragma once
// A simulated SimpleBGC gimbal controller (BaseCam serial API v2, core/protocol/include/qservo/protocol/simplebgc.hpp)
// over the shared drive dynamics (Drive), as a ByteDevice for the byte wire (ByteServer: a pty).
//
// Conventions:
//  - Answers: BOARD_INFO (board 3.0, firmware kFirmwareVersion, init done), MOTORS_ON and
//    MOTORS_OFF (the drive's enable, each with CMD_CONFIRM), CMD_CONTROL (MODE_SPEED_ANGLE on
//    every axis: the angles as targets with the speeds as velocity feedforward, CMD_CONFIRM),
//    CMD_GET_ANGLES (the drive's positions, rounded to the protocol's 360/16384° step, and the
//    target angles and speeds last commanded). Another mode, a wrong payload size or an unknown
//    command gets CMD_ERROR with the matching code; nothing else changes.
//  - Confirmations stay on (the controller's default; CONTROL_CONFIG is answered with
//    CMD_ERROR kNotSupported, so a host that relies on NO_CONFIRM finds out).
//  - Frames with a wrong header checksum or CRC are ignored (counted, logged by report()).
//  - MOTORS_OFF powers the drive off (the axes coast, as a real controller's motors do).
//    MOTORS_ON powers it on from the measured pose and clears a latched fault, as switching a
//    real controller's motors on again restarts them.
//  - The plan's drive fault: the drive latches fault 4 and holds (decelerates and stays);
//    from then on every CMD_CONTROL is answered CMD_ERROR kOperationFailed (10) and not
//    applied, until MOTORS_ON. GET_ANGLES keeps answering.
//  - The drive's heartbeat watchdog is off (SimpleBGC has no heartbeat); a host that falls
//    silent leaves the targets extrapolated for kMaxExtrapolation, then held (drive.hpp).
//  - The mapping is the device file's: joint angle -> controller angle = sign × joint angle.
#include <cstdint>
#include <memory>

#include "qservo/base/expected.hpp"
#include "qservo/device/device_model.hpp"
#include "qservo/protocol/simplebgc.hpp"
#include "qservo/sim/byte_device.hpp"
#include "qservo/sim/drive.hpp"
#include "qservo/sim/fault_plan.hpp"
#include "qservo/sim/sim_params.hpp"

namespace qservo::sim {

class SimpleBgcController final : public ByteDevice {
 public:
  /// BOARD_INFO's firmware version (2.73b0) and board version (3.0).
  static constexpr std::uint16_t kFirmwareVersion = 2730;
  static constexpr std::uint8_t kBoardVersion = 30;
  /// The error code of a CMD_CONTROL refused while the drive is in fault.
  static constexpr simplebgc::ErrorCode kFaultError = simplebgc::ErrorCode::kOperationFailed;

  /// Precondition: params validated against the model; the mapping validated (simplebgc::validate).
  [[nodiscard]] static Expected<std::unique_ptr<SimpleBgcController>> create(const DeviceModel& model,
                                                                             const SimParams& params,
                                                                             const simplebgc::Mapping& mapping,
                                                                             const FaultPlan& faults,
                                                                             DeviceTime start = DeviceTime{0});

  void receive(DeviceTime t, std::span<const std::uint8_t> in, ByteReplies& out) override;
  void advance(DeviceTime t, ByteReplies& out) override;
  void report() override;
  [[nodiscard]] DeviceFeedback feedback() const noexcept override { return drive_.feedback(); }
  [[nodiscard]] const char* describe() const noexcept override { return "SimpleBGC 2.73b0 controller"; }

  /// For tests: what the controller has done.
  struct Counters {
    std::uint64_t controls = 0;  ///< CMD_CONTROL applied
    std::uint64_t confirms = 0;
    std::uint64_t errors = 0;  ///< CMD_ERROR sent
    std::uint64_t angles = 0;  ///< GET_ANGLES answered
  };
  [[nodiscard]] const Counters& counters() const noexcept { return counters_; }
  [[nodiscard]] bool motors_on() const noexcept { return motors_on_; }
  [[nodiscard]] const Drive& drive() const noexcept { return drive_; }
  [[nodiscard]] std::uint64_t bad_frames() const noexcept { return parser_.bad_crcs() + parser_.bad_headers(); }

 private:
  SimpleBgcController(const DeviceModel& model, const SimParams& params, const simplebgc::Mapping& mapping,
                      const FaultPlan& faults, DeviceTime start);
  void handle(DeviceTime t, const simplebgc::Frame& f, ByteReplies& out);
  void send(std::uint8_t cmd, std::span<const std::uint8_t> payload, ByteReplies& out);
  void confirm(std::uint8_t cmd, ByteReplies& out);
  void error(std::uint8_t cmd, simplebgc::ErrorCode code, ByteReplies& out);
  void motors(DeviceTime t, bool on);

  std::size_t n_ = 0;
  simplebgc::Mapping mapping_;
  Drive drive_;
  FaultInjector faults_;
  simplebgc::Parser parser_;
  DeviceCommand command_{};
  bool motors_on_ = false;
  simplebgc::Control last_control_{};
  Counters counters_{};
  // What report() last logged.
  bool logged_motors_ = false;
  FaultCode logged_fault_ = FaultCode::kNone;
  std::uint64_t logged_bad_ = 0;
  std::uint64_t refused_ = 0;
  std::uint64_t logged_refused_ = 0;
};

}  // namespace qservo::sim
