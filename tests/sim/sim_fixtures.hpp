#pragma once
// Devices and helpers shared by the simulated-device tests.
#include <chrono>

#include "qservo/base/units.hpp"
#include "qservo/device/device.hpp"
#include "qservo/device/device_model.hpp"
#include "qservo/sim/sim_params.hpp"

namespace qservo::test {

using namespace std::chrono_literals;

/// A pan-tilt head: pan ±170° (120 °/s, 400 °/s²), tilt -90..30° (90 °/s, 300 °/s²).
inline DeviceModel pan_tilt_model() {
  DeviceModel m;
  m.name = "test-pan-tilt";
  m.kinematics = Kinematics::kPanTilt;
  AxisSpec pan{"pan", Vec3(0, 0, 1), -170 * kRadPerDeg, 170 * kRadPerDeg, 120 * kRadPerDeg, 400 * kRadPerDeg,
               0.0,   false};
  AxisSpec tilt{"tilt", Vec3(0, 1, 0), -90 * kRadPerDeg, 30 * kRadPerDeg, 90 * kRadPerDeg, 300 * kRadPerDeg,
                0.0,    false};
  m.axes = {pan, tilt};
  return m;
}

/// The same head with a continuous (slip-ring) pan.
inline DeviceModel continuous_pan_model() {
  DeviceModel m = pan_tilt_model();
  m.axes[0].continuous = true;
  return m;
}

inline DeviceCommand command(std::uint16_t control, std::uint16_t heartbeat, double pan_deg = 0, double tilt_deg = 0) {
  DeviceCommand c;
  c.control = control;
  c.heartbeat = heartbeat;
  c.position_rad[0] = pan_deg * kRadPerDeg;
  c.position_rad[1] = tilt_deg * kRadPerDeg;
  return c;
}

inline constexpr std::uint16_t kEnable = bits(ControlBit::kEnable);
inline constexpr std::uint16_t kReset = bits(ControlBit::kFaultReset);
inline constexpr std::uint16_t kQuickStop = bits(ControlBit::kQuickStop);

}  // namespace qservo::test
