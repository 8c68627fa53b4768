#pragma once
// drivers::MavlinkGimbalDevice: the Device port over a MAVLink gimbal device (Gimbal Protocol v2)
// on UDP or a serial line, qservod acting as the gimbal's manager (docs/devices/mavlink_gimbal.md);
// frames, messages and the FLU <-> FRD conversion are pure
// (core/protocol/include/qservo/protocol/mavlink.hpp), the wire is a ByteLink (byte_link.hpp).
//
// Conventions:
//  - Ids: frames go out as `mavlink.system`/`mavlink.component` (default 1/191, an onboard
//    computer) to `target_system`/`target_component` (default 1/154, MAV_COMP_ID_GIMBAL); only
//    frames from the target are taken. HEARTBEAT once a second (MAV_TYPE_ONBOARD_CONTROLLER,
//    MAV_AUTOPILOT_INVALID: a manager on a companion computer, not a flight controller),
//    from configure() on.
//  - configure(): COMMAND_LONG MAV_CMD_REQUEST_MESSAGE (512) for GIMBAL_DEVICE_INFORMATION,
//    resent every second until it comes, for kInformationTimeout (then kUnreachable, naming the
//    ids heard instead, if any); the device file's travel checked against the gimbal's limits
//    in qservo's joint convention (kMismatch naming the axis field; NaN limits unchecked; a
//    continuous yaw needs SUPPORTS_INFINITE_YAW, yaw_frame earth SUPPORTS_YAW_IN_EARTH_FRAME);
//    MAV_CMD_SET_MESSAGE_INTERVAL (511) for GIMBAL_DEVICE_ATTITUDE_STATUS at the device rate;
//    the first status gives the measured pose (IK nearest the zero pose). Nothing moves.
//  - Enable: the v2 device messages have no motor enable. The enable bit starts the stream of
//    GIMBAL_DEVICE_SET_ATTITUDE (one per exchange); clearing it stops the stream, and the gimbal
//    holds its last attitude or returns to neutral by its own settings (the gimbal's concern).
//  - Each enabled exchange sends q = FK(setpoint) in FRD and ω = J θ̇ in FRD (the frame of q:
//    the vehicle's, or North's with yaw_frame earth), flags ROLL_LOCK | PITCH_LOCK |
//    YAW_IN_VEHICLE_FRAME (or YAW_IN_EARTH_FRAME). A setpoint that is not finite or outside a
//    limited axis's travel is never sent: the exchange reports kHold with FaultCode::kLimit.
//  - Feedback: GIMBAL_DEVICE_ATTITUDE_STATUS, converted to FLU, through the chain's IK to joints
//    (the branch nearest the previous feedback), rates from its angular velocity through the
//    Jacobian (zero when the gimbal sends NaN). An exchange waits for a status newer than the
//    last within kPeriodBudget of the period, then takes what else has arrived without waiting
//    (the newest status counts: no backlog after a stall); none: kMissed (the feedback
//    untouched). No status for kStatusTimeout (1 s): kLost. The status is as old as the time
//    since its frame arrived (UDP: the kernel's receive time) plus its time on a serial line:
//    the feedback carries its joints to now by its own rates, for at most
//    kMaxExtrapolation_s (the gimbal streams on its own schedule, so an exchange finds a
//    status up to one interval old, 10 ms at 100 Hz: at 60°/s a 0.6° lag otherwise).
//  - Faults: failure flags encoder, power, motor, software or comms latch FaultCode::kDriveFault
//    (FaultDetail.code = the failure flags, .state = the first flag's name) and kHold; the
//    stream of setpoints stops. A fault reset clears the latch once the gimbal reports no
//    failure. AT_ROLL/PITCH/YAW_LIMIT set StatusBit::kAtLimit.
//  - exchange() is noexcept and allocation-free.
#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "qservo/base/expected.hpp"
#include "qservo/device/device.hpp"
#include "qservo/device/device_model.hpp"
#include "qservo/joints/kinematics.hpp"
#include "qservo/protocol/mavlink.hpp"
#include "qservo/protocol/transport.hpp"

