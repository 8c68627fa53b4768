#include "qservo/sim/simplebgc_controller.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace qservo::sim {

namespace sb = simplebgc;

Expected<std::unique_ptr<SimpleBgcController>> SimpleBgcController::create(const DeviceModel& model,
                                                                           const SimParams& params,
                                                                           const sb::Mapping& mapping,
                                                                           const FaultPlan& faults, DeviceTime start) {
  auto m = sb::validate(mapping, model);
  if (!m) return m.error().within("simplebgc");
  auto plan = validate(faults);
  if (!plan) return plan.error();
  return std::unique_ptr<SimpleBgcController>(new SimpleBgcController(model, params, *m, *plan, start));
}

SimpleBgcController::SimpleBgcController(const DeviceModel& model, const SimParams& params, const sb::Mapping& mapping,
                                         const FaultPlan& faults, DeviceTime start)
    : n_(model.axes.size()), mapping_(mapping), drive_(model, params, start), faults_(faults) {
  // SimpleBGC has no heartbeat: the generic map's watchdog would trip on a healthy link.
  drive_.set_watchdog_ms(start, 0);
  for (auto& a : last_control_.axis) a.mode = static_cast<std::uint8_t>(sb::Mode::kNoControl);
}

void SimpleBgcController::send(std::uint8_t cmd, std::span<const std::uint8_t> payload, ByteReplies& out) {
  std::array<std::uint8_t, sb::kMaxFrame> frame{};
  const std::size_t n = sb::encode_frame(cmd, payload, frame);
  out.emit({frame.data(), n});
}

void SimpleBgcController::confirm(std::uint8_t cmd, ByteReplies& out) {
  const std::array<std::uint8_t, 1> p{cmd};
  ++counters_.confirms;
  send(sb::kCmdConfirm, p, out);
}

void SimpleBgcController::error(std::uint8_t cmd, sb::ErrorCode code, ByteReplies& out) {
  std::array<std::uint8_t, sb::kErrorPayload> p{};
  sb::encode(sb::ErrorReply{cmd, static_cast<std::uint8_t>(code), {}}, p);
  ++counters_.errors;
  send(sb::kCmdError, p, out);
}

void SimpleBgcController::motors(DeviceTime t, bool on) {
  if (on) {
    // From the measured pose, so switching on never jumps to a stale target; a latched fault
    // is cleared first (the reset edge), then the enable edge powers the drive.
    const DeviceFeedback& fb = drive_.feedback();
    command_.position_rad = fb.position_rad;
    command_.velocity_rad_s = {};
    command_.control = bits(ControlBit::kFaultReset);
    drive_.command(t, command_, true);
    command_.control = bits(ControlBit::kEnable);
  } else {
    command_.control = 0;
  }
  drive_.command(t, command_, on);
  motors_on_ = on;
}

