#include "qservo/drivers/mavlink_gimbal_device.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "byte_link.hpp"
#include "qservo/base/units.hpp"
#include "qservo/drivers/link_timing.hpp"

namespace qservo::drivers {
namespace {

using Clock = std::chrono::steady_clock;
using namespace mavlink;

// The gimbal's float limits against the device file's doubles: a limit written as ±45° in both
// places differs by float rounding (~1e-8 rad), never by this much.
constexpr double kLimitSlack_rad = 1e-5;
// Below this angular speed the gimbal counts as at rest (status bit4) [rad/s] (0.06°/s).
constexpr double kMovingRate_rad_s = 1e-3;
// Reads of what has already arrived after a cycle's status (a UDP backlog after a stall).
constexpr int kDrainReads = 64;

std::string deg(double rad) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", rad * kDegPerRad);
  return b;
}

Vec3 finite_or_zero(float x, float y, float z) {
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) return Vec3::Zero();
  return Vec3(static_cast<double>(x), static_cast<double>(y), static_cast<double>(z));
}

}  // namespace

MavlinkGimbalDevice::MavlinkGimbalDevice(const DeviceModel& model, const KinematicChain& chain,
                                         const GimbalSettings& settings, std::unique_ptr<detail::ByteLink> link)
    : n_(model.axes.size()),
      model_(model),
      chain_(chain),
      settings_(settings),
      link_(std::move(link)),
      joints_rad_(JointVector::Zero(static_cast<Eigen::Index>(model.axes.size()))),
      rates_rad_s_(JointVector::Zero(static_cast<Eigen::Index>(model.axes.size()))) {
  sender_.sysid = settings.system;
  sender_.compid = settings.component;
  budget_ = std::chrono::nanoseconds(std::llround(kPeriodBudget * 1e9 / model.rate_hz));
}

MavlinkGimbalDevice::~MavlinkGimbalDevice() = default;

const std::string& MavlinkGimbalDevice::endpoint() const noexcept { return link_->name(); }

Expected<std::unique_ptr<MavlinkGimbalDevice>> MavlinkGimbalDevice::create(const DeviceModel& model,
                                                                           const GimbalSettings& settings,
                                                                           std::unique_ptr<detail::ByteLink> link) {
  if (model.axes.empty() || model.axes.size() > static_cast<std::size_t>(kMaxJoints))
    return fail_at("axes", "a MAVLink gimbal has 1 to 3 axes (roll, pitch, yaw)");
  if (!(model.rate_hz > 0.0) || !std::isfinite(model.rate_hz)) return fail_at("rate_hz", "must be positive");
  auto s = validate(settings);
  if (!s) return s.error().within("mavlink");
  auto chain = KinematicChain::build(model);
  if (!chain) return chain.error();
  for (std::size_t i = 0; i < model.axes.size(); ++i)
    if (auto a = joint_axis(model.axes[i]); !a) return a.error().within("axes[" + std::to_string(i) + "]");
  return std::unique_ptr<MavlinkGimbalDevice>(new MavlinkGimbalDevice(model, *chain, *s, std::move(link)));
}

template <typename M>
bool MavlinkGimbalDevice::send(const M& m) noexcept {
  const std::size_t n = encode_message(sender_, m, tx_);
  return n > 0 && link_->send(std::span<const std::uint8_t>(tx_.data(), n));
}

void MavlinkGimbalDevice::send_heartbeat(DeviceTime t) noexcept {
  Heartbeat hb;
  hb.type = static_cast<std::uint8_t>(MavType::kOnboardController);
  hb.autopilot = kAutopilotInvalid;
  hb.system_status = static_cast<std::uint8_t>(enabled_ ? MavState::kActive : MavState::kStandby);
  (void)send(hb);
  last_heartbeat_t_ = t;
  heartbeat_sent_ = true;
}

bool MavlinkGimbalDevice::send_command(MavCmd cmd, float p1, float p2) noexcept {
  CommandLong c;
  c.target_system = settings_.target_system;
  c.target_component = settings_.target_component;
  c.command = static_cast<std::uint16_t>(cmd);
  c.param[0] = p1;
  c.param[1] = p2;
  return send(c);
}

