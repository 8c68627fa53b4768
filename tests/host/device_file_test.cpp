#include "qservo/config/device_file.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <optional>

#include "qservo/base/units.hpp"
#include "qservo/protocol/register_codec.hpp"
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
            "7:19: transport.kind: unknown transport 'carrier_pigeon' (known: modbus_tcp, modbus_rtu, simplebgc, "
            "mavlink_gimbal, pelco_d, sim)");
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

// ---- CiA 402 drives (`registers: {profile: cia402}`), one per axis ----

// Three drives at the objects' own indices (the ObjectMap defaults). Without a velocity offset
// and with the read objects apart, each cycle is FC16 then FC03: 18 Hz on this line.
const char* kCia402 = R"(kinematics: wrist3
axes:
  - {name: a1, axis: [1, 0, 0], min_deg: -170, max_deg: 170, max_vel_dps: 120, max_acc_dps2: 400, unit_id: 1, counts_per_deg: 364.0888889}
  - {name: a2, axis: [0, 1, 0], min_deg: -100, max_deg: 100, max_vel_dps: 90, max_acc_dps2: 300, unit_id: 2, counts_per_deg: -1000}
  - {name: a3, axis: [1, 0, 0], min_deg: -170, max_deg: 170, max_vel_dps: 120, max_acc_dps2: 400, unit_id: 3, counts_per_deg: 364.0888889, velocity_counts_per_dps: 10}
rate_hz: 10
transport: {kind: modbus_rtu, device: /dev/ttyUSB0, baud: 115200}
registers:
  profile: cia402
)";

