#include "qservo/drivers/simplebgc_device.hpp"

#include <cmath>

#include "byte_link.hpp"
#include "qservo/drivers/link_timing.hpp"

namespace qservo::drivers {
namespace {

using Clock = std::chrono::steady_clock;
namespace sb = simplebgc;

}  // namespace

SimpleBgcDevice::SimpleBgcDevice(const DeviceModel& model, const TransportSpec& transport, const sb::Mapping& mapping,
                                 std::unique_ptr<detail::ByteLink> link)
    : model_(model), transport_(transport), mapping_(mapping), link_(std::move(link)), own_link_(link_ == nullptr) {
  budget_ = std::chrono::nanoseconds(std::llround(kPeriodBudget / model.rate_hz * 1e9));
}

SimpleBgcDevice::~SimpleBgcDevice() = default;

Expected<std::unique_ptr<SimpleBgcDevice>> SimpleBgcDevice::create(const DeviceModel& model,
                                                                   const TransportSpec& transport,
                                                                   const sb::Mapping& mapping) {
  return create(model, transport, mapping, nullptr);
}

Expected<std::unique_ptr<SimpleBgcDevice>> SimpleBgcDevice::create(const DeviceModel& model,
                                                                   const TransportSpec& transport,
                                                                   const sb::Mapping& mapping,
                                                                   std::unique_ptr<detail::ByteLink> link) {
  if (transport.kind != TransportKind::kSimpleBgc)
    return fail_at("transport.kind", "the SimpleBGC driver needs transport kind simplebgc");
  auto t = validate(transport);
  if (!t) return t.error().within("transport");
  auto m = sb::validate(mapping, model);
  if (!m) return m.error().field.rfind("axes", 0) == 0 ? m.error() : m.error().within("simplebgc");
  if (!(model.rate_hz > 0.0) || !std::isfinite(model.rate_hz)) return fail_at("rate_hz", "must be positive");
  if (auto r = sb::check_rate(*t, model.rate_hz); !r) return r.error();
  return std::unique_ptr<SimpleBgcDevice>(new SimpleBgcDevice(model, *t, *m, std::move(link)));
}

std::string SimpleBgcDevice::endpoint() const {
  if (link_) return link_->name();
  return transport_.device + " " + std::to_string(transport_.baud) + " 8N1";
}

Expected<bool> SimpleBgcDevice::open() {
  if (link_) return true;
  auto l = detail::ByteLink::open(transport_);
  if (!l) {
    stats_.connect_failed();
    return l.error();
  }
  link_ = std::move(*l);
  return true;
}

std::size_t SimpleBgcDevice::put(std::size_t at, std::uint8_t cmd, std::span<const std::uint8_t> payload) noexcept {
  return at + sb::encode_frame(cmd, payload, std::span<std::uint8_t>(tx_).subspan(at));
}

void SimpleBgcDevice::on_frame(const sb::Frame& f) noexcept {
  switch (f.cmd) {
    case sb::kCmdConfirm: {
      auto c = sb::decode_confirm(f.data());
      if (!c) return;
      if (c->cmd == sb::kCmdControl) seen_.control_confirmed = true;
      if (seen_.motors_cmd != 0 && c->cmd == seen_.motors_cmd) seen_.motors_confirmed = true;
      return;
    }
    case sb::kCmdError: {
      auto e = sb::decode_error(f.data());
      if (!e) return;
      // Only an error about what this cycle sent is this cycle's (input was discarded before).
      if (e->cmd == sb::kCmdControl || e->cmd == sb::kCmdGetAngles ||
          (seen_.motors_cmd != 0 && e->cmd == seen_.motors_cmd)) {
        seen_.error = true;
        seen_.error_cmd = e->cmd;
        seen_.error_code = e->code;
      }
      return;
    }
    case sb::kCmdGetAngles: {
      auto a = sb::decode_angles(f.data());
      if (!a) return;
      seen_.angles = true;
      seen_.last_angles = *a;
      return;
    }
    case sb::kCmdBoardInfo: {
      auto b = sb::decode_board_info(f.data());
      if (!b) return;
      board_ = *b;
      seen_.board = true;
      return;
    }
    default: return;  // a data stream or an answer to someone else's request: not ours
  }
}

SimpleBgcDevice::Wait SimpleBgcDevice::await(std::uint8_t cmd, Clock::time_point deadline) noexcept {
  auto done = [&] {
    switch (cmd) {
      case sb::kCmdGetAngles: return seen_.angles;
      case sb::kCmdBoardInfo: return seen_.board;
      default:  // a motors command: its confirmation, or its error
        return seen_.motors_confirmed || (seen_.error && seen_.error_cmd == cmd);
    }
  };
  while (!done()) {
    const std::ptrdiff_t n = link_->receive(rx_, deadline);
    if (n < 0) return Wait::kBroken;
    if (n == 0) return Wait::kTimeout;
    parser_.feed(std::span<const std::uint8_t>(rx_.data(), static_cast<std::size_t>(n)),
                 [&](const sb::Frame& f) { on_frame(f); });
  }
  return Wait::kGot;
}

Expected<DeviceInfo> SimpleBgcDevice::configure(DeviceTime, const DeviceSettings&) {
  if (auto o = open(); !o) return o.error();
  std::array<char, 16> fw{};
  for (int attempt = 0; attempt < kConfigureTries; ++attempt) {
    link_->discard_input();
    parser_.reset();
    seen_ = Seen{};
    const std::array<std::uint8_t, sb::kBoardInfoRequestPayload> cfg{0, 0};  // CFG 0: a wired port
    const std::size_t n = put(0, sb::kCmdBoardInfo, cfg);
    if (!link_->send({tx_.data(), n})) break;
    const Wait w = await(sb::kCmdBoardInfo, Clock::now() + kConfigureWait);
    if (w == Wait::kBroken) break;
    if (w == Wait::kGot) {
      stats_.record(LinkOutcome::kOk);
      if (board_.firmware_version < kMinFirmware) {
        lifecycle_ = Lifecycle::kUnconfigured;
        return fail_at("firmware",
                       std::string("the controller's firmware ") + sb::firmware_text(board_.firmware_version, fw) +
                           " is older than 2.60b0, the first with high-resolution speed and one mode per axis",
                       ErrorKind::kMismatch);
      }
      stats_.connected();
      lifecycle_ = Lifecycle::kInactive;
      motors_on_ = false;  // unknown until told: MOTORS_ON goes out with the first enable
      DeviceInfo info;
      info.axis_count = sb::kAxes;
      info.map_version = 0;
      return info;
    }
    stats_.record(LinkOutcome::kTimeout);
  }
  stats_.connect_failed();
  const std::string name = link_->name();
  if (own_link_) link_.reset();
  return fail("no answer to BOARD_INFO from " + name + " (" + std::to_string(kConfigureTries) + " tries of " +
                  std::to_string(kConfigureWait.count()) +
                  " ms): check the cable (TX to RX), the baud rate and that the controller is powered",
              ErrorKind::kUnreachable);
}

IoResult SimpleBgcDevice::activate(DeviceTime) {
  if (lifecycle_ == Lifecycle::kUnconfigured || !link_) return IoResult::kLost;
  lifecycle_ = Lifecycle::kActive;
  return IoResult::kOk;
}

IoResult SimpleBgcDevice::deactivate(DeviceTime) {
  if (lifecycle_ == Lifecycle::kUnconfigured || !link_) return IoResult::kLost;
  if (motors_on_) {
    link_->discard_input();
    parser_.reset();
    seen_ = Seen{};
    seen_.motors_cmd = sb::kCmdMotorsOff;
    const std::array<std::uint8_t, 1> mode{static_cast<std::uint8_t>(sb::MotorsOff::kNormal)};
    const std::size_t n = put(0, sb::kCmdMotorsOff, mode);
    if (!link_->send({tx_.data(), n})) return lost();
    const Wait w = await(sb::kCmdMotorsOff, Clock::now() + kConfigureWait);
    if (w == Wait::kBroken) return lost();
    if (w == Wait::kGot) motors_on_ = false;
  }
  lifecycle_ = Lifecycle::kInactive;
  return IoResult::kOk;
}

IoResult SimpleBgcDevice::lost() noexcept {
  stats_.record(LinkOutcome::kDisconnect);
  lifecycle_ = Lifecycle::kUnconfigured;
  // A port we opened is closed, so the next configure() opens it afresh; a caller's link stays.
  if (own_link_) link_.reset();
  return IoResult::kLost;
}

IoResult SimpleBgcDevice::exchange(DeviceTime, const DeviceCommand& command, DeviceFeedback& feedback) noexcept {
  if (lifecycle_ != Lifecycle::kActive || !link_) return IoResult::kLost;
  stats_.cycle();
  const Clock::time_point start = Clock::now();
  const Clock::time_point deadline = start + budget_;

  const bool reset = (command.control & bits(ControlBit::kFaultReset)) != 0;
  if (reset && !reset_seen_ && fault_) {
    fault_ = false;
    fault_code_ = FaultCode::kNone;
    error_code_ = 0;
    motors_on_ = false;  // the controller restarts its motors with MOTORS_ON
  }
  reset_seen_ = reset;
  const bool enable = (command.control & bits(ControlBit::kEnable)) != 0;

  // Nothing late from an earlier cycle may pass for this one's answer.
  link_->discard_input();
  parser_.reset();
  seen_ = Seen{};
  const std::uint64_t bad_before = parser_.bad_crcs() + parser_.bad_headers();

  std::size_t n = 0;
  if (enable != motors_on_) {
    seen_.motors_cmd = enable ? sb::kCmdMotorsOn : sb::kCmdMotorsOff;
    const std::array<std::uint8_t, 1> mode{static_cast<std::uint8_t>(sb::MotorsOff::kNormal)};
    n = put(n, seen_.motors_cmd, enable ? std::span<const std::uint8_t>() : std::span<const std::uint8_t>(mode));
  }
  if (enable) {
    sb::Control c;
    const std::size_t joints = model_.axes.size();
    if (!sb::to_control(mapping_, std::span<const double>(command.position_rad.data(), joints),
                        std::span<const double>(command.velocity_rad_s.data(), joints), c)) {
      // Refused, not clamped: the controller is not told anything it could misread.
      fault_ = true;
      fault_code_ = FaultCode::kLimit;
      error_code_ = 0;
    } else {
      std::array<std::uint8_t, sb::kControlPayload> p{};
      sb::encode(c, p);
      n = put(n, sb::kCmdControl, p);
    }
  }
  n = put(n, sb::kCmdGetAngles, {});
  if (!link_->send({tx_.data(), n})) return lost();

  Wait w = Wait::kGot;
  if (seen_.motors_cmd != 0) w = await(seen_.motors_cmd, deadline);
  if (w != Wait::kBroken) {
    const Wait a = await(sb::kCmdGetAngles, deadline);
    w = a == Wait::kGot ? w : a;
  }
  if (w == Wait::kBroken) return lost();
  if (seen_.motors_confirmed) motors_on_ = seen_.motors_cmd == sb::kCmdMotorsOn;
  if (seen_.error) {
    fault_ = true;
    fault_code_ = FaultCode::kDriveFault;
    error_code_ = seen_.error_code;
  }
  if (!seen_.angles) {
    const bool corrupt = parser_.bad_crcs() + parser_.bad_headers() != bad_before;
    stats_.record(corrupt ? LinkOutcome::kCrc : LinkOutcome::kTimeout);
    return fault_ ? IoResult::kHold : IoResult::kMissed;
  }
  if (seen_.error)
    stats_.record_exception(seen_.error_code);
  else
    stats_.record(LinkOutcome::kOk);
  stats_.round_trip(Clock::now() - start);

  const std::size_t joints = model_.axes.size();
  sb::to_joints(mapping_, seen_.last_angles, std::span<double>(feedback.position_rad.data(), joints),
                std::span<double>(feedback.velocity_rad_s.data(), joints));
  feedback.axis_count = static_cast<std::uint16_t>(joints);
  feedback.heartbeat_echo = command.heartbeat;
  feedback.status = 0;
  if (motors_on_) feedback.status |= bits(StatusBit::kEnabled);
  if (fault_) feedback.status |= bits(StatusBit::kFault);
  if (fault_code_ == FaultCode::kLimit) feedback.status |= bits(StatusBit::kAtLimit);
  feedback.fault = fault_ ? fault_code_ : FaultCode::kNone;
  feedback.detail = FaultDetail{};
  feedback.detail.code = error_code_;
  // The controller's own words for the CMD_ERROR it answered ("operation failed").
  if (error_code_ != 0) feedback.detail.state = sb::to_string(static_cast<sb::ErrorCode>(error_code_));
  return fault_ ? IoResult::kHold : IoResult::kOk;
}

Expected<SimpleBgcReport> SimpleBgcDevice::probe() {
  if (lifecycle_ == Lifecycle::kUnconfigured) {
    auto c = configure(DeviceTime{0}, DeviceSettings{});
    if (!c) return c.error();
  }
  SimpleBgcReport r;
  r.board = board_;
  for (int attempt = 0; attempt < kConfigureTries; ++attempt) {
    link_->discard_input();
    parser_.reset();
    seen_ = Seen{};
    const std::size_t n = put(0, sb::kCmdGetAngles, {});
    if (!link_->send({tx_.data(), n})) break;
    const Wait w = await(sb::kCmdGetAngles, Clock::now() + kConfigureWait);
    if (w == Wait::kBroken) break;
    if (w == Wait::kGot) {
      stats_.record(LinkOutcome::kOk);
      r.angles = seen_.last_angles;
      std::array<double, kMaxDeviceAxes> qd{};
      sb::to_joints(mapping_, r.angles, std::span<double>(r.joint_rad.data(), model_.axes.size()),
                    std::span<double>(qd.data(), model_.axes.size()));
      return r;
    }
    stats_.record(LinkOutcome::kTimeout);
  }
  return fail("BOARD_INFO answered, but no answer to CMD_GET_ANGLES from " + endpoint(), ErrorKind::kUnreachable);
}

}  // namespace qservo::drivers