void MavlinkGimbalDevice::take(const Frame& f) noexcept {
  if (f.sysid != settings_.target_system || f.compid != settings_.target_component) {
    heard_sys_ = f.sysid;
    heard_comp_ = f.compid;
    return;
  }
  switch (static_cast<MsgId>(f.msgid)) {
    case MsgId::kGimbalDeviceInformation: info_ = unpack_information(f); break;
    case MsgId::kGimbalDeviceAttitudeStatus: {
      // A status addressed to another manager is still this gimbal's attitude; 0 is broadcast.
      status_ = unpack_attitude_status(f);
      status_arrived_ = link_->arrived();
      // Header (10 bytes), payload, checksum (2): the frame's time on a serial line.
      status_wire_s_ = static_cast<double>(12u + f.len) * link_->byte_time_s();
      failures_seen_ |= status_.failure_flags & error_flags::kFaults;  // none lost when several come at once
      ++statuses_;
      break;
    }
    case MsgId::kCommandAck: {
      const CommandAck a = unpack_command_ack(f);
      if (a.command == static_cast<std::uint16_t>(MavCmd::kSetMessageInterval)) interval_ack_ = a;
      break;
    }
    default: break;
  }
}

template <typename Done>
bool MavlinkGimbalDevice::pump(Clock::time_point deadline, Done&& done) noexcept {
  while (!done()) {
    const std::ptrdiff_t n = link_->receive(rx_, deadline);
    if (n < 0) return false;
    if (n == 0) break;
    parser_.feed(std::span<const std::uint8_t>(rx_.data(), static_cast<std::size_t>(n)),
                 [this](const Frame& f) { take(f); });
  }
  return true;
}

Expected<bool> MavlinkGimbalDevice::check_limits(const GimbalDeviceInformation& info) const {
  const std::uint32_t caps = info.caps();
  const double lo[3] = {static_cast<double>(info.roll_min), static_cast<double>(info.pitch_min),
                        static_cast<double>(info.yaw_min)};
  const double hi[3] = {static_cast<double>(info.roll_max), static_cast<double>(info.pitch_max),
                        static_cast<double>(info.yaw_max)};
  static constexpr std::uint32_t kHasAxis[3] = {cap_flags::kHasRollAxis, cap_flags::kHasPitchAxis,
                                                cap_flags::kHasYawAxis};
  for (std::size_t i = 0; i < n_; ++i) {
    const AxisSpec& a = model_.axes[i];
    const std::string field = "axes[" + std::to_string(i) + "]";
    const JointAxis j = *joint_axis(a);
    const auto k = static_cast<std::size_t>(j.axis);
    const std::string who = field + " (" + a.name + ", the gimbal's " + to_string(j.axis) + ")";
    if (caps != 0 && !(caps & kHasAxis[k]))
      return fail_at(field + ".axis", who + ": the gimbal does not report a " + to_string(j.axis) + " axis",
                     ErrorKind::kMismatch);
    if (a.continuous) {
      if (j.axis != GimbalAxis::kYaw)
        return fail_at(field + ".continuous", who + ": MAVLink gimbals turn without end about yaw only",
                       ErrorKind::kMismatch);
      if (!(caps & cap_flags::kSupportsInfiniteYaw))
        return fail_at(field + ".continuous",
                       who + " is continuous, but the gimbal does not report SUPPORTS_INFINITE_YAW",
                       ErrorKind::kMismatch);
      continue;
    }
    const Travel t = mavlink_travel(a, j);
    // Compared in qservo's convention: the gimbal's range mapped back through the sign.
    auto joint_deg = [&](double mav) { return deg(mav / j.sign + a.zero_offset_rad); };
    if (std::isfinite(lo[k]) && t.lo_rad < lo[k] - kLimitSlack_rad) {
      const bool is_min = j.sign > 0;
      return fail_at(field + (is_min ? ".min_deg" : ".max_deg"),
                     who + ": travel to " + deg(is_min ? a.min_rad : a.max_rad) + "° exceeds the gimbal's limit (" +
                         to_string(j.axis) + "_" + "min " + deg(lo[k]) + "° in MAVLink's convention, " +
                         joint_deg(lo[k]) + "° as this joint)",
                     ErrorKind::kMismatch);
    }
    if (std::isfinite(hi[k]) && t.hi_rad > hi[k] + kLimitSlack_rad) {
      const bool is_max = j.sign > 0;
      return fail_at(field + (is_max ? ".max_deg" : ".min_deg"),
                     who + ": travel to " + deg(is_max ? a.max_rad : a.min_rad) + "° exceeds the gimbal's limit (" +
                         to_string(j.axis) + "_" + "max " + deg(hi[k]) + "° in MAVLink's convention, " +
                         joint_deg(hi[k]) + "° as this joint)",
                     ErrorKind::kMismatch);
    }
  }
  if (settings_.yaw_frame == YawFrame::kEarth && !(caps & cap_flags::kSupportsYawInEarthFrame))
    return fail_at("mavlink.yaw_frame", "yaw_frame earth, but the gimbal does not report SUPPORTS_YAW_IN_EARTH_FRAME",
                   ErrorKind::kMismatch);
  return true;
}

