#pragma once
// drivers::SimpleBgcDevice: the Device port over a SimpleBGC gimbal controller (BaseCam serial
// API v2) on a serial line, through the byte wire (ByteLink). docs/devices/simplebgc.md; the
// frames, units, mapping and wire budget are pure (core/protocol/include/qservo/protocol/simplebgc.hpp).
//
// Conventions:
//  - configure(): opens the port, sends BOARD_INFO and waits for its answer (kConfigureTries
//    tries of kConfigureWait): no answer is kUnreachable; firmware older than 2.60 (the first
//    with CONTROL_FLAG_HIGH_RES_SPEED and per-axis modes) is kMismatch. The reply is kept for
//    probe. The watchdog setting has no meaning here (SimpleBGC has no heartbeat).
//  - Enable (the command's enable bit): MOTORS_ON when it rises, MOTORS_OFF (mode 0, normal)
//    when it falls, each confirmed (CMD_CONFIRM with its id) within the cycle; unconfirmed, it
//    is sent again next cycle. deactivate() sends MOTORS_OFF when the motors are on.
//  - Each cycle: while the motors are on, one CMD_CONTROL in MODE_SPEED_ANGLE for all three
//    axes (angle from the command's position, speed from its velocity feedforward, both through
//    the mapping; high-resolution speed per axis when it fits), then CMD_GET_ANGLES, sent
//    together; the cycle ends when the angles arrive. Input left from an earlier cycle is
//    discarded first, so a late reply is never taken for this one's.
//  - Confirmations are matched by the id they carry (67 for CMD_CONTROL, 77/109 for the
//    motors); a CMD_CONFIRM for anything else is ignored. A controller set to NO_CONFIRM
//    works too: only the angles end a cycle.
//  - CMD_ERROR for a command of this cycle latches a fault: kHold, FaultCode::kDriveFault with
//    FaultDetail.code = the controller's error code (simplebgc::ErrorCode), counted as an
//    exception of that code. CMD_CONTROL keeps being sent (the loop's setpoints decelerate to
//    rest and hold: a gimbal must not go limp). The fault-reset bit's rising edge clears the
//    latch and sends MOTORS_ON again (the controller restarts its motors) if enabled.
//  - A setpoint the protocol cannot carry (beyond ±720°, faster than 4000 °/s; the loader's
//    mapping check makes this impossible for a valid file) is not sent: fault kLimit, kHold.
//  - No angles within kPeriodBudget of the period: kMissed (feedback untouched); the port
//    gone: kLost. One link outcome per exchange.
//  - Feedback: positions are the controller's IMU angles through the mapping (its 360/16384°
//    step), velocities its target speeds (it reports no measured speed); heartbeat_echo is the
//    command's heartbeat (the angles answer this cycle's request: input was discarded first).
//  - exchange() is noexcept and allocation-free.
#include <array>
#include <chrono>
#include <memory>
#include <string>

#include "qservo/base/expected.hpp"
#include "qservo/device/device.hpp"
#include "qservo/device/device_model.hpp"
#include "qservo/protocol/simplebgc.hpp"
#include "qservo/protocol/transport.hpp"

namespace qservo::drivers {

namespace detail {
class ByteLink;
}  // namespace detail

/// What the controller says about itself (qservo probe; the motors are not switched on).
struct SimpleBgcReport {
  simplebgc::BoardInfo board{};
  simplebgc::Angles angles{};                      ///< raw, per controller axis
  std::array<double, kMaxDeviceAxes> joint_rad{};  ///< the same through the mapping, per joint
};

class SimpleBgcDevice final : public DeviceAdapter {
 public:
  static constexpr int kConfigureTries = 3;
  static constexpr std::chrono::milliseconds kConfigureWait{300};
  /// The oldest firmware qservo drives: 2.60 (CONTROL_FLAG_HIGH_RES_SPEED).
  static constexpr std::uint16_t kMinFirmware = 2600;

