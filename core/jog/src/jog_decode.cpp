#include "qservo/jog/jog_decode.hpp"

#include <algorithm>
#include <string>

namespace qservo::jog {
namespace {

constexpr std::uint8_t kTranslationReport = 1;
constexpr std::uint8_t kRotationReport = 2;
constexpr std::uint8_t kButtonReport = 3;
constexpr std::size_t kSeparateAxisBytes = 1 + 3 * 2;  // id + three int16
constexpr std::size_t kSixAxisBytes = 1 + 6 * 2;       // id + six int16
constexpr std::size_t kButtonBytes = 2;                // id + at least one byte of bits

// Little-endian int16 at `at`; the caller has checked the length.
std::int16_t le_int16(std::span<const std::uint8_t> r, std::size_t at) noexcept {
  const auto u = static_cast<std::uint16_t>(r[at] | (r[at + 1] << 8));
  return static_cast<std::int16_t>(u);
}

double normalised(std::int16_t raw) noexcept {
  return std::clamp(static_cast<double>(raw) / kSpaceMouseFullScale, -1.0, 1.0);
}

// Up to four bytes of button bits, little-endian, as far as the report reaches.
std::uint32_t button_bits(std::span<const std::uint8_t> r) noexcept {
  std::uint32_t bits = 0;
  for (std::size_t i = 1; i < r.size() && i <= 4; ++i) bits |= static_cast<std::uint32_t>(r[i]) << (8 * (i - 1));
  return bits;
}

}  // namespace

std::optional<JogChannel> channel_from_string(std::string_view name) noexcept {
  for (std::uint8_t i = 0; i < kJogChannels; ++i) {
    const auto c = static_cast<JogChannel>(i);
    if (name == to_string(c)) return c;
  }
  return std::nullopt;
}

std::optional<JogAction> action_from_string(std::string_view name) noexcept {
  for (std::uint8_t i = 0; i < kJogActions; ++i) {
    const auto a = static_cast<JogAction>(i);
    if (name == to_string(a)) return a;
  }
  return std::nullopt;
}

std::optional<ReportLayout> spacemouse_layout(UsbId id) noexcept {
  if (std::find(kSpaceMouseSixAxisIds.begin(), kSpaceMouseSixAxisIds.end(), id) != kSpaceMouseSixAxisIds.end())
    return ReportLayout::kSpaceMouseSixAxis;
  if (std::find(kSpaceMouseSeparateIds.begin(), kSpaceMouseSeparateIds.end(), id) != kSpaceMouseSeparateIds.end())
    return ReportLayout::kSpaceMouseSeparate;
  return std::nullopt;
}

Expected<GamepadMapping> validate(GamepadMapping mapping) {
  if (mapping.axes.empty()) return fail_at("axes", "a gamepad mapping needs at least one axis");
  for (std::size_t i = 0; i < mapping.axes.size(); ++i) {
    const GamepadAxis& a = mapping.axes[i];
    const std::string at = "axes[" + std::to_string(i) + "]";
    if (a.bits != 8 && a.bits != 16) return fail_at(at + ".bits", "must be 8 or 16");
    if (a.offset + a.bits / 8 > kMaxReportBytes)
      return fail_at(at + ".offset",
                     "must leave the value inside a " + std::to_string(kMaxReportBytes) + "-byte report");
    const std::int32_t lo = a.is_signed ? -(1 << (a.bits - 1)) : 0;
    const std::int32_t hi = a.is_signed ? (1 << (a.bits - 1)) - 1 : (1 << a.bits) - 1;
    const std::string range = "must be in " + std::to_string(lo) + ".." + std::to_string(hi) +
                              (a.is_signed ? " for a signed " : " for an unsigned ") + std::to_string(a.bits) +
                              "-bit value";
    if (a.raw_min < lo || a.raw_min > hi) return fail_at(at + ".min", range);
    if (a.raw_max < lo || a.raw_max > hi) return fail_at(at + ".max", range);
    if (!(a.raw_min < a.raw_max)) return fail_at(at + ".max", "must be above min");
  }
  for (std::size_t i = 0; i < mapping.buttons.size(); ++i) {
    const GamepadButton& b = mapping.buttons[i];
    const std::string at = "buttons[" + std::to_string(i) + "]";
    if (b.bit > 7) return fail_at(at + ".bit", "must be in 0..7");
    if (b.offset >= kMaxReportBytes)
      return fail_at(at + ".offset", "must be inside a " + std::to_string(kMaxReportBytes) + "-byte report");
  }
  return mapping;
}

JogDecoder JogDecoder::spacemouse(ReportLayout layout) noexcept { return JogDecoder(layout); }

Expected<JogDecoder> JogDecoder::gamepad(GamepadMapping mapping) {
  auto valid = validate(std::move(mapping));
  if (!valid) return valid.error();
  JogDecoder d(ReportLayout::kGamepad);
  d.mapping_ = std::move(*valid);
  return d;
}

DecodeResult JogDecoder::feed(std::span<const std::uint8_t> report) noexcept {
  const DecodeResult r = layout_ == ReportLayout::kGamepad ? feed_gamepad(report) : feed_spacemouse(report);
  switch (r) {
    case DecodeResult::kAccepted: ++counters_.accepted; break;
    case DecodeResult::kRejected: ++counters_.rejected; break;
    case DecodeResult::kIgnored: ++counters_.ignored; break;
  }
  return r;
}

DecodeResult JogDecoder::feed_spacemouse(std::span<const std::uint8_t> r) noexcept {
  if (r.empty()) return DecodeResult::kRejected;
  const std::uint8_t id = r[0];
  auto axes = [&](std::size_t first, std::size_t count) {
    for (std::size_t k = 0; k < count; ++k) reading_.axes[first + k] = normalised(le_int16(r, 1 + 2 * k));
    reading_.valid = true;
  };
  if (id == kButtonReport) {
    if (r.size() < kButtonBytes) return DecodeResult::kRejected;
    reading_.buttons = button_bits(r);
    return DecodeResult::kAccepted;
  }
  if (layout_ == ReportLayout::kSpaceMouseSixAxis) {
    if (id != kTranslationReport) return DecodeResult::kIgnored;
    if (r.size() < kSixAxisBytes) return DecodeResult::kRejected;
    axes(0, 6);
    return DecodeResult::kAccepted;
  }
  if (id != kTranslationReport && id != kRotationReport) return DecodeResult::kIgnored;
  if (r.size() < kSeparateAxisBytes) return DecodeResult::kRejected;
  axes(id == kTranslationReport ? 0 : 3, 3);
  return DecodeResult::kAccepted;
}

DecodeResult JogDecoder::feed_gamepad(std::span<const std::uint8_t> r) noexcept {
  if (r.empty()) return DecodeResult::kRejected;
  // A report is used when some entry is for its id; every such entry must fit, or the whole
  // report is rejected (a half-applied report would move some axes and not others).
  auto ours = [&](std::uint8_t id) { return id == 0 || id == r[0]; };
  bool used = false;
  for (const GamepadAxis& a : mapping_.axes) {
    if (!ours(a.report_id)) continue;
    used = true;
    if (static_cast<std::size_t>(a.offset) + a.bits / 8u > r.size()) return DecodeResult::kRejected;
  }
  for (const GamepadButton& b : mapping_.buttons) {
    if (!ours(b.report_id)) continue;
    used = true;
    if (static_cast<std::size_t>(b.offset) >= r.size()) return DecodeResult::kRejected;
  }
  if (!used) return DecodeResult::kIgnored;
  bool any_axis = false;
  for (const GamepadAxis& a : mapping_.axes) {
    if (!ours(a.report_id)) continue;
    std::int32_t raw = r[a.offset];
    if (a.bits == 16) raw |= r[a.offset + 1u] << 8;
    if (a.is_signed) raw = a.bits == 16 ? static_cast<std::int16_t>(raw) : static_cast<std::int8_t>(raw);
    // The midpoint of [min, max] is 0: a stick at rest reads 0 however its range is centred.
    const double mid = 0.5 * (static_cast<double>(a.raw_min) + static_cast<double>(a.raw_max));
    const double half = 0.5 * (static_cast<double>(a.raw_max) - static_cast<double>(a.raw_min));
    double v = std::clamp((static_cast<double>(raw) - mid) / half, -1.0, 1.0);
    if (a.invert) v = -v;
    reading_.axes[static_cast<std::size_t>(a.channel)] = v;
    any_axis = true;
  }
  if (any_axis) reading_.valid = true;
  // The actions this report's buttons map to are held when any of their bits is set.
  std::uint32_t mapped = 0;
  std::uint32_t held = 0;
  for (const GamepadButton& b : mapping_.buttons) {
    if (!ours(b.report_id)) continue;
    mapped |= bit(b.action);
    if ((static_cast<unsigned>(r[b.offset]) >> b.bit) & 1u) held |= bit(b.action);
  }
  reading_.buttons = (reading_.buttons & ~mapped) | held;
  return DecodeResult::kAccepted;
}

}  // namespace qservo::jog