void MavlinkGimbalDevice::joints_from_status() noexcept {
  const Quat q_frd(static_cast<double>(status_.q[0]), static_cast<double>(status_.q[1]),
                   static_cast<double>(status_.q[2]), static_cast<double>(status_.q[3]));
  if (!std::isfinite(q_frd.w()) || !std::isfinite(q_frd.x()) || !std::isfinite(q_frd.y()) ||
      !std::isfinite(q_frd.z()) || q_frd.norm() < 0.5)
    return;  // not an attitude: the last joints stand
  const Quat q = frd_to_flu(q_frd.normalized());
  const IkSolution s = chain_.solve(q, joints_rad_);
  joints_rad_ = s.joints_rad;
  const Vec3 w =
      frd_to_flu(finite_or_zero(status_.angular_velocity_x, status_.angular_velocity_y, status_.angular_velocity_z));
  rates_rad_s_ = chain_.joint_velocity(joints_rad_, w);
}

double MavlinkGimbalDevice::status_age_s() const noexcept {
  if (status_arrived_ == Clock::time_point{}) return 0.0;
  // The gimbal measured the attitude before it sent the frame: on a serial line the frame's own
  // time on the wire is part of the age (0 on UDP).
  const double age = std::chrono::duration<double>(Clock::now() - status_arrived_).count() + status_wire_s_;
  return std::clamp(age, 0.0, kMaxExtrapolation_s);
}

Expected<DeviceInfo> MavlinkGimbalDevice::configure(DeviceTime t, const DeviceSettings&) {
  lifecycle_ = Lifecycle::kUnconfigured;
  enabled_ = false;
  faulted_ = false;
  limit_refused_ = false;
  info_.reset();
  interval_ack_.reset();
  statuses_ = 0;
  statuses_used_ = 0;
  failures_seen_ = 0;
  ahead_s_ = 0.0;
  status_arrived_ = Clock::time_point{};
  parser_.reset();
  link_->discard_input();
  const auto start = Clock::now();
  auto now_t = [&] { return t + std::chrono::duration_cast<DeviceTime>(Clock::now() - start); };
  const std::string who = "system " + std::to_string(settings_.target_system) + " component " +
                          std::to_string(settings_.target_component) + " at " + link_->name();

  // The gimbal sees its manager first (a UDP gimbal learns our address from it), then the
  // request, again every second until the information comes.
  const auto until = start + kInformationTimeout;
  while (!info_ && Clock::now() < until) {
    send_heartbeat(now_t());
    if (!send_command(MavCmd::kRequestMessage, static_cast<float>(id(MsgId::kGimbalDeviceInformation)), 0.f)) {
      stats_.connect_failed();
      return fail("cannot send to " + link_->name(), ErrorKind::kUnreachable);
    }
    const auto next = std::min(until, Clock::now() + kHeartbeatPeriod);
    if (!pump(next, [&] { return info_.has_value(); })) {
      stats_.connect_failed();
      return fail(link_->name() + ": the link broke", ErrorKind::kUnreachable);
    }
  }
  if (!info_) {
    stats_.connect_failed();
    std::string heard;
    if (heard_sys_ != 0)
      heard = "; heard system " + std::to_string(heard_sys_) + " component " + std::to_string(heard_comp_) +
              " instead: check mavlink.target_system and target_component";
    return fail("no GIMBAL_DEVICE_INFORMATION from " + who + " within " +
                    std::to_string(kInformationTimeout.count() / 1000) + " s (requested every second)" + heard,
                ErrorKind::kUnreachable);
  }
  if (auto ok = check_limits(*info_); !ok) return ok.error();

  // The attitude stream at the control rate (interval in µs), asked until acknowledged and a
  // status has come (a gimbal that streams without acknowledging is taken at its own rate once
  // the wait is over).
  const float interval_us = static_cast<float>(1e6 / model_.rate_hz);
  const auto status_until = Clock::now() + kInformationTimeout;
  auto next_request = Clock::now();
  statuses_ = 0;
  while (!(interval_ack_ && statuses_ > 0) && Clock::now() < status_until) {
    if (!interval_ack_ && Clock::now() >= next_request) {
      (void)send_command(MavCmd::kSetMessageInterval, static_cast<float>(id(MsgId::kGimbalDeviceAttitudeStatus)),
                         interval_us);
      next_request = Clock::now() + kHeartbeatPeriod;
    }
    if (!pump(std::min(status_until, next_request), [&] { return interval_ack_ && statuses_ > 0; })) {
      stats_.connect_failed();
      return fail(link_->name() + ": the link broke", ErrorKind::kUnreachable);
    }
  }
  if (statuses_ == 0) {
    stats_.connect_failed();
    std::string why;
    if (interval_ack_ && interval_ack_->result != static_cast<std::uint8_t>(MavResult::kAccepted))
      why = " (it answered the interval request: " +
            std::string(to_string(static_cast<MavResult>(interval_ack_->result))) + ")";
    return fail(who + " sent its information but no GIMBAL_DEVICE_ATTITUDE_STATUS within " +
                    std::to_string(kInformationTimeout.count() / 1000) + " s" + why,
                ErrorKind::kUnreachable);
  }
  joints_rad_.setZero();  // the first status: the branch nearest the zero pose
  joints_from_status();
  statuses_used_ = statuses_;
  last_status_t_ = now_t();
  stats_.connected();
  lifecycle_ = Lifecycle::kInactive;
  DeviceInfo out;
  out.axis_count = n_;
  out.map_version = 0;
  return out;
}