void SimpleBgcController::handle(DeviceTime t, const sb::Frame& f, ByteReplies& out) {
  const auto payload = f.data();
  switch (f.cmd) {
    case sb::kCmdBoardInfo: {
      // CFG (2 bytes) is optional on a wired port.
      if (f.size != 0 && f.size != sb::kBoardInfoRequestPayload) return error(f.cmd, sb::ErrorCode::kCmdSize, out);
      sb::BoardInfo b;
      b.board_version = kBoardVersion;
      b.firmware_version = kFirmwareVersion;
      b.state_flags = sb::kStateInitStep1Done | sb::kStateInitStep2Done | sb::kStateStartupAutoRoutineDone;
      std::array<std::uint8_t, sb::kBoardInfoPayload> p{};
      sb::encode(b, p);
      return send(sb::kCmdBoardInfo, p, out);
    }
    case sb::kCmdMotorsOn:
      if (f.size != 0) return error(f.cmd, sb::ErrorCode::kCmdSize, out);
      motors(t, true);
      return confirm(f.cmd, out);
    case sb::kCmdMotorsOff:
      // Firmware before 2.68b7 takes no mode byte; later ones one (0 normal, 1 brake, 2 safe stop).
      if (f.size > 1 || (f.size == 1 && payload[0] > static_cast<std::uint8_t>(sb::MotorsOff::kSafeStop)))
        return error(f.cmd, f.size > 1 ? sb::ErrorCode::kCmdSize : sb::ErrorCode::kWrongParams, out);
      motors(t, false);
      return confirm(f.cmd, out);
    case sb::kCmdControl: {
      auto c = sb::decode_control(payload);
      if (!c) return error(f.cmd, sb::ErrorCode::kCmdSize, out);
      for (const sb::AxisControl& a : c->axis)
        if ((a.mode & sb::kModeMask) != static_cast<std::uint8_t>(sb::Mode::kSpeedAngle))
          return error(f.cmd, sb::ErrorCode::kWrongParams, out);  // only the mode qservo speaks is simulated
      if (drive_.fault() != FaultCode::kNone) return error(f.cmd, kFaultError, out);
      last_control_ = *c;
      if (motors_on_) {
        sb::control_to_joints(mapping_, *c, std::span<double>(command_.position_rad.data(), n_),
                              std::span<double>(command_.velocity_rad_s.data(), n_));
        drive_.command(t, command_, true);
      }
      ++counters_.controls;
      return confirm(f.cmd, out);
    }
    case sb::kCmdGetAngles: {
      if (f.size != 0) return error(f.cmd, sb::ErrorCode::kCmdSize, out);
      const DeviceFeedback& fb = drive_.feedback();
      sb::Angles a;
      sb::joints_to_angles(mapping_, std::span<const double>(fb.position_rad.data(), n_),
                           std::span<const double>(fb.velocity_rad_s.data(), n_), a);
      for (std::size_t i = 0; i < sb::kAxes; ++i) {
        a.axis[i].target_angle = last_control_.axis[i].angle;
        // Reported in the standard speed unit whatever the command's flag was.
        const double units = std::round(sb::speed_dps(last_control_.axis[i]) / sb::kDpsPerSpeedUnit);
        a.axis[i].target_speed = static_cast<std::int16_t>(std::clamp(units, -32768.0, 32767.0));
      }
      std::array<std::uint8_t, sb::kAnglesPayload> p{};
      sb::encode(a, p);
      ++counters_.angles;
      return send(sb::kCmdGetAngles, p, out);
    }
    case sb::kCmdControlConfig: ++refused_; return error(f.cmd, sb::ErrorCode::kNotSupported, out);
    default: ++refused_; return error(f.cmd, sb::ErrorCode::kUnknownCommand, out);
  }
}

void SimpleBgcController::receive(DeviceTime t, std::span<const std::uint8_t> in, ByteReplies& out) {
  faults_.advance(drive_, t);
  parser_.feed(in, [&](const sb::Frame& f) { handle(t, f, out); });
}

void SimpleBgcController::advance(DeviceTime t, ByteReplies&) {
  // Nothing unsolicited: qservo polls GET_ANGLES rather than subscribing to a data stream.
  faults_.advance(drive_, t);
}

void SimpleBgcController::report() {
  if (motors_on_ != logged_motors_) spdlog::info("simplebgc: motors {}", motors_on_ ? "on" : "off");
  logged_motors_ = motors_on_;
  const FaultCode f = drive_.fault();
  if (f != logged_fault_) {
    if (f != FaultCode::kNone)
      spdlog::warn("simplebgc: drive fault {} ({}): CMD_CONTROL answered with CMD_ERROR {} ({}) until MOTORS_ON",
                   static_cast<int>(f), to_string(f), static_cast<int>(kFaultError), sb::to_string(kFaultError));
    else
      spdlog::info("simplebgc: fault cleared");
  }
  logged_fault_ = f;
  const std::uint64_t bad = bad_frames();
  if (bad != logged_bad_) spdlog::debug("simplebgc: {} frames ignored (header checksum or CRC)", bad - logged_bad_);
  logged_bad_ = bad;
  if (refused_ != logged_refused_)
    spdlog::debug("simplebgc: {} commands refused (unknown or not simulated)", refused_ - logged_refused_);
  logged_refused_ = refused_;
}

}  // namespace qservo::sim
