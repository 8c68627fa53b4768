#include "qservo/sim/generic_device.hpp"

#include <spdlog/spdlog.h>

#include <array>

namespace qservo::sim {
namespace {
constexpr std::uint16_t kMapVersion = 1;
}

GenericMapDevice::GenericMapDevice(const DeviceModel& model, const SimParams& params, const RegisterMap& map,
                                   std::uint8_t unit_id, const FaultPlan& faults)
    : map_(map),
      axes_(model.axes.size()),
      unit_(unit_id),
      access_(map, model.axes.size()),
      drive_(model, params),
      injector_(faults),
      holding_(access_.size(), 0),
      input_(access_.size(), 0) {
  is_target_.assign(access_.size(), false);
  for (std::size_t i = 0; i < axes_; ++i)
    for (const std::uint32_t base : {map_.target_pos, map_.target_vel})
      for (std::uint32_t k = 0; k < 2; ++k) is_target_[base + map_.axis_stride * i + k] = true;
  holding().at(map_.map_version) = kMapVersion;
  holding().at(map_.watchdog_ms) = drive_.watchdog_ms();
  // The targets start at the measured pose, so a host that enables first and writes later
  // sees no move.
  DeviceCommand initial;
  for (std::size_t i = 0; i < axes_; ++i) initial.position_rad[i] = drive_.feedback().position_rad[i];
  (void)codec::encode_command(map_, axes_, initial, holding());
  mirror();
}

void GenericMapDevice::mirror() noexcept {
  (void)codec::encode_state(map_, axes_, drive_.feedback(), holding());
  (void)codec::encode_state(map_, axes_, drive_.feedback(), input());
  input().at(map_.map_version) = kMapVersion;
}

void GenericMapDevice::apply_writes(const ModbusRequest& r, DeviceTime t) noexcept {
  const codec::RegisterImage img = holding();
  bool command = false;
  bool targets = false;
  const codec::Block cmd = codec::command_block(map_, axes_);
  for (std::uint32_t i = 0; i < r.write.count; ++i) {
    const std::uint32_t a = r.write.start + i;
    img.at(a) = r.value(i);
    command = command || cmd.contains(a);
    targets = targets || is_target_[a];
  }
  if (command) {
    DeviceCommand c;
    (void)codec::decode_command(map_, axes_, codec::ConstRegisterImage{img.regs, img.first}, c);
    drive_.command(t, c, targets);
  }
  if (r.write.contains(map_.watchdog_ms)) drive_.set_watchdog_ms(t, img.at(map_.watchdog_ms));
}

Answer GenericMapDevice::execute(std::uint8_t unit, std::span<const std::uint8_t> pdu, DeviceTime t,
                                 std::span<std::uint8_t> reply) noexcept {
  const ParsedRequest p = parse_request(pdu);
  ModbusException ex = p.error;
  if (ex == ModbusException::kNone) ex = access_.check(p.request);
  advance(t);
  if (ex == ModbusException::kNone) apply_writes(p.request, t);
  mirror();
  if (unit == 0) return Answer{AnswerKind::kNoAnswer, 0, ex};
  if (ex != ModbusException::kNone)
    return Answer{AnswerKind::kReply, render_exception(p.request.function, ex, reply), ex};
  const bool input_regs = p.request.function == static_cast<std::uint8_t>(FunctionCode::kReadInput);
  const std::vector<std::uint16_t>& src = input_regs ? input_ : holding_;
  const std::span<const std::uint16_t> values =
      std::span<const std::uint16_t>(src).subspan(p.request.read.start, p.request.read.count);
  return Answer{AnswerKind::kReply, render_reply(p.request, values, reply), ModbusException::kNone};
}

void GenericMapDevice::advance(DeviceTime t) noexcept {
  injector_.advance(drive_, t);
  mirror();
}

void GenericMapDevice::report() {
  const DriveState state = drive_.state();
  const FaultCode fault = drive_.fault();
  if (state != logged_state_ || fault != logged_fault_) {
    if (fault != FaultCode::kNone && fault != logged_fault_)
      spdlog::warn("drive {} -> {}: fault {} ({})", to_string(logged_state_), to_string(state), static_cast<int>(fault),
                   to_string(fault));
    else
      spdlog::info("drive {} -> {}", to_string(logged_state_), to_string(state));
    logged_state_ = state;
    logged_fault_ = fault;
  }
  const FaultPlan& plan = injector_.plan();
  const bool frozen = plan.freeze_feedback_at && drive_.now() >= *plan.freeze_feedback_at;
  if (frozen && !logged_frozen_) spdlog::warn("fault injection: feedback frozen");
  logged_frozen_ = frozen;
}

}  // namespace qservo::sim