// The text with its first `from` replaced by `to`.
std::string with(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

TEST(Cia402Profile, ShippedExamplesLoadAndTheRtuRateLeavesMargin) {
  const auto rtu = load_device_file(std::string(QSERVO_CONFIG_DIR) + "/devices/wrist3_cia402.yaml");
  ASSERT_TRUE(rtu) << rtu.error().what();
  ASSERT_TRUE(rtu->cia402);
  const cia402::Profile& p = *rtu->cia402;
  ASSERT_EQ(p.drives.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(p.drives[i].unit_id, i + 1);
    EXPECT_NEAR(p.drives[i].counts_per_deg, 131072.0 / 360.0, 1e-6);  // a 17-bit encoder on the joint
    EXPECT_DOUBLE_EQ(p.drives[i].velocity_counts_per_dps, p.drives[i].counts_per_deg);
  }
  EXPECT_EQ(rtu->transport.kind, TransportKind::kModbusRtu);
  ASSERT_TRUE(p.objects.velocity_offset);
  // The process image makes each cycle one FC23 per drive, and the file's rate stays at or
  // below 90% of what the line carries (room for a retry).
  const auto cycle = cia402::layout(p, 3);
  ASSERT_TRUE(cycle) << cycle.error().what();
  EXPECT_TRUE(cycle->fc23);
  EXPECT_EQ(cycle->write.count, 4);
  EXPECT_EQ(cycle->read.count, 5);
  const double limit = cia402::wire_limit_hz(*cycle, 3, codec::char_format(rtu->transport));
  EXPECT_LE(rtu->model.rate_hz, 0.9 * limit) << limit;

  const auto tcp = load_device_file(std::string(QSERVO_CONFIG_DIR) + "/devices/wrist3_cia402_tcp.yaml");
  ASSERT_TRUE(tcp) << tcp.error().what();
  ASSERT_TRUE(tcp->cia402);
  EXPECT_EQ(tcp->transport.kind, TransportKind::kModbusTcp);
  EXPECT_EQ(tcp->model.rate_hz, 250.0);
  EXPECT_EQ(tcp->cia402->objects.statusword, p.objects.statusword);
  EXPECT_EQ(tcp->cia402->drives.size(), 3u);
}

TEST(Cia402Profile, DefaultsAreTheObjectIndicesCspAndCountsPerSecond) {
  const auto r = load_text(kCia402);
  ASSERT_TRUE(r) << r.error().what();
  ASSERT_TRUE(r->cia402);
  const cia402::Profile& p = *r->cia402;
  const cia402::ObjectMap d;
  EXPECT_EQ(p.objects.controlword, d.controlword);
  EXPECT_EQ(p.objects.statusword, cia402::kStatuswordIndex);
  EXPECT_EQ(p.objects.error_code, d.error_code);
  EXPECT_EQ(p.objects.modes_of_operation, d.modes_of_operation);
  EXPECT_EQ(p.objects.modes_of_operation_display, d.modes_of_operation_display);
  EXPECT_EQ(p.objects.position_actual, d.position_actual);
  EXPECT_EQ(p.objects.velocity_actual, d.velocity_actual);
  EXPECT_EQ(p.objects.target_position, cia402::kTargetPositionIndex);
  EXPECT_FALSE(p.objects.velocity_offset);
  EXPECT_FALSE(p.objects.interpolation_period);
  EXPECT_EQ(p.word_order, WordOrder::kHighFirst);
  EXPECT_TRUE(p.fc23);
  EXPECT_EQ(p.state_timeout, std::chrono::milliseconds(500));
  ASSERT_EQ(p.drives.size(), 3u);
  EXPECT_EQ(p.drives[1].unit_id, 2);
  EXPECT_DOUBLE_EQ(p.drives[1].counts_per_deg, -1000.0);
  EXPECT_DOUBLE_EQ(p.drives[1].velocity_counts_per_dps, -1000.0);  // counts/s, reversed alike
  EXPECT_DOUBLE_EQ(p.drives[2].velocity_counts_per_dps, 10.0);
  // Every field given, and `mode: csp` spelled out.
  const auto g = load_text(std::string(kCia402) +
                           "  mode: csp\n  word_order: low_first\n  fc23: false\n  state_timeout_ms: 2000\n"
                           "  objects: {controlword: 100, statusword: 101, error_code: 102, modes_of_operation: 103,\n"
                           "            modes_of_operation_display: 104, position_actual: 105, velocity_actual: 107,\n"
                           "            target_position: 110, velocity_offset: 112, interpolation_period: 114}\n");
  ASSERT_TRUE(g) << g.error().what();
  const cia402::Profile& q = *g->cia402;
  EXPECT_EQ(q.word_order, WordOrder::kLowFirst);
  EXPECT_FALSE(q.fc23);
  EXPECT_EQ(q.state_timeout, std::chrono::milliseconds(2000));
  EXPECT_EQ(q.objects.controlword, 100);
  EXPECT_EQ(q.objects.modes_of_operation_display, 104);
  EXPECT_EQ(q.objects.velocity_actual, std::optional<std::uint16_t>(107));
  EXPECT_EQ(q.objects.velocity_offset, std::optional<std::uint16_t>(112));
  EXPECT_EQ(q.objects.interpolation_period, std::optional<std::uint16_t>(114));
  // The generic map, by name: no profile, the inline map as before.
  const auto generic = load_text(std::string(kGood) + "registers: {profile: generic, status: 50}\n");
  ASSERT_TRUE(generic) << generic.error().what();
  EXPECT_FALSE(generic->cia402);
  EXPECT_EQ(generic->registers.status, 50);
  EXPECT_FALSE(load_text(kGood)->cia402);
}

TEST(Cia402Profile, BadRowsNameLineColumnAndField) {
  const std::string s = kCia402;
  EXPECT_EQ(error_of(s), "(no error)");
  // The drives' rows: ids and scales, checked by cia402::layout and pointed at the axis's value.
  EXPECT_EQ(error_of(with(s, "unit_id: 3", "unit_id: 1")),
            "5:108: axes[2].unit_id: unit id 1 is also axes[0]'s: every drive on the line needs its own");
  EXPECT_EQ(error_of(with(s, "unit_id: 2, ", "")), "4:5: axes[1].unit_id: required field is missing");
  EXPECT_EQ(error_of(with(s, "unit_id: 2", "unit_id: 0")), "4:107: axes[1].unit_id: must be 1..247");
  EXPECT_EQ(error_of(with(s, "unit_id: 2", "unit_id: 300")), "4:107: axes[1].unit_id: must be 1..247");
  EXPECT_EQ(error_of(with(s, "unit_id: 2", "unit_id: 0x2")).substr(0, 54),
            "4:107: axes[1].unit_id: expected a number, found '0x2'");
  EXPECT_EQ(error_of(with(s, "counts_per_deg: -1000", "counts_per_deg: 0")),
            "4:126: axes[1].counts_per_deg: must be finite, non-zero and at most 1e7 in size (negative reverses)");
  EXPECT_EQ(error_of(with(s, "counts_per_deg: -1000", "counts_per_deg: .nan")),
            "4:126: axes[1].counts_per_deg: must be a finite number, found '.nan'");
  EXPECT_EQ(error_of(with(s, ", counts_per_deg: -1000", "")), "4:5: axes[1].counts_per_deg: required field is missing");
  EXPECT_EQ(error_of(with(s, "velocity_counts_per_dps: 10", "velocity_counts_per_dps: 0")),
            "5:165: axes[2].velocity_counts_per_dps: must be finite, non-zero and at most 1e7 in size");
  // The object map: its own range, then layout's findings at the object they name.
  EXPECT_EQ(error_of(s + "  objects: {velocity_offset: 24702}\n"),
            "10:30: registers.objects.velocity_offset: must be next to target_position (register 24696 or 24700): the "
            "cycle writes them in one request; leave it out for no velocity feedforward");
  EXPECT_EQ(error_of(s + "  objects: {velocity_offset: 24700}\n"), "(no error)");
  EXPECT_EQ(error_of(s + "  objects: {statusword: 24640}\n"),
            "10:25: registers.objects.statusword: register 24640 overlaps controlword (24640)");
  EXPECT_EQ(error_of(s + "  objects: {position_actual: 24641}\n"),
            "10:30: registers.objects.position_actual: register 24641..24642 overlaps statusword (24641)");
  EXPECT_EQ(error_of(s + "  objects: {statusword: 65535, position_actual: 65535}\n"),
            "10:49: registers.objects.position_actual: runs past register 65535");
  EXPECT_EQ(error_of(s + "  objects: {target_position: 70000}\n"),
            "10:30: registers.objects.target_position: must be in 0..65535");
  EXPECT_EQ(error_of(s + "  objects: {torque_actual: 24695}\n"),
            "10:13: registers.objects.torque_actual: unknown field");
  EXPECT_EQ(error_of(s + "  objects: 24640\n"),
            "10:12: registers.objects: expected a mapping of fields, found '24640'");
  // The profile's own fields.
  EXPECT_EQ(error_of(s + "  mode: pp\n"),
            "10:9: registers.mode: unknown mode 'pp' (known: csp, cyclic synchronous position; the only one qservo "
            "drives)");
  EXPECT_EQ(error_of(s + "  word_order: middle\n"), "10:15: registers.word_order: must be high_first or low_first");
  EXPECT_EQ(error_of(s + "  state_timeout_ms: 0\n"), "10:21: registers.state_timeout_ms: must be 1..10000 ms");
  EXPECT_EQ(error_of(s + "  heartbeat: 1\n"), "10:3: registers.heartbeat: unknown field");
  EXPECT_EQ(error_of(with(s, "profile: cia402", "profile: cia401")),
            "9:12: registers.profile: unknown profile 'cia401' (known: generic, cia402)");
  // The transport: Modbus only, and no line-wide unit id.
  EXPECT_EQ(error_of(with(s, "baud: 115200}", "baud: 115200, unit_id: 1}")),
            "7:76: transport.unit_id: each axis has its own unit_id with the cia402 profile");
  EXPECT_EQ(error_of(with(s, "{kind: modbus_rtu, device: /dev/ttyUSB0, baud: 115200}", "{kind: sim}")),
            "7:19: transport.kind: the cia402 profile needs a Modbus transport (modbus_tcp or modbus_rtu), not sim");
  EXPECT_EQ(error_of(with(s, "transport: {kind: modbus_rtu, device: /dev/ttyUSB0, baud: 115200}\n", "")),
            "8:12: registers.profile: the cia402 profile needs a Modbus transport: add transport: {kind: modbus_rtu, "
            "...} or {kind: modbus_tcp, ...}");
  // The generic map has no per-axis drives.
  EXPECT_EQ(error_of(with(kGood, "max_acc_dps2: 300}", "max_acc_dps2: 300, unit_id: 2}")),
            "5:110: axes[1].unit_id: unit_id belongs to registers: {profile: cia402}; the generic map has one unit id "
            "in transport");
  EXPECT_EQ(error_of(with(kGood, "max_acc_dps2: 300}", "max_acc_dps2: 300, counts_per_deg: 2}")),
            "5:117: axes[1].counts_per_deg: counts_per_deg belongs to registers: {profile: cia402}; the generic map "
            "scales with registers.position_units_per_deg and velocity_units_per_dps");
  // The wire: with the read objects contiguous and the offset next to the target, one FC23
  // per drive (21 bytes out, 15 back); at the objects' own indices, FC16 + FC03.
  const std::string image = s +
                            "  objects: {statusword: 8193, position_actual: 8194, velocity_actual: 8196,\n"
                            "            target_position: 8208, velocity_offset: 8210}\n";
  EXPECT_EQ(error_of(with(image, "rate_hz: 10", "rate_hz: 50")), "(no error)");
  EXPECT_EQ(error_of(with(image, "rate_hz: 10", "rate_hz: 51")),
            "6:10: rate_hz: 51 Hz is above the wire limit of 50.3 Hz (3 CiA 402 drives on one line at 115200 8N1, "
            "each cycle one FC23 per drive: 21 bytes out, 15 back, 6.63 ms with the gaps)");
  EXPECT_EQ(error_of(with(s, "rate_hz: 10", "rate_hz: 20")),
            "6:10: rate_hz: 20 Hz is above the wire limit of 18.7 Hz (3 CiA 402 drives on one line at 115200 8N1, "
            "each cycle FC16 + FC03 per drive: 21 bytes out, 103 back, 17.76 ms with the gaps)");
  // TCP carries any rate the loop runs.
  EXPECT_EQ(
      error_of(with(with(s, "rate_hz: 10", "rate_hz: 1000"), "{kind: modbus_rtu, device: /dev/ttyUSB0, baud: 115200}",
                    "{kind: modbus_tcp, host: 10.0.0.2, port: 502}")),
      "(no error)");
}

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