namespace qservo::drivers {

namespace detail {
class ByteLink;
}  // namespace detail

/// How long configure() waits for GIMBAL_DEVICE_INFORMATION (requested every second) and then
/// for the first attitude status.
inline constexpr std::chrono::milliseconds kInformationTimeout{3000};
/// Silence after which the link is lost (docs/reference/device-file.md, "Link health": MAVLink 1 s without status).
inline constexpr std::chrono::milliseconds kStatusTimeout{1000};
/// The longest a status's joints are carried forward by its rates (older: as they were).
inline constexpr double kMaxExtrapolation_s = 0.05;
/// HEARTBEAT period (the MAVLink heartbeat microservice: 1 Hz).
inline constexpr std::chrono::milliseconds kHeartbeatPeriod{1000};

/// What the gimbal says about itself (qservo probe).
struct MavlinkGimbalReport {
  mavlink::GimbalDeviceInformation info;
  std::uint8_t sysid = 0;
  std::uint8_t compid = 0;
  JointVector joints_rad;       ///< the current attitude as device angles
  bool attitude_known = false;  ///< a status came (joints_rad is the gimbal's attitude)
  std::uint32_t failure_flags = 0;
  std::uint16_t flags = 0;
  /// The device file does not fit the gimbal (configure()'s kMismatch): what, which field.
  std::optional<Error> mismatch;
};

class MavlinkGimbalDevice final : public DeviceAdapter {
 public:
  /// Checks what needs no contact (the chain, the axes against MAVLink's roll/pitch/yaw, the
  /// ids) and opens the link (UDP or serial).
  [[nodiscard]] static Expected<std::unique_ptr<MavlinkGimbalDevice>> create(const DeviceModel& model,
                                                                             const TransportSpec& transport,
                                                                             const mavlink::GimbalSettings& settings);
  /// The same over a link already open (tests: an in-process gimbal).
  [[nodiscard]] static Expected<std::unique_ptr<MavlinkGimbalDevice>> create(const DeviceModel& model,
                                                                             const mavlink::GimbalSettings& settings,
                                                                             std::unique_ptr<detail::ByteLink> link);
  ~MavlinkGimbalDevice() override;

  [[nodiscard]] Expected<DeviceInfo> configure(DeviceTime t, const DeviceSettings& settings) override;
  [[nodiscard]] IoResult activate(DeviceTime t) override;
  /// Stops the stream of setpoints (the gimbal holds by its own settings).
  [[nodiscard]] IoResult deactivate(DeviceTime t) override;
  [[nodiscard]] IoResult exchange(DeviceTime t, const DeviceCommand& command,
                                  DeviceFeedback& feedback) noexcept override;
  [[nodiscard]] std::size_t axis_count() const noexcept override { return n_; }

  /// configure() and what it learned, without moving the gimbal.
  [[nodiscard]] Expected<MavlinkGimbalReport> probe(DeviceTime t);
  [[nodiscard]] const std::string& endpoint() const noexcept;
  /// Frames the parser refused (bad checksum, signed, unknown), for tests and status.
  [[nodiscard]] const mavlink::Parser::Counts& parse_counts() const noexcept { return parser_.counts(); }

 private:
  MavlinkGimbalDevice(const DeviceModel& model, const KinematicChain& chain, const mavlink::GimbalSettings& settings,
                      std::unique_ptr<detail::ByteLink> link);

  template <typename M>
  bool send(const M& m) noexcept;
  void send_heartbeat(DeviceTime t) noexcept;
  bool send_command(mavlink::MavCmd cmd, float p1, float p2) noexcept;
  /// Reads what has arrived until the deadline or until `done()`; each frame from the target
  /// goes to take().
  template <typename Done>
  bool pump(std::chrono::steady_clock::time_point deadline, Done&& done) noexcept;
  void take(const mavlink::Frame& f) noexcept;
  [[nodiscard]] Expected<bool> check_limits(const mavlink::GimbalDeviceInformation& info) const;
  /// The status as joints (IK nearest the last feedback).
  void joints_from_status() noexcept;
  /// How old the status is now [s] (its arrival plus its wire time), within kMaxExtrapolation_s.
  [[nodiscard]] double status_age_s() const noexcept;
  void fill(const DeviceCommand& command, DeviceFeedback& feedback) const noexcept;

  std::size_t n_ = 0;
  DeviceModel model_;
  KinematicChain chain_;
  mavlink::GimbalSettings settings_;
  std::unique_ptr<detail::ByteLink> link_;
  mavlink::Parser parser_;
  mavlink::Sender sender_;
  std::array<std::uint8_t, mavlink::kMaxFrame> tx_{};
  std::array<std::uint8_t, 2048> rx_{};

  // What arrived (take()).
  std::optional<mavlink::GimbalDeviceInformation> info_;
  std::optional<mavlink::CommandAck> interval_ack_;
  mavlink::GimbalDeviceAttitudeStatus status_{};
  std::chrono::steady_clock::time_point status_arrived_{};  ///< when its frame arrived (ByteLink::arrived())
  double status_wire_s_ = 0.0;                              ///< its frame's time on a serial line [s]
  std::uint64_t statuses_ = 0;                              ///< statuses taken since configure()
  std::uint32_t failures_seen_ = 0;              ///< fault flags of the statuses taken since the last exchange
  std::uint8_t heard_sys_ = 0, heard_comp_ = 0;  ///< another sender heard (for the unreachable message)

  // Derived state.
  JointVector joints_rad_;
  JointVector rates_rad_s_;
  double ahead_s_ = 0.0;             ///< how far the feedback carries the status's joints by its rates [s]
  std::uint64_t statuses_used_ = 0;  ///< the statuses_ count the feedback was made from
  DeviceTime last_status_t_{0};
  DeviceTime last_heartbeat_t_{0};
  bool heartbeat_sent_ = false;
  bool enabled_ = false;
  bool faulted_ = false;
  std::uint32_t fault_flags_ = 0;
  bool limit_refused_ = false;
  bool reset_seen_ = false;
  std::chrono::nanoseconds budget_{0};
};

}  // namespace qservo::drivers
