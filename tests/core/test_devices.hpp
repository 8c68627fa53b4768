#pragma once
// Device models for the kinematics, follower, limiter and move tests, built in code so that
// core's tests need no file loader. The first three mirror config/devices/*.yaml; the
// others exercise what the shipped ones do not (gimbal lock within travel, over-the-top
// tilt, zero offsets, a limited yaw).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "qservo/base/units.hpp"
#include "qservo/device/device_model.hpp"
#include "qservo/joints/kinematics.hpp"

namespace qservo::test {

/// Relative slack for comparing a step against a limit: the limiter and the move generator
/// compute v and x = x + v dt in double, so a step exactly at the limit may read 1e-12 above it.
inline constexpr double kLimitSlack = 1e-9;

inline AxisSpec limited_axis(std::string name, Vec3 axis, double min_deg, double max_deg, double vel_dps,
                             double acc_dps2, double offset_deg = 0.0) {
  AxisSpec a;
  a.name = std::move(name);
  a.axis = axis;
  a.min_rad = min_deg * kRadPerDeg;
  a.max_rad = max_deg * kRadPerDeg;
  a.max_vel_rad_s = vel_dps * kRadPerDeg;
  a.max_acc_rad_s2 = acc_dps2 * kRadPerDeg;
  a.zero_offset_rad = offset_deg * kRadPerDeg;
  return a;
}

inline AxisSpec continuous_axis(std::string name, Vec3 axis, double vel_dps, double acc_dps2) {
  AxisSpec a = limited_axis(std::move(name), axis, 0, 0, vel_dps, acc_dps2);
  a.continuous = true;
  return a;
}

inline DeviceModel make_device(std::string name, Kinematics k, std::vector<AxisSpec> axes, double rate_hz = 250) {
  DeviceModel m;
  m.name = std::move(name);
  m.kinematics = k;
  m.axes = std::move(axes);
  m.rate_hz = rate_hz;
  auto v = validate(m);
  EXPECT_TRUE(v) << v.error().what();
  return v ? *v : m;
}

/// As config/devices/pan_tilt.yaml: pan ±170° (cable wrap), tilt -90° (zenith) .. 30°.
inline DeviceModel pan_tilt() {
  return make_device(
      "pan-tilt", Kinematics::kPanTilt,
      {limited_axis("pan", Vec3::UnitZ(), -170, 170, 120, 400), limited_axis("tilt", Vec3::UnitY(), -90, 30, 90, 300)},
      100);
}
/// A pan-tilt whose tilt goes 45° over the top, so the flipped solution is usable.
inline DeviceModel pan_tilt_over_top() {
  return make_device(
      "pan-tilt-over-top", Kinematics::kPanTilt,
      {limited_axis("pan", Vec3::UnitZ(), -170, 170, 120, 400), limited_axis("tilt", Vec3::UnitY(), -135, 30, 90, 300)},
      100);
}
/// As config/devices/gimbal3.yaml: yaw (slip ring), roll ±45°, pitch -100..120°.
inline DeviceModel gimbal_yaw_roll_pitch() {
  return make_device(
      "gimbal-yrp", Kinematics::kGimbal3,
      {continuous_axis("yaw", Vec3::UnitZ(), 180, 720), limited_axis("roll", Vec3::UnitX(), -45, 45, 120, 600),
       limited_axis("pitch", Vec3::UnitY(), -100, 120, 150, 600)});
}
/// Yaw-pitch-roll: gimbal lock at pitch ±90° (boresight straight up or down), within travel.
inline DeviceModel gimbal_yaw_pitch_roll() {
  return make_device(
      "gimbal-ypr", Kinematics::kGimbal3,
      {continuous_axis("yaw", Vec3::UnitZ(), 180, 720), limited_axis("pitch", Vec3::UnitY(), -90, 90, 150, 600),
       continuous_axis("roll", Vec3::UnitX(), 180, 720)});
}
/// As config/devices/wrist3.yaml: roll ±270°, pitch ±120°, flange roll continuous.
inline DeviceModel wrist_roll_pitch_roll() {
  return make_device(
      "wrist", Kinematics::kWrist3,
      {limited_axis("roll1", Vec3::UnitX(), -270, 270, 200, 800),
       limited_axis("pitch", Vec3::UnitY(), -120, 120, 200, 800), continuous_axis("roll2", Vec3::UnitX(), 300, 1200)});
}
/// A yaw-roll-pitch gimbal with a limited yaw and zero offsets on every axis.
inline DeviceModel gimbal_with_offsets() {
  return make_device("gimbal-offsets", Kinematics::kGimbal3,
                     {limited_axis("yaw", Vec3::UnitZ(), -160, 220, 180, 720, 30),
                      limited_axis("roll", Vec3::UnitX(), -40, 50, 120, 600, 5),
                      limited_axis("pitch", Vec3::UnitY(), -80, 140, 150, 600, 20)});
}

inline std::vector<DeviceModel> all_devices() {
  return {pan_tilt(),
          pan_tilt_over_top(),
          gimbal_yaw_roll_pitch(),
          gimbal_yaw_pitch_roll(),
          wrist_roll_pitch_roll(),
          gimbal_with_offsets()};
}

inline KinematicChain chain_of(const DeviceModel& m) {
  auto c = KinematicChain::build(m);
  if (!c) ADD_FAILURE() << c.error().what();
  return *c;
}

}  // namespace qservo::test