  /// Checks what needs no contact (the transport, the mapping against the model, the rate
  /// against the wire). The port is opened by configure().
  [[nodiscard]] static Expected<std::unique_ptr<SimpleBgcDevice>> create(const DeviceModel& model,
                                                                         const TransportSpec& transport,
                                                                         const simplebgc::Mapping& mapping);
  /// The same over a link the caller opened (tests: an in-process wire).
  [[nodiscard]] static Expected<std::unique_ptr<SimpleBgcDevice>> create(const DeviceModel& model,
                                                                         const TransportSpec& transport,
                                                                         const simplebgc::Mapping& mapping,
                                                                         std::unique_ptr<detail::ByteLink> link);
  ~SimpleBgcDevice() override;

  [[nodiscard]] Expected<DeviceInfo> configure(DeviceTime t, const DeviceSettings& settings) override;
  [[nodiscard]] IoResult activate(DeviceTime t) override;
  /// MOTORS_OFF when the motors are on, then no cyclic exchange.
  [[nodiscard]] IoResult deactivate(DeviceTime t) override;
  [[nodiscard]] IoResult exchange(DeviceTime t, const DeviceCommand& command,
                                  DeviceFeedback& feedback) noexcept override;
  [[nodiscard]] std::size_t axis_count() const noexcept override { return simplebgc::kAxes; }

  /// BOARD_INFO (configuring if needed) and one GET_ANGLES; never switches the motors on.
  [[nodiscard]] Expected<SimpleBgcReport> probe();
  /// The BOARD_INFO answer of the last configure().
  [[nodiscard]] const simplebgc::BoardInfo& board_info() const noexcept { return board_; }
  [[nodiscard]] const simplebgc::Mapping& mapping() const noexcept { return mapping_; }
  [[nodiscard]] std::string endpoint() const;

 private:
  SimpleBgcDevice(const DeviceModel& model, const TransportSpec& transport, const simplebgc::Mapping& mapping,
                  std::unique_ptr<detail::ByteLink> link);
  enum class Wait : std::uint8_t { kGot, kTimeout, kBroken };
  /// Frames one command into the transmit buffer at `at`; returns the new end.
  [[nodiscard]] std::size_t put(std::size_t at, std::uint8_t cmd, std::span<const std::uint8_t> payload) noexcept;
  /// Reads frames until one with id `cmd` (and, for a confirmation, answering `answers`)
  /// arrives or the deadline passes; CMD_ERRORs on the way are handled by on_error().
  [[nodiscard]] Wait await(std::uint8_t cmd, std::chrono::steady_clock::time_point deadline) noexcept;
  void on_frame(const simplebgc::Frame& f) noexcept;
  [[nodiscard]] IoResult lost() noexcept;
  [[nodiscard]] Expected<bool> open();

  DeviceModel model_;
  TransportSpec transport_;
  simplebgc::Mapping mapping_;
  std::unique_ptr<detail::ByteLink> link_;
  bool own_link_ = true;  ///< opened by configure() (and reopened after a loss); false: the caller's
  std::chrono::nanoseconds budget_{0};
  simplebgc::BoardInfo board_{};
  simplebgc::Parser parser_;
  std::array<std::uint8_t, 2 * simplebgc::kMaxFrame> tx_{};
  std::array<std::uint8_t, 512> rx_{};

  // What the frames of the exchange in progress said.
  struct Seen {
    bool angles = false;
    bool control_confirmed = false;
    bool motors_confirmed = false;
    std::uint8_t motors_cmd = 0;  ///< MOTORS_ON or OFF sent this cycle; 0: none
    bool error = false;
    std::uint8_t error_cmd = 0;
    std::uint8_t error_code = 0;
    bool board = false;
    simplebgc::Angles last_angles{};
  } seen_{};

  bool motors_on_ = false;  ///< as last confirmed
  bool fault_ = false;      ///< latched until the fault-reset edge
  FaultCode fault_code_ = FaultCode::kNone;
  std::uint16_t error_code_ = 0;
  bool reset_seen_ = false;
};

}  // namespace qservo::drivers
