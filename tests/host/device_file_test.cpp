#include "qservo/config/device_file.hpp"

#include <gtest/gtest.h>

#include "qservo/base/units.hpp"
#include "support/load_error.hpp"
#include "support/temp_file.hpp"

namespace qservo::host {
namespace {
using test::TempFile;

const char* kGood = R"(name: t
kinematics: pan_tilt
axes:
  - {name: pan,  axis: [0, 0, 2], min_deg: -170, max_deg: 170, max_vel_dps: 120, max_acc_dps2: 400}
  - {name: tilt, axis: [0, 1, 0], min_deg: -90,  max_deg: 30,  max_vel_dps: 90,  max_acc_dps2: 300}
rate_hz: 100
)";

std::string error_of(const std::string& yaml) {
  return test::load_error(yaml, "dev.yaml", [](const std::string& path) { return load_device_file(path); });
}

TEST(DeviceFile, ShippedDevicesLoad) {
  for (const char* name : {"pan_tilt", "gimbal3", "wrist3"}) {
    const auto r = load_device_file(std::string(QSERVO_CONFIG_DIR) + "/devices/" + name + ".yaml");
    ASSERT_TRUE(r) << r.error().what();
    EXPECT_EQ(r->model.axes.size(), axis_count(r->model.kinematics));
  }
}

TEST(DeviceFile, ConvertsUnitsAndNormalisesAxes) {
  TempFile f(kGood);
  const auto r = load_device_file(f.path());
  ASSERT_TRUE(r) << r.error().what();
  const auto& pan = r->model.axes[0];
  EXPECT_DOUBLE_EQ(pan.max_rad, 170 * kRadPerDeg);
  EXPECT_DOUBLE_EQ(pan.max_acc_rad_s2, 400 * kRadPerDeg);
  EXPECT_DOUBLE_EQ(pan.axis.z(), 1.0);
  EXPECT_EQ(r->transport.kind, TransportKind::kSim);
  EXPECT_EQ(r->registers.actual_pos, 36);
}

TEST(DeviceFile, BadFilesNameLineColumnAndField) {
  std::string s = kGood;
  EXPECT_EQ(error_of(s), "(no error)");
  EXPECT_EQ(error_of(s + "colour: red\n"), "7:1: colour: unknown field");
  EXPECT_EQ(error_of(s + "transport: {kind: carrier_pigeon}\n"),
            "7:19: transport.kind: unknown transport 'carrier_pigeon' (known: modbus_tcp, modbus_rtu, sim)");
  EXPECT_EQ(error_of(s + "transport: {kind: modbus_tcp, port: 70000}\n"), "7:37: transport.port: must be in 1..65535");
  EXPECT_EQ(error_of(s + "registers: fancy\n"),
            "7:12: registers: unknown register map 'fancy' (known: generic, or an inline map)");
  EXPECT_EQ(error_of(s + "registers: {status: 2}\n"), "7:12: registers: status and target_pos[0] share register 2");
  std::string bad_limits = s;
  bad_limits.replace(bad_limits.find("max_deg: 30"), 11, "max_deg: -95");
  EXPECT_EQ(error_of(bad_limits), "5:59: axes[1].max_deg: must be above min_deg");
  std::string typo = s;
  typo.replace(typo.find("max_vel_dps: 90"), 15, "max_vel: 90");
  EXPECT_EQ(error_of(typo), "5:5: axes[1].max_vel_dps: required field is missing");
  std::string three = s;
  three.replace(three.find("pan_tilt"), 8, "gimbal3");
  EXPECT_EQ(error_of(three), "4:3: axes: gimbal3 needs 3 axes, found 2");
  EXPECT_EQ(error_of("kinematics: pan_tilt\naxes: 3\n"), "2:7: axes: expected a list of axes");
}

// One baud rule (protocol's is_standard_baud) for device files, qservo-sim and the driver:
// libmodbus would silently run an unknown rate at 9600.
TEST(DeviceFile, OnlyStandardBaudRatesAreAccepted) {
  // At 0.1 Hz even 300 baud carries the cycle (the wire limit is checked too).
  std::string slow = kGood;
  slow.replace(slow.find("rate_hz: 100"), 12, "rate_hz: 0.1");
  const std::string rtu = slow + "transport: {kind: modbus_rtu, device: /dev/ttyUSB0, baud: ";
  EXPECT_EQ(error_of(rtu + "115200}\n"), "(no error)");
  EXPECT_EQ(error_of(rtu + "250000}\n").substr(0, 72),
            "7:59: transport.baud: 250000 is not a standard serial rate (300, 600, 12");
  for (const std::uint32_t b : standard_bauds())
    EXPECT_EQ(error_of(rtu + std::to_string(b) + "}\n"), "(no error)") << b;
  EXPECT_FALSE(is_standard_baud(250000));
  EXPECT_TRUE(is_standard_baud(9600));
}

TEST(DeviceFile, RtuTransportTakesRs485AndInlineMapsTheirPacking) {
  std::string s =
      std::string(kGood) +
      "transport: {kind: modbus_rtu, device: /dev/ttyUSB0, baud: 115200, rs485: true}\n"
      "registers: {word_order: low_first, position_units_per_deg: 100, velocity_units_per_dps: 10, fc23: false}\n";
  s.replace(s.find("rate_hz: 100"), 12, "rate_hz: 50");  // without FC23 the wire carries 74 Hz
  TempFile f(s);
  const auto r = load_device_file(f.path());
  ASSERT_TRUE(r) << r.error().what();
  EXPECT_TRUE(r->transport.rs485);
  EXPECT_FALSE(r->registers.fc23);
  EXPECT_EQ(r->registers.word_order, WordOrder::kLowFirst);
  EXPECT_DOUBLE_EQ(r->registers.position_units_per_deg, 100.0);
  EXPECT_DOUBLE_EQ(r->registers.velocity_units_per_dps, 10.0);
  // Defaults: no RS-485 mode, FC23, millidegrees.
  TempFile g(std::string(kGood) + "transport: {kind: modbus_rtu, device: /dev/ttyUSB0}\n");
  const auto d = load_device_file(g.path());
  ASSERT_TRUE(d) << d.error().what();
  EXPECT_FALSE(d->transport.rs485);
  EXPECT_TRUE(d->registers.fc23);
  EXPECT_DOUBLE_EQ(d->registers.position_units_per_deg, 1000.0);
}

TEST(DeviceFile, Rs485IsAnRtuFieldAndScalesMustBePositive) {
  const std::string s = kGood;
  EXPECT_EQ(error_of(s + "transport: {kind: modbus_tcp, rs485: true}\n"), "7:31: transport.rs485: unknown field");
  EXPECT_EQ(error_of(s + "transport: {kind: modbus_rtu, device: /dev/ttyS0, rs485: maybe}\n").substr(0, 22),
            "7:58: transport.rs485:");
  EXPECT_EQ(error_of(s + "registers: {position_units_per_deg: 0}\n"),
            "7:37: registers.position_units_per_deg: must be in (0, 1e6] register units per degree");
}

TEST(DeviceFile, ARateAboveTheWireLimitIsRefusedWithTheLimit) {
  // Two axes at 115200 8N1: FC23 of 33 + 29 bytes plus two 1.75 ms gaps, 112.6 Hz.
  std::string s = kGood;
  s.replace(s.find("rate_hz: 100"), 12, "rate_hz: 200");
  EXPECT_EQ(error_of(s + "transport: {kind: modbus_rtu, device: /dev/ttyUSB0, baud: 115200}\n"),
            "6:10: rate_hz: 200 Hz is above the wire limit of 112.5 Hz (2 axes, FC23 at 115200 8N1)");
  // Without FC23 the limit is lower.
  EXPECT_EQ(error_of(kGood + std::string("transport: {kind: modbus_rtu, device: /dev/ttyUSB0, baud: 115200}\n"
                                         "registers: {fc23: false}\n")),
            "6:10: rate_hz: 100 Hz is above the wire limit of 74.4 Hz (2 axes, FC16 + FC03 at 115200 8N1)");
  // TCP and the in-process simulator have no wire limit.
  EXPECT_EQ(error_of(s + "transport: {kind: modbus_tcp}\n"), "(no error)");
}

// The optional `jog:` section (HID jog device, issue 12).
Expected<DeviceConfig> load_text(const std::string& yaml) { return parse_device_text(yaml, "dev.yaml"); }

TEST(JogSection, DefaultsWhenAbsent) {
  const auto r = load_text(kGood);
  ASSERT_TRUE(r) << r.error().what();
  const jog::JogSettings& j = r->jog;
  EXPECT_EQ(j.device, "");  // the first SpaceMouse
  EXPECT_EQ(j.shaping.deadband, 0.1);
  EXPECT_EQ(j.shaping.expo, 0.3);
  EXPECT_DOUBLE_EQ(j.shaping.max_rad_s, 30.0 * kRadPerDeg);
  EXPECT_EQ(j.shaping.timeout_s, 0.2);
  EXPECT_EQ(j.shaping.target, jog::JogTarget::kWorld);
  EXPECT_FALSE(j.gamepad);
}

TEST(JogSection, WorldAndJointsAndAGamepad) {
  auto r = load_text(std::string(kGood) +
                     "jog: {device: 256F:C62E, deadband: 0.05, expo: 0, max_dps: 45, timeout_ms: 150}\n");
  ASSERT_TRUE(r) << r.error().what();
  EXPECT_EQ(r->jog.device, "256F:C62E");
  EXPECT_EQ(r->jog.shaping.deadband, 0.05);
  EXPECT_EQ(r->jog.shaping.expo, 0.0);
  EXPECT_DOUBLE_EQ(r->jog.shaping.max_rad_s, 45.0 * kRadPerDeg);
  EXPECT_DOUBLE_EQ(r->jog.shaping.timeout_s, 0.15);

  r = load_text(std::string(kGood) + R"(jog:
  device: /dev/hidraw4
  joint_max_dps: [60, 45]
  joint_axes: [-rz, ry]
  gamepad:
    axes:
      - {report: 1, offset: 1, axis: rz, invert: true}
      - {report: 1, offset: 3, bits: 16, signed: true, axis: ry}
    buttons:
      - {report: 1, offset: 5, bit: 0, action: record}
      - {report: 1, offset: 5, bit: 1, action: delete}
)");
  ASSERT_TRUE(r) << r.error().what();
  const jog::JogShaping& s = r->jog.shaping;
  EXPECT_EQ(s.target, jog::JogTarget::kJoints);
  EXPECT_EQ(s.joint_count, 2u);
  EXPECT_DOUBLE_EQ(s.joint_max_rad_s[1], 45.0 * kRadPerDeg);
  EXPECT_EQ(s.joints[0].channel, jog::JogChannel::kRz);
  EXPECT_TRUE(s.joints[0].invert);
  EXPECT_EQ(s.joints[1].channel, jog::JogChannel::kRy);
  EXPECT_FALSE(s.joints[1].invert);
  ASSERT_TRUE(r->jog.gamepad);
  const auto& pad = *r->jog.gamepad;
  ASSERT_EQ(pad.axes.size(), 2u);
  EXPECT_EQ(pad.axes[0].bits, 8);
  EXPECT_EQ(pad.axes[0].raw_max, 255);  // the defaults of an unsigned byte
  EXPECT_TRUE(pad.axes[0].invert);
  EXPECT_EQ(pad.axes[1].raw_min, -32768);  // and of a signed 16-bit one
  EXPECT_EQ(pad.axes[1].raw_max, 32767);
  EXPECT_EQ(pad.buttons[1].action, jog::JogAction::kDeleteLast);
}

TEST(JogSection, BadRowsNameLineColumnAndField) {
  const std::string s = std::string(kGood) + "jog:\n";
  EXPECT_EQ(error_of(s + "  deadband: 1\n"), "8:13: jog.deadband: must be in [0, 1) (a fraction of full deflection)");
  EXPECT_EQ(error_of(s + "  expo: -0.1\n"), "8:9: jog.expo: must be in [0, 1] (0 linear, 1 cubic)");
  EXPECT_EQ(error_of(s + "  timeout_ms: 0\n"), "8:15: jog.timeout_ms: must be in 10..10000 ms");
  EXPECT_EQ(error_of(s + "  max_dps: 0\n"), "8:12: jog.max_dps: must be in (0, 3600] deg/s");
  EXPECT_EQ(error_of(s + "  device: spacemouse\n"),
            "8:11: jog.device: 'spacemouse' is not a device: give VVVV:PPPP (hexadecimal vendor:product, e.g. "
            "256f:c62e) or a path such as /dev/hidraw0");
  EXPECT_EQ(error_of(s + "  colour: red\n"), "8:3: jog.colour: unknown field");
  EXPECT_EQ(error_of(s + "  max_dps: 30\n  joint_max_dps: [10, 10]\n"),
            "9:18: jog.joint_max_dps: give max_dps (world frame) or joint_max_dps (per joint), not both");
  EXPECT_EQ(error_of(s + "  joint_max_dps: [10]\n"),
            "8:18: jog.joint_max_dps: expected a list of 2 numbers, found a list of 1");
  EXPECT_EQ(error_of(s + "  joint_max_dps: [10, 95]\n"),
            "8:23: jog.joint_max_dps[1]: must be positive and at most axes[1].max_vel_dps");
  EXPECT_EQ(
      error_of(s + "  joint_max_dps: [10, 10]\n  joint_axes: [rz, yaw]\n"),
      "9:20: jog.joint_axes[1]: unknown channel 'yaw' (known: tx, ty, tz, rx, ry, rz, each with an optional '-')");
  EXPECT_EQ(error_of(s + "  joint_axes: [rz, rx]\n"),
            "8:15: jog.joint_axes: joint_axes goes with joint_max_dps (jogging joints)");
  const std::string pad = s + "  device: 045e:028e\n  gamepad:\n    axes:\n";
  EXPECT_EQ(error_of(s + "  gamepad: {axes: [{axis: rz}]}\n"),
            "8:12: jog.gamepad: a gamepad mapping needs jog.device (VVVV:PPPP or a path)");
  EXPECT_EQ(error_of(pad + "      - {offset: 1, axis: yaw}\n"),
            "11:27: jog.gamepad.axes[0].axis: unknown channel 'yaw' (known: tx, ty, tz, rx, ry, rz)");
  EXPECT_EQ(error_of(pad + "      - {offset: 1, bits: 12, axis: rz}\n"),
            "11:27: jog.gamepad.axes[0].bits: must be 8 or 16");
  EXPECT_EQ(error_of(pad + "      - {offset: 1, max: 300, axis: rz}\n"),
            "11:26: jog.gamepad.axes[0].max: must be in 0..255 for an unsigned 8-bit value");
  EXPECT_EQ(error_of(pad + "      - {offset: 64, axis: rz}\n"), "11:18: jog.gamepad.axes[0].offset: must be in 0..63");
  EXPECT_EQ(error_of(pad + "      - {offset: 63, bits: 16, axis: rz}\n"),
            "11:18: jog.gamepad.axes[0].offset: must leave the value inside a 64-byte report");
  EXPECT_EQ(error_of(pad + "      - {axis: rz}\n    buttons:\n      - {bit: 8, action: record}\n"),
            "13:15: jog.gamepad.buttons[0].bit: must be in 0..7");
  EXPECT_EQ(
      error_of(pad + "      - {axis: rz}\n    buttons:\n      - {bit: 1, action: jump}\n"),
      "13:26: jog.gamepad.buttons[0].action: unknown action 'jump' (known: record, delete, faster, slower, stop)");
  EXPECT_EQ(error_of(s + "  device: 045e:028e\n  gamepad: {axes: []}\n"),
            "9:19: jog.gamepad.axes: expected a list of at least one axis");
}

}  // namespace
}  // namespace qservo::host
