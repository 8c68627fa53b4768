#include "qservo/protocol/pelco_d.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>

namespace qservo::pelco_d {

Meaning classify(const Frame& f) noexcept {
  if (f.cmd1 != 0) return {};
  const bool in_range = f.value() < kFullTurn;
  switch (f.cmd2) {
    case kSetPanPosition: return in_range ? Meaning{Kind::kSetPosition, Axis::kPan} : Meaning{};
    case kSetTiltPosition: return in_range ? Meaning{Kind::kSetPosition, Axis::kTilt} : Meaning{};
    case kQueryPanPosition: return {Kind::kQueryPosition, Axis::kPan};
    case kQueryTiltPosition: return {Kind::kQueryPosition, Axis::kTilt};
    case kPanPositionResponse: return in_range ? Meaning{Kind::kPositionResponse, Axis::kPan} : Meaning{};
    case kTiltPositionResponse: return in_range ? Meaning{Kind::kPositionResponse, Axis::kTilt} : Meaning{};
    default: return {};
  }
}

std::uint16_t to_hundredths(double head_deg) noexcept {
  if (!std::isfinite(head_deg)) return 0;
  // Wrapped first (so a huge angle keeps its precision), rounded, wrapped again (359.996 → 0).
  double h = std::round(std::fmod(head_deg, 360.0) * 100.0);
  h = std::fmod(h, static_cast<double>(kFullTurn));
  if (h < 0) h += kFullTurn;
  return static_cast<std::uint16_t>(h);
}

const char* to_string(PanPositive p) noexcept { return p == PanPositive::kRight ? "right" : "left"; }
const char* to_string(TiltPositive p) noexcept { return p == TiltPositive::kUp ? "up" : "down"; }

Expected<HeadSettings> validate(HeadSettings s) {
  if (!std::isfinite(s.zero_pan_deg) || s.zero_pan_deg < 0.0 || s.zero_pan_deg >= 360.0)
    return fail_at("zero_pan_deg", "must be in [0, 360)");
  if (!std::isfinite(s.zero_tilt_deg) || s.zero_tilt_deg < 0.0 || s.zero_tilt_deg >= 360.0)
    return fail_at("zero_tilt_deg", "must be in [0, 360)");
  if (!std::isfinite(s.max_speed_dps) || s.max_speed_dps <= 0.0 || s.max_speed_dps > 1000.0)
    return fail_at("max_speed_dps", "must be in (0, 1000]");
  return s;
}

double sign(const HeadSettings& s, Axis axis) noexcept {
  // Joint pan grows to the left, joint tilt grows downwards (the header's conventions).
  if (axis == Axis::kPan) return s.pan_positive == PanPositive::kLeft ? 1.0 : -1.0;
  return s.tilt_positive == TiltPositive::kDown ? 1.0 : -1.0;
}

double zero_deg(const HeadSettings& s, Axis axis) noexcept {
  return axis == Axis::kPan ? s.zero_pan_deg : s.zero_tilt_deg;
}

namespace {
double wrap360(double deg) noexcept {
  double w = std::fmod(deg, 360.0);
  if (w < 0) w += 360.0;
  return w >= 360.0 ? 0.0 : w;
}
}  // namespace

double head_from_joint(const HeadSettings& s, Axis axis, double joint_deg) noexcept {
  return wrap360(sign(s, axis) * joint_deg + zero_deg(s, axis));
}

double joint_from_head(const HeadSettings& s, Axis axis, double head_deg, double near_deg) noexcept {
  // sign is ±1, its own inverse: joint ≡ sign × (head − zero) (mod 360).
  const double j = sign(s, axis) * (head_deg - zero_deg(s, axis));
  return j + 360.0 * std::round((near_deg - j) / 360.0);
}

Expected<double> check_rate(const TransportSpec& transport, double rate_hz) {
  const double limit = wire_limit_hz(transport.baud);
  if (limit <= 0.0 || rate_hz <= limit) return rate_hz;
  char text[240];
  // Rounded down, so the figure given is always a rate the wire carries.
  std::snprintf(text, sizeof text,
                "%g Hz is above the wire limit of %.1f Hz (Pelco-D at %u 8N1: set pan, set tilt, one query and its "
                "answer, %zu bytes a cycle, plus %.0f ms turnaround)",
                rate_hz, std::floor(limit * 10.0) / 10.0, transport.baud, kCycleBytes, kTurnaroundMarginS * 1e3);
  return fail_at("rate_hz", text);
}

std::size_t Parser::feed(std::span<const std::uint8_t> bytes) noexcept {
  const std::size_t n = std::min(bytes.size(), buf_.size() - used_);
  if (n > 0) std::memcpy(buf_.data() + used_, bytes.data(), n);
  used_ += n;
  return n;
}

void Parser::drop(std::size_t n) noexcept {
  std::memmove(buf_.data(), buf_.data() + n, used_ - n);
  used_ -= n;
}

Parsed Parser::next(Frame& out) noexcept {
  for (;;) {
    std::size_t skip = 0;
    while (skip < used_ && buf_[skip] != kSync) ++skip;
    if (skip > 0) {
      discarded_ += skip;
      drop(skip);
    }
    if (used_ < kGeneralResponseBytes) return Parsed::kNone;
    if (used_ >= kFrameBytes) {
      const Frame f{buf_[1], buf_[2], buf_[3], buf_[4], buf_[5]};
      if (checksum(f) == buf_[6]) {
        out = f;
        drop(kFrameBytes);
        return Parsed::kFrame;
      }
    }
    if (general_ && static_cast<std::uint8_t>(buf_[1] + buf_[2]) == buf_[3]) {
      // With fewer than 7 bytes this could still be a position response's first four; wait.
      const bool maybe_position = buf_[2] == 0 && (buf_[3] == kPanPositionResponse || buf_[3] == kTiltPositionResponse);
      if (used_ >= kFrameBytes || !maybe_position) {
        drop(kGeneralResponseBytes);
        return Parsed::kGeneralResponse;
      }
    }
    if (used_ < kFrameBytes) return Parsed::kNone;
    // Not a frame from here: give up this sync byte only and look for the next one.
    ++discarded_;
    drop(1);
  }
}

}  // namespace qservo::pelco_d
