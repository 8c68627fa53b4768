#pragma once
// A line of three CiA 402 drives for the simulated-line tests: units 1, 2, 3 on a wrist, the
// third axis reversed (negative counts per degree), velocity_offset next to target_position
// so a cycle is one FC23.
#include <cstdint>
#include <span>
#include <vector>

#include "qservo/protocol/cia402.hpp"
#include "sim/sim_fixtures.hpp"

namespace qservo::test {

inline constexpr double kCountsPerDeg = 364.0888889;  // 2^17 counts per turn

inline DeviceModel wrist_model() {
  DeviceModel m = pan_tilt_model();
  m.name = "test-wrist";
  m.kinematics = Kinematics::kWrist3;
  m.axes[0].name = "a1";
  m.axes[1].name = "a2";
  AxisSpec a3 = m.axes[1];
  a3.name = "a3";
  a3.axis = Vec3(1, 0, 0);
  m.axes.push_back(a3);
  return m;
}

inline cia402::Profile wrist_profile() {
  cia402::Profile p;
  p.objects.velocity_offset = cia402::kTargetPositionIndex + 2;
  p.drives = {{1, kCountsPerDeg, kCountsPerDeg}, {2, kCountsPerDeg, kCountsPerDeg}, {3, -100.0, -100.0}};
  return p;
}

// Request PDUs, byte by byte (Modbus application protocol §6).
using Bytes = std::vector<std::uint8_t>;
inline void put16(Bytes& b, std::uint16_t v) {
  b.push_back(static_cast<std::uint8_t>(v >> 8));
  b.push_back(static_cast<std::uint8_t>(v & 0xFF));
}
inline Bytes fc03(std::uint16_t addr, std::uint16_t n, std::uint8_t fc = 0x03) {
  Bytes b{fc};
  put16(b, addr);
  put16(b, n);
  return b;
}
inline Bytes fc06(std::uint16_t addr, std::uint16_t v) {
  Bytes b{0x06};
  put16(b, addr);
  put16(b, v);
  return b;
}
inline Bytes fc16(std::uint16_t addr, const std::vector<std::uint16_t>& v) {
  Bytes b{0x10};
  put16(b, addr);
  put16(b, static_cast<std::uint16_t>(v.size()));
  b.push_back(static_cast<std::uint8_t>(2 * v.size()));
  for (const std::uint16_t x : v) put16(b, x);
  return b;
}
inline Bytes fc23(std::uint16_t raddr, std::uint16_t n, std::uint16_t waddr, const std::vector<std::uint16_t>& v) {
  Bytes b{0x17};
  put16(b, raddr);
  put16(b, n);
  put16(b, waddr);
  put16(b, static_cast<std::uint16_t>(v.size()));
  b.push_back(static_cast<std::uint8_t>(2 * v.size()));
  for (const std::uint16_t x : v) put16(b, x);
  return b;
}

/// The two registers of a 32-bit value, high word first (the profile's default).
inline std::vector<std::uint16_t> i32(std::int32_t v) {
  const auto u = static_cast<std::uint32_t>(v);
  return {static_cast<std::uint16_t>(u >> 16), static_cast<std::uint16_t>(u & 0xFFFF)};
}

}  // namespace qservo::test