IoResult MavlinkGimbalDevice::activate(DeviceTime t) {
  if (lifecycle_ == Lifecycle::kUnconfigured) return IoResult::kLost;
  lifecycle_ = Lifecycle::kActive;
  last_status_t_ = t;
  return IoResult::kOk;
}

IoResult MavlinkGimbalDevice::deactivate(DeviceTime) {
  enabled_ = false;
  if (lifecycle_ == Lifecycle::kActive) lifecycle_ = Lifecycle::kInactive;
  return IoResult::kOk;
}

void MavlinkGimbalDevice::fill(const DeviceCommand& command, DeviceFeedback& fb) const noexcept {
  fb.axis_count = static_cast<std::uint16_t>(n_);
  fb.heartbeat_echo = command.heartbeat;
  // n_ is 3 (a gimbal3 model, checked at create); the bound tells the optimiser so too.
  const std::size_t n = std::min(n_, fb.position_rad.size());
  for (std::size_t i = 0; i < n; ++i) {
    // The status's attitude carried to now by its own angular velocity (status_age_s()).
    fb.position_rad[i] =
        joints_rad_[static_cast<Eigen::Index>(i)] + rates_rad_s_[static_cast<Eigen::Index>(i)] * ahead_s_;
    fb.velocity_rad_s[i] = rates_rad_s_[static_cast<Eigen::Index>(i)];
  }
  std::uint16_t st = 0;
  if (enabled_ && !faulted_ && !limit_refused_) st |= bits(StatusBit::kEnabled);
  if (faulted_ || limit_refused_) st |= bits(StatusBit::kFault);
  if ((status_.failure_flags & error_flags::kAtLimit) || limit_refused_) st |= bits(StatusBit::kAtLimit);
  if (rates_rad_s_.cwiseAbs().maxCoeff() > kMovingRate_rad_s) st |= bits(StatusBit::kMoving);
  fb.status = st;
  fb.detail = FaultDetail{};
  if (faulted_) {
    fb.fault = FaultCode::kDriveFault;
    fb.detail.code = static_cast<std::uint16_t>(fault_flags_ & 0xFFFF);
    fb.detail.state = first_fault(fault_flags_);
  } else if (limit_refused_) {
    fb.fault = FaultCode::kLimit;
  } else {
    fb.fault = FaultCode::kNone;
  }
}

