#include "qservo/jog/jog_shaper.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace qservo::jog {

double shape_axis(double x, double deadband, double expo) noexcept {
  const double a = std::abs(x);
  if (!(a > deadband)) return 0.0;  // NaN lands here too
  const double y = std::min((a - deadband) / (1.0 - deadband), 1.0);
  return std::copysign((1.0 - expo) * y + expo * y * y * y, x);
}

Expected<JogShaping> validate(const JogShaping& s) {
  if (!(s.deadband >= 0.0 && s.deadband < 1.0)) return fail_at("deadband", "must be in [0, 1)");
  if (!(s.expo >= 0.0 && s.expo <= 1.0)) return fail_at("expo", "must be in [0, 1]");
  if (!(s.timeout_s > 0.0 && s.timeout_s <= 10.0)) return fail_at("timeout_s", "must be in (0, 10] s");
  if (s.target == JogTarget::kWorld) {
    if (!(s.max_rad_s > 0.0 && std::isfinite(s.max_rad_s))) return fail_at("max_rad_s", "must be positive");
  } else {
    if (s.joint_count == 0 || s.joint_count > kMaxJogJoints)
      return fail_at("joint_count", "must be in 1.." + std::to_string(kMaxJogJoints));
    for (std::size_t k = 0; k < s.joint_count; ++k)
      if (!(s.joint_max_rad_s[k] > 0.0 && std::isfinite(s.joint_max_rad_s[k])))
        return fail_at("joint_max_rad_s[" + std::to_string(k) + "]", "must be positive");
  }
  return s;
}

void JogShaper::update(const JogReading& reading, double t_s) noexcept {
  if (gone_ || !reading.valid) {
    if (!gone_) buttons_ = reading.buttons;
    return;
  }
  auto shaped = [&](SignedChannel c) {
    const double v = shape_axis(reading.axes[static_cast<std::size_t>(c.channel)], shaping_.deadband, shaping_.expo);
    return c.invert ? -v : v;
  };
  velocity_rad_s_ = {};
  if (shaping_.target == JogTarget::kWorld) {
    for (std::size_t i = 0; i < 3; ++i) velocity_rad_s_[i] = shaping_.max_rad_s * shaped(kSpaceMouseToWorld[i]);
  } else {
    for (std::size_t k = 0; k < shaping_.joint_count; ++k)
      velocity_rad_s_[k] = shaping_.joint_max_rad_s[k] * shaped(shaping_.joints[k]);
  }
  deflected_ = std::any_of(velocity_rad_s_.begin(), velocity_rad_s_.end(), [](double v) { return v != 0.0; });
  buttons_ = reading.buttons;
  have_reading_ = true;
  last_t_s_ = t_s;
}

void JogShaper::gone(std::string_view reason) noexcept {
  gone_ = true;
  reason_size_ = std::min(reason.size(), reason_.size());
  std::copy_n(reason.data(), reason_size_, reason_.data());
}

JogCommand JogShaper::command(double now_s) const noexcept {
  JogCommand c;
  c.target = shaping_.target;
  if (gone_) {
    c.stop = JogStop::kGone;
    return c;
  }
  c.buttons = buttons_;
  if (!have_reading_) {
    c.stop = JogStop::kNoReport;
    return c;
  }
  if (!deflected_) {
    c.stop = JogStop::kIdle;
    return c;
  }
  if (!(now_s - last_t_s_ <= shaping_.timeout_s)) {
    c.stop = JogStop::kTimeout;
    return c;
  }
  c.velocity_rad_s = velocity_rad_s_;
  c.stop = JogStop::kMoving;
  return c;
}

}  // namespace qservo::jog
