#include "qservo/sim/mavlink_gimbal.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <limits>

#include "qservo/base/units.hpp"

namespace qservo::sim {
namespace {

using namespace mavlink;

// An axis this close to its travel limit reports AT_*_LIMIT [rad] (0.1°).
constexpr double kAtLimit_rad = 0.1 * kRadPerDeg;
// The longest status interval SET_MESSAGE_INTERVAL may set [µs] (an hour); longer is denied.
constexpr double kLongestInterval_us = 3600e6;
// Firmware 1.0.0 (dev 0), in the message's encoding (dev << 24 | patch << 16 | minor << 8 | major).
constexpr std::uint32_t kFirmware = (0u << 24) | (0u << 16) | (0u << 8) | 1u;

SimParams without_watchdog(SimParams p) {
  p.watchdog_ms = 0;  // a gimbal without a manager holds; link health is the host's concern
  return p;
}

DeviceTime to_time(double s) { return std::chrono::duration_cast<DeviceTime>(std::chrono::duration<double>(s)); }

}  // namespace

MavlinkGimbal::MavlinkGimbal(const DeviceModel& model, const KinematicChain& chain, const SimParams& params,
                             const GimbalSettings& settings, const FaultPlan& faults, DeviceTime start)
    : model_(model),
      chain_(chain),
      settings_(settings),
      drive_(model, without_watchdog(params), start),
      faults_(faults),
      interval_(to_time(1.0 / kDefaultStatusHz)) {
  sender_.sysid = settings.target_system;
  sender_.compid = settings.target_component;
  set_text(info_.vendor_name, "qservo");
  set_text(info_.model_name, "qservo-sim gimbal");
  set_text(info_.custom_name, model.name);
  info_.firmware_version = kFirmware;
  info_.hardware_version = 1;
  info_.uid = 0x71736572766FULL;  // "qservo"
  const float nan = std::numeric_limits<float>::quiet_NaN();
  float* lo[3] = {&info_.roll_min, &info_.pitch_min, &info_.yaw_min};
  float* hi[3] = {&info_.roll_max, &info_.pitch_max, &info_.yaw_max};
  for (int k = 0; k < 3; ++k) *lo[k] = *hi[k] = nan;  // an axis the gimbal lacks: unknown
  static constexpr std::uint32_t kAxisCaps[3][2] = {{cap_flags::kHasRollAxis, cap_flags::kHasRollLock},
                                                    {cap_flags::kHasPitchAxis, cap_flags::kHasPitchLock},
                                                    {cap_flags::kHasYawAxis, cap_flags::kHasYawLock}};
  std::uint32_t caps = 0;
  for (const AxisSpec& a : model.axes) {
    const JointAxis j = *joint_axis(a);  // create() checked every axis
    const auto k = static_cast<std::size_t>(j.axis);
    caps |= kAxisCaps[k][0] | kAxisCaps[k][1];
    if (a.continuous) {
      if (j.axis == GimbalAxis::kYaw) caps |= cap_flags::kSupportsInfiniteYaw;
      continue;  // NaN: no limit
    }
    const Travel t = mavlink_travel(a, j);
    *lo[k] = static_cast<float>(t.lo_rad);
    *hi[k] = static_cast<float>(t.hi_rad);
  }
  info_.cap_flags = static_cast<std::uint16_t>(caps);
  info_.cap_flags2 = caps;
  flags_ = set_attitude_flags(settings.yaw_frame);
}

Expected<std::unique_ptr<MavlinkGimbal>> MavlinkGimbal::create(const DeviceModel& model, const SimParams& params,
                                                               const GimbalSettings& settings, const FaultPlan& faults,
                                                               DeviceTime start) {
  auto chain = KinematicChain::build(model);
  if (!chain) return chain.error();
  for (std::size_t i = 0; i < model.axes.size(); ++i)
    if (auto a = joint_axis(model.axes[i]); !a) return a.error().within("axes[" + std::to_string(i) + "]");
  auto s = validate(settings);
  if (!s) return s.error().within("mavlink");
  auto p = validate(params, model);
  if (!p) return p.error().within("sim");
  auto f = validate(faults);
  if (!f) return f.error();
  return std::unique_ptr<MavlinkGimbal>(new MavlinkGimbal(model, *chain, *p, *s, *f, start));
}

template <typename M>
void MavlinkGimbal::emit(const M& m, ByteReplies& out) {
  std::array<std::uint8_t, kMaxFrame> frame{};
  const std::size_t n = encode_message(sender_, m, frame);
  if (n > 0) out.emit(std::span<const std::uint8_t>(frame.data(), n));
}

void MavlinkGimbal::ack(std::uint16_t command, MavResult r, ByteReplies& out) {
  CommandAck a;
  a.command = command;
  a.result = static_cast<std::uint8_t>(r);
  a.target_system = manager_sys_;
  a.target_component = manager_comp_;
  emit(a, out);
}

std::uint32_t MavlinkGimbal::failure_flags() const noexcept {
  std::uint32_t f = manager_heard_ ? 0 : error_flags::kNoManager;
  switch (drive_.fault()) {
    case FaultCode::kNone: break;
    case FaultCode::kLimit: f |= error_flags::kSoftwareError; break;
    default: f |= error_flags::kMotorError; break;
  }
  const DeviceFeedback& fb = drive_.feedback();
  static constexpr std::uint32_t kAt[3] = {error_flags::kAtRollLimit, error_flags::kAtPitchLimit,
                                           error_flags::kAtYawLimit};
  for (std::size_t i = 0; i < model_.axes.size(); ++i) {
    const AxisSpec& a = model_.axes[i];
    if (a.continuous) continue;
    const double p = fb.position_rad[i];
    if (p <= a.min_rad + kAtLimit_rad || p >= a.max_rad - kAtLimit_rad)
      f |= kAt[static_cast<std::size_t>(joint_axis(a)->axis)];
  }
  return f;
}

GimbalDeviceAttitudeStatus MavlinkGimbal::status(DeviceTime t) const noexcept {
  const DeviceFeedback& fb = drive_.feedback();
  const auto n = static_cast<Eigen::Index>(model_.axes.size());
  JointVector pos(n), vel(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    pos[i] = fb.position_rad[static_cast<std::size_t>(i)];
    vel[i] = fb.velocity_rad_s[static_cast<std::size_t>(i)];
  }
  const Quat q = flu_to_frd(chain_.forward(pos));
  const Vec3 w = flu_to_frd(chain_.angular_velocity(pos, vel));
  GimbalDeviceAttitudeStatus s;
  s.target_system = manager_sys_;
  s.target_component = manager_comp_;
  s.time_boot_ms = static_cast<std::uint32_t>(std::chrono::duration_cast<std::chrono::milliseconds>(t).count());
  s.flags = flags_;
  s.q = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
  s.angular_velocity_x = static_cast<float>(w.x());
  s.angular_velocity_y = static_cast<float>(w.y());
  s.angular_velocity_z = static_cast<float>(w.z());
  s.failure_flags = failure_flags();
  s.delta_yaw = std::numeric_limits<float>::quiet_NaN();  // no compass: the earth frame is unknown
  s.delta_yaw_velocity = std::numeric_limits<float>::quiet_NaN();
  return s;
}

void MavlinkGimbal::take(DeviceTime t, const Frame& f, ByteReplies& out) {
  const auto msg = static_cast<MsgId>(f.msgid);
  if (msg == MsgId::kHeartbeat) {
    if (!manager_heard_ || manager_sys_ != f.sysid || manager_comp_ != f.compid) {
      manager_sys_ = f.sysid;
      manager_comp_ = f.compid;
    }
    manager_heard_ = true;
    return;
  }
  auto for_us = [&](std::uint8_t sys, std::uint8_t comp) {
    return (sys == settings_.target_system || sys == 0) && (comp == settings_.target_component || comp == 0);
  };
  if (msg == MsgId::kCommandLong) {
    const CommandLong c = unpack_command_long(f);
    if (!for_us(c.target_system, c.target_component)) return;
    manager_sys_ = f.sysid;
    manager_comp_ = f.compid;
    const auto wanted = static_cast<std::uint32_t>(std::lround(c.param[0]));
    if (c.command == static_cast<std::uint16_t>(MavCmd::kRequestMessage)) {
      if (wanted == id(MsgId::kGimbalDeviceInformation)) {
        ack(c.command, MavResult::kAccepted, out);
        info_.time_boot_ms =
            static_cast<std::uint32_t>(std::chrono::duration_cast<std::chrono::milliseconds>(t).count());
        emit(info_, out);
      } else if (wanted == id(MsgId::kGimbalDeviceAttitudeStatus)) {
        ack(c.command, MavResult::kAccepted, out);
        emit(status(t), out);
      } else {
        ack(c.command, MavResult::kUnsupported, out);
      }
      return;
    }
    if (c.command == static_cast<std::uint16_t>(MavCmd::kSetMessageInterval) &&
        wanted == id(MsgId::kGimbalDeviceAttitudeStatus)) {
      const double us = static_cast<double>(c.param[1]);
      // Longer than an hour is no stream a manager means, and a float of µs can overflow the clock.
      if (!std::isfinite(us) || us < -1.0 || us > kLongestInterval_us) {
        ack(c.command, MavResult::kDenied, out);
        return;
      }
      if (us < 0.0) {
        interval_ = DeviceTime{0};
        next_status_.reset();
      } else {
        // 0: the default rate. Faster than 1 kHz would outrun the server's millisecond tick.
        interval_ = us == 0.0 ? to_time(1.0 / kDefaultStatusHz) : to_time(std::max(us, 1000.0) * 1e-6);
        next_status_ = t;
      }
      ack(c.command, MavResult::kAccepted, out);
      return;
    }
    ack(c.command, MavResult::kUnsupported, out);
    return;
  }
  if (msg == MsgId::kGimbalDeviceSetAttitude) {
    const GimbalDeviceSetAttitude m = unpack_set_attitude(f);
    if (!for_us(m.target_system, m.target_component)) return;
    const Quat q_frd(static_cast<double>(m.q[0]), static_cast<double>(m.q[1]), static_cast<double>(m.q[2]),
                     static_cast<double>(m.q[3]));
    if (!std::isfinite(q_frd.w()) || !std::isfinite(q_frd.x()) || !std::isfinite(q_frd.y()) ||
        !std::isfinite(q_frd.z()) || q_frd.norm() < 0.5)
      return;  // NaN attitude: rate-only control, which qservo never sends; ignored
    const DeviceFeedback& fb = drive_.feedback();
    const auto n = static_cast<Eigen::Index>(model_.axes.size());
    JointVector ref(n);
    for (Eigen::Index i = 0; i < n; ++i) ref[i] = fb.position_rad[static_cast<std::size_t>(i)];
    const IkSolution s = chain_.solve(frd_to_flu(q_frd.normalized()), ref);
    Vec3 w = Vec3::Zero();
    if (std::isfinite(m.angular_velocity_x) && std::isfinite(m.angular_velocity_y) &&
        std::isfinite(m.angular_velocity_z))
      w = frd_to_flu(Vec3(static_cast<double>(m.angular_velocity_x), static_cast<double>(m.angular_velocity_y),
                          static_cast<double>(m.angular_velocity_z)));
    const JointVector rates = chain_.joint_velocity(s.joints_rad, w);
    DeviceCommand c;
    c.control = bits(ControlBit::kEnable);
    c.heartbeat = ++heartbeat_counter_;
    for (Eigen::Index i = 0; i < n; ++i) {
      c.position_rad[static_cast<std::size_t>(i)] = s.joints_rad[i];
      c.velocity_rad_s[static_cast<std::size_t>(i)] = rates[i];
    }
    faults_.advance(drive_, t);
    drive_.command(t, c);
    last_set_ = m;
    ++setpoints_;
  }
}

void MavlinkGimbal::receive(DeviceTime t, std::span<const std::uint8_t> in, ByteReplies& out) {
  faults_.advance(drive_, t);
  parser_.feed(in, [&](const Frame& f) { take(t, f, out); });
}

void MavlinkGimbal::advance(DeviceTime t, ByteReplies& out) {
  faults_.advance(drive_, t);
  if (!next_heartbeat_ || t >= *next_heartbeat_) {
    Heartbeat hb;
    hb.type = static_cast<std::uint8_t>(MavType::kGimbal);
    hb.autopilot = kAutopilotInvalid;
    hb.system_status = static_cast<std::uint8_t>(setpoints_ > 0 ? MavState::kActive : MavState::kStandby);
    emit(hb, out);
    next_heartbeat_ = t + std::chrono::seconds(1);
  }
  if (interval_ > DeviceTime{0}) {
    if (!next_status_) next_status_ = t;
    if (t >= *next_status_) {
      emit(status(t), out);
      // The next slot on the interval's grid; after a gap (a stalled server) the grid restarts
      // rather than sending a burst.
      *next_status_ += interval_;
      if (*next_status_ <= t) *next_status_ = t + interval_;
    }
  }
}

void MavlinkGimbal::report() {
  const std::uint32_t f = failure_flags() & error_flags::kFaults;
  if (f != reported_failures_) {
    if (f) spdlog::warn("gimbal failure flags 0x{:X} ({})", f, first_fault(f));
    reported_failures_ = f;
  }
  if (manager_heard_ && !reported_manager_) {
    spdlog::info("manager heard: system {} component {}", manager_sys_, manager_comp_);
    reported_manager_ = true;
  }
  if (setpoints_ > 0 && reported_setpoints_ == 0) spdlog::info("following GIMBAL_DEVICE_SET_ATTITUDE");
  reported_setpoints_ = setpoints_;
  const auto& c = parser_.counts();
  const std::uint32_t bad = c.bad_checksum + c.signed_frames + c.bad_flags;
  if (bad != reported_bad_) {
    spdlog::warn("{} frames refused so far (bad checksum {}, signed {}, bad flags {})", bad, c.bad_checksum,
                 c.signed_frames, c.bad_flags);
    reported_bad_ = bad;
  }
}

}  // namespace qservo::sim