IoResult MavlinkGimbalDevice::exchange(DeviceTime t, const DeviceCommand& command, DeviceFeedback& feedback) noexcept {
  if (lifecycle_ != Lifecycle::kActive) return IoResult::kLost;
  stats_.cycle();
  const auto started = Clock::now();
  if (!heartbeat_sent_ || t - last_heartbeat_t_ >= kHeartbeatPeriod) send_heartbeat(t);

  // Fault reset (rising edge): the latch clears once the gimbal itself reports no failure.
  const bool reset = (command.control & bits(ControlBit::kFaultReset)) != 0;
  if (reset && !reset_seen_) {
    if (!(status_.failure_flags & error_flags::kFaults)) faulted_ = false;
    limit_refused_ = false;
  }
  reset_seen_ = reset;
  enabled_ = (command.control & bits(ControlBit::kEnable)) != 0;

  if (enabled_ && !faulted_ && !limit_refused_) {
    // Never send what the device cannot represent or the travel forbids.
    JointVector pos(static_cast<Eigen::Index>(n_)), vel(static_cast<Eigen::Index>(n_));
    bool ok = true;
    const std::size_t n = std::min(n_, command.position_rad.size());
    for (std::size_t i = 0; i < n; ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      pos[k] = command.position_rad[i];
      vel[k] = command.velocity_rad_s[i];
      const AxisSpec& a = model_.axes[i];
      if (!std::isfinite(pos[k]) || !std::isfinite(vel[k])) ok = false;
      if (!a.continuous && (pos[k] < a.min_rad - kTravelTolerance || pos[k] > a.max_rad + kTravelTolerance)) ok = false;
    }
    if (!ok) {
      limit_refused_ = true;
    } else {
      const Quat q = flu_to_frd(chain_.forward(pos));
      const Vec3 w = flu_to_frd(chain_.angular_velocity(pos, vel));
      GimbalDeviceSetAttitude m;
      m.target_system = settings_.target_system;
      m.target_component = settings_.target_component;
      m.flags = set_attitude_flags(settings_.yaw_frame);
      m.q = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()),
             static_cast<float>(q.z())};
      m.angular_velocity_x = static_cast<float>(w.x());
      m.angular_velocity_y = static_cast<float>(w.y());
      m.angular_velocity_z = static_cast<float>(w.z());
      if (!send(m)) {
        stats_.record(LinkOutcome::kDisconnect);
        lifecycle_ = Lifecycle::kUnconfigured;
        return IoResult::kLost;
      }
    }
  }

  // A status newer than the one the last feedback came from, within the cycle's budget.
  const std::uint64_t before = statuses_used_;
  if (!pump(started + budget_, [&] { return statuses_ > before; })) {
    stats_.record(LinkOutcome::kDisconnect);
    lifecycle_ = Lifecycle::kUnconfigured;
    return IoResult::kLost;
  }
  if (statuses_ == before) {
    if (t - last_status_t_ > kStatusTimeout) {
      stats_.record(LinkOutcome::kDisconnect);
      lifecycle_ = Lifecycle::kUnconfigured;
      return IoResult::kLost;
    }
    stats_.record(LinkOutcome::kTimeout);
    if (limit_refused_) {
      fill(command, feedback);  // the refusal is reported at once, with the last feedback
      return IoResult::kHold;
    }
    return IoResult::kMissed;
  }
  // UDP gives one datagram a read, so after a stall the first newer status is the oldest of a
  // queue, and one a cycle would keep the feedback that far behind for good: what has arrived
  // already is taken now (without waiting; bounded, so a flood cannot hold the cycle).
  for (int i = 0; i < kDrainReads; ++i) {
    const std::ptrdiff_t n = link_->receive(rx_, Clock::time_point{});
    if (n <= 0) break;  // nothing more (a broken link shows in the next cycle)
    parser_.feed(std::span<const std::uint8_t>(rx_.data(), static_cast<std::size_t>(n)),
                 [this](const Frame& f) { take(f); });
  }
  statuses_used_ = statuses_;
  last_status_t_ = t;
  joints_from_status();
  ahead_s_ = status_age_s();
  if (failures_seen_) {
    if (!faulted_) fault_flags_ = status_.failure_flags | failures_seen_;
    faulted_ = true;
  }
  failures_seen_ = 0;
  stats_.record(LinkOutcome::kOk);
  stats_.round_trip(Clock::now() - started);
  fill(command, feedback);
  return (faulted_ || limit_refused_) ? IoResult::kHold : IoResult::kOk;
}

Expected<MavlinkGimbalReport> MavlinkGimbalDevice::probe(DeviceTime t) {
  MavlinkGimbalReport r;
  if (auto c = configure(t, DeviceSettings{}); !c) {
    // A gimbal whose limits differ still says who it is and where it points: probe reports it
    // with the mismatch. Its attitude: one status, asked for once.
    if (!(c.error().kind == ErrorKind::kMismatch && info_)) return c.error();
    r.mismatch = c.error();
    statuses_ = 0;
    (void)send_command(MavCmd::kRequestMessage, static_cast<float>(id(MsgId::kGimbalDeviceAttitudeStatus)), 0.f);
    if (pump(Clock::now() + kHeartbeatPeriod, [&] { return statuses_ > 0; }) && statuses_ > 0) {
      joints_rad_.setZero();
      joints_from_status();
    }
  }
  r.info = *info_;
  r.sysid = settings_.target_system;
  r.compid = settings_.target_component;
  r.attitude_known = statuses_ > 0;
  r.joints_rad = joints_rad_;
  r.failure_flags = status_.failure_flags;
  r.flags = status_.flags;
  return r;
}

}  // namespace qservo::drivers
