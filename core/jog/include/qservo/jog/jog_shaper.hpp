#pragma once
// From a JogReading to velocities: deadband, expo curve, scale, and the dead-man timeout.
// Pure: time comes in as a parameter [s] on any monotonic clock the caller keeps.
//
// Conventions:
//  - shape_axis(x): |x| <= deadband gives 0; above it the rest of the travel is rescaled to
//    [0, 1] ((|x| - deadband) / (1 - deadband)), so the output is continuous at the edge and
//    still reaches 1 at full deflection; then the expo curve y -> (1 - expo) y + expo y^3
//    (expo 0: linear, 1: cubic: fine control near the centre). Odd in x; |result| <= 1.
//  - World target: angular velocity of the device's end in the world frame (x forward, y
//    left, z up) [rad/s] = max_rad_s times the shaped rotation channels, mapped from the
//    SpaceMouse frame (x right, y towards the operator, z down; jog_decode.hpp) by
//    kSpaceMouseToWorld: world x = -ry, world y = -rx, world z = -rz. So twisting the cap
//    anticlockwise seen from above pans left (+z), tipping its top forward turns about +y (the
//    camera pitches down), rolling it to the right turns about +x. Translation channels are
//    not used for an orientation servo.
//  - Joint target: joint k's velocity [rad/s] = joint_max_rad_s[k] times the shaped channel
//    joints[k].channel, negated when joints[k].invert. The default [-rz, -rx, -ry] agrees with
//    the world mapping for pan about +z, tilt about +y and roll about +x.
//  - Dead-man: a reading counts for timeout_s after the time it was given to update(); after
//    that the command is zero (kTimeout, or kIdle when the last reading asked for no motion:
//    a SpaceMouse at rest stops sending reports). A device gone is zero for good (kGone).
//  - update() and command() are noexcept and allocation-free.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "qservo/base/expected.hpp"
#include "qservo/base/units.hpp"
#include "qservo/jog/jog_decode.hpp"

namespace qservo::jog {

/// Deadband then expo, as above. Preconditions: deadband in [0, 1), expo in [0, 1].
[[nodiscard]] double shape_axis(double x, double deadband, double expo) noexcept;

/// One world axis as a signed channel of the SpaceMouse frame.
struct SignedChannel {
  JogChannel channel = JogChannel::kRz;
  bool invert = false;
};
/// World x, y, z from the SpaceMouse frame (see the conventions above).
inline constexpr std::array<SignedChannel, 3> kSpaceMouseToWorld{
    {{JogChannel::kRy, true}, {JogChannel::kRx, true}, {JogChannel::kRz, true}}};

/// What the velocities drive.
enum class JogTarget : std::uint8_t {
  kWorld = 0,   ///< world-frame angular velocity (the loop's jog_world)
  kJoints = 1,  ///< joint velocities
};

inline constexpr std::size_t kMaxJogJoints = 6;

/// How readings become velocities; validate() once, then the shaper trusts it.
struct JogShaping {
  double deadband = 0.1;   ///< [normalised deflection] in [0, 1)
  double expo = 0.3;       ///< 0 linear .. 1 cubic
  double timeout_s = 0.2;  ///< [s] dead-man: a reading older than this commands nothing; > 0
  JogTarget target = JogTarget::kWorld;
  double max_rad_s = 30.0 * kRadPerDeg;                 ///< [rad/s] world, at full deflection
  std::size_t joint_count = 0;                          ///< joints driven (kJoints)
  std::array<double, kMaxJogJoints> joint_max_rad_s{};  ///< [rad/s] each, at full deflection
  std::array<SignedChannel, kMaxJogJoints> joints{{{JogChannel::kRz, true},
                                                   {JogChannel::kRx, true},
                                                   {JogChannel::kRy, true},
                                                   {JogChannel::kTx, false},
                                                   {JogChannel::kTy, false},
                                                   {JogChannel::kTz, false}}};
};
/// Checks ranges; the error's field is the JogShaping member ("deadband", "joint_max_rad_s[1]").
[[nodiscard]] Expected<JogShaping> validate(const JogShaping& shaping);

/// Why the command is zero, or kMoving.
enum class JogStop : std::uint8_t {
  kMoving = 0,    ///< a fresh reading outside the deadband: the velocities are live
  kIdle = 1,      ///< the device asks for no motion (inside the deadband, or at rest)
  kNoReport = 2,  ///< nothing decoded yet since the device was opened
  kTimeout = 3,   ///< dead-man: no fresh report within timeout_s while deflected
  kGone = 4,      ///< the device vanished (reason in gone_reason()); zero for good
};
[[nodiscard]] constexpr const char* to_string(JogStop s) noexcept {
  switch (s) {
    case JogStop::kMoving: return "moving";
    case JogStop::kIdle: return "idle";
    case JogStop::kNoReport: return "no report yet";
    case JogStop::kTimeout: return "no fresh report (dead-man timeout)";
    case JogStop::kGone: return "device gone";
  }
  return "?";
}

/// What to command now.
struct JogCommand {
  /// [rad/s] kWorld: world angular velocity x, y, z in [0..2]; kJoints: joint k in [k].
  std::array<double, kMaxJogJoints> velocity_rad_s{};
  JogTarget target = JogTarget::kWorld;
  std::uint32_t buttons = 0;  ///< actions held (last known; 0 when gone)
  std::uint32_t pressed = 0;  ///< actions pressed since the previous poll (JogInput only)
  JogStop stop = JogStop::kNoReport;
  [[nodiscard]] bool moving() const noexcept { return stop == JogStop::kMoving; }
};

/// The dead-man state over the readings of one device.
class JogShaper {
 public:
  /// Precondition: validate(shaping) succeeded.
  explicit JogShaper(const JogShaping& shaping) noexcept : shaping_(shaping) {}

  /// A reading received at t_s.
  void update(const JogReading& reading, double t_s) noexcept;
  /// The device vanished: zero from now on, with the reason (truncated to kReasonBytes).
  void gone(std::string_view reason) noexcept;
  /// The command at now_s.
  [[nodiscard]] JogCommand command(double now_s) const noexcept;

  [[nodiscard]] bool is_gone() const noexcept { return gone_; }
  [[nodiscard]] std::string_view gone_reason() const noexcept { return {reason_.data(), reason_size_}; }
  [[nodiscard]] const JogShaping& shaping() const noexcept { return shaping_; }

  static constexpr std::size_t kReasonBytes = 200;

 private:
  JogShaping shaping_;
  std::array<double, kMaxJogJoints> velocity_rad_s_{};  // of the last reading
  std::uint32_t buttons_ = 0;
  bool have_reading_ = false;
  bool deflected_ = false;
  double last_t_s_ = 0.0;
  bool gone_ = false;
  std::array<char, kReasonBytes> reason_{};
  std::size_t reason_size_ = 0;
};

}  // namespace qservo::jog
