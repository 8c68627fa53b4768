#include "probe_command.hpp"

#include <time.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "qservo/base/units.hpp"
#include "qservo/cli/exit_codes.hpp"
#include "qservo/config/device_file.hpp"
#include "qservo/devices/make_device.hpp"
#include "qservo/drivers/cia402_device.hpp"
#include "qservo/drivers/mavlink_gimbal_device.hpp"
#include "qservo/drivers/pelco_d_device.hpp"
#include "qservo/drivers/simplebgc_device.hpp"
#include "qservo/protocol/register_codec.hpp"

namespace qservo::app {
namespace {

using Clock = std::chrono::steady_clock;

std::string where(const TransportSpec& t, bool per_axis_units) {
  if (per_axis_units) {
    // CiA 402: a unit id per axis, listed with each drive.
    if (t.kind == TransportKind::kModbusTcp) return "modbus_tcp " + t.host + ":" + std::to_string(t.port);
    return "modbus_rtu " + t.device + " " + std::to_string(t.baud) + " " + std::to_string(t.data_bits) +
           std::string(1, t.parity) + std::to_string(t.stop_bits);
  }
  switch (t.kind) {
    case TransportKind::kModbusTcp:
      return "modbus_tcp " + t.host + ":" + std::to_string(t.port) + ", unit " + std::to_string(t.unit_id);
    case TransportKind::kModbusRtu:
      return "modbus_rtu " + t.device + " " + std::to_string(t.baud) + " " + std::to_string(t.data_bits) +
             std::string(1, t.parity) + std::to_string(t.stop_bits) + ", unit " + std::to_string(t.unit_id);
    case TransportKind::kSim: return "sim (in process)";
    case TransportKind::kSimpleBgc: return "simplebgc " + t.device + " " + std::to_string(t.baud) + " 8N1";
    case TransportKind::kMavlinkGimbal:
      if (t.udp) return "mavlink_gimbal udp " + t.host + ":" + std::to_string(t.port);
      return "mavlink_gimbal " + t.device + " " + std::to_string(t.baud) + " 8N1";
    case TransportKind::kPelcoD:
      return "pelco_d " + t.device + " " + std::to_string(t.baud) + " 8N1, address " + std::to_string(t.address);
  }
  return "unknown";
}

std::string status_words(std::uint16_t status) {
  static constexpr struct {
    StatusBit bit;
    const char* name;
  } kBits[] = {
      {StatusBit::kEnabled, "enabled"},  {StatusBit::kFault, "fault"},   {StatusBit::kWatchdog, "watchdog tripped"},
      {StatusBit::kAtLimit, "at limit"}, {StatusBit::kMoving, "moving"}, {StatusBit::kQuickStop, "quick stop"}};
  std::string out;
  for (const auto& b : kBits)
    if (status & bits(b.bit)) out += (out.empty() ? "" : ", ") + std::string(b.name);
  return out.empty() ? "none set (disabled, at rest)" : out;
}

// Why configure() failed, in the words the user acts on.
const char* reason(const Error& e, const LinkCounters& c) {
  if (e.kind == ErrorKind::kMismatch) return e.field == "axis_count" ? "wrong axis count" : "wrong map";
  if (e.kind == ErrorKind::kInvalid) return "refused";
  return c.count(LinkOutcome::kTimeout) > 0 ? "timeout" : "unreachable";
}

// A CiA 402 line: what each drive says about itself, read only (nothing is written, so the
// drives stay in whatever state they are in, and nothing enables).
int probe_cia402(const host::DeviceConfig& cfg, drivers::Cia402Device& dev) {
  auto reports = dev.probe();
  if (!reports) {
    std::cout << "probe failed: " << reports.error().what() << "\n";
    std::cerr << "qservo probe: " << reports.error().what() << "\n";
    return kExitRefused;
  }
  const cia402::CycleLayout& l = dev.layout();
  std::cout << "profile: cia402, mode csp; each cycle per drive: " << (l.fc23 ? "one FC23" : "FC16 + FC03")
            << " (write " << l.write.count << " registers at " << l.write.start << ", read " << l.read.count << " at "
            << l.read.start << ")\n";
  char line[256];
  for (std::size_t i = 0; i < reports->size(); ++i) {
    const drivers::Cia402DriveReport& r = (*reports)[i];
    std::snprintf(line, sizeof line,
                  "unit %u (%s): %s (statusword 0x%04x), mode %d%s, position %d counts = %.3f deg, error code "
                  "0x%04x%s\n",
                  static_cast<unsigned>(r.unit), cfg.model.axes[i].name.c_str(), cia402::to_string(r.state),
                  static_cast<unsigned>(r.statusword), static_cast<int>(r.mode_display),
                  r.mode_display == cia402::kModeCsp ? " (csp)" : "", r.position_counts, r.position_deg,
                  static_cast<unsigned>(r.error_code), r.error_code == 0 ? " (none)" : "");
    std::cout << line;
  }
  const LinkCounters c = dev.link_counters();
  std::cout << "link: " << c.count(LinkOutcome::kOk) << " ok, " << c.count(LinkOutcome::kTimeout) << " timeouts, "
            << c.count(LinkOutcome::kCrc) << " crc, " << c.count(LinkOutcome::kFraming) << " framing, "
            << c.count(LinkOutcome::kException) << " exceptions, " << c.count(LinkOutcome::kDisconnect)
            << " disconnects\n";
  return kExitOk;
}

// A Pelco-D head: its positions as the head counts them and as joints, read only (two queries;
// no position is sent, so the head does not move).
int probe_pelco_d(const host::DeviceConfig& cfg, drivers::PelcoDDevice& dev) {
  auto r = dev.probe();
  if (!r) {
    std::cout << "probe failed: unreachable: " << r.error().what() << "\n";
    std::cerr << "qservo probe: unreachable: " << r.error().what() << "\n";
    return kExitRefused;
  }
  const pelco_d::HeadSettings s = cfg.pelco_d.value_or(pelco_d::HeadSettings{});
  std::cout << "head: Pelco-D, address " << static_cast<unsigned>(r->address) << ", answering position queries\n";
  char line[256];
  std::snprintf(
      line, sizeof line, "pan (%s): head %.2f deg (wire %u; pan_positive %s, zero_pan_deg %.2f) = joint %.2f deg\n",
      cfg.model.axes[0].name.c_str(), pelco_d::from_hundredths(r->pan_hundredths),
      static_cast<unsigned>(r->pan_hundredths), pelco_d::to_string(s.pan_positive), s.zero_pan_deg, r->pan_joint_deg);
  std::cout << line;
  std::snprintf(line, sizeof line,
                "tilt (%s): head %.2f deg (wire %u; tilt_positive %s, zero_tilt_deg %.2f) = joint %.2f deg\n",
                cfg.model.axes[1].name.c_str(), pelco_d::from_hundredths(r->tilt_hundredths),
                static_cast<unsigned>(r->tilt_hundredths), pelco_d::to_string(s.tilt_positive), s.zero_tilt_deg,
                r->tilt_joint_deg);
  std::cout << line;
  // The check docs/devices/pelco_d.md walks through: turn the head by hand or with its keypad, probe
  // again, and compare the joint's change with qservo's directions.
  std::cout << "joints: pan + turns left (counter-clockwise seen from above), tilt + points down\n";
  std::snprintf(line, sizeof line, "wire limit: %.1f Hz at %u 8N1 (rate_hz %g)\n",
                std::floor(pelco_d::wire_limit_hz(cfg.transport.baud) * 10.0) / 10.0, cfg.transport.baud,
                cfg.model.rate_hz);
  std::cout << line;
  return kExitOk;
}

// A SimpleBGC controller: BOARD_INFO and one GET_ANGLES, the angles per controller axis and per
// joint through the file's mapping, so the signs can be checked by tilting the camera by hand.
// The motors are never switched on.
int probe_simplebgc(const host::DeviceConfig& cfg, drivers::SimpleBgcDevice& dev) {
  namespace sb = simplebgc;
  auto r = dev.probe();
  if (!r) {
    std::cout << "probe failed: unreachable: " << r.error().what() << "\n";
    std::cerr << "qservo probe: unreachable: " << r.error().what() << "\n";
    return kExitRefused;
  }
  std::array<char, 16> fw{}, board{};
  std::string flags;
  static constexpr struct {
    std::uint8_t bit;
    const char* name;
  } kFlags[] = {{sb::kStateDebugMode, "debug mode"},
                {sb::kStateFrameInverted, "frame inverted"},
                {sb::kStateInitStep1Done, "init step 1 done"},
                {sb::kStateInitStep2Done, "init step 2 done"},
                {sb::kStateStartupAutoRoutineDone, "startup auto routine done"}};
  for (const auto& f : kFlags)
    if (r->board.state_flags & f.bit) flags += (flags.empty() ? "" : ", ") + std::string(f.name);
  char line[256];
  std::snprintf(line, sizeof line, "controller: SimpleBGC board %s, firmware %s, state 0x%02x (%s), %s\n",
                sb::board_text(r->board.board_version, board), sb::firmware_text(r->board.firmware_version, fw),
                static_cast<unsigned>(r->board.state_flags), flags.empty() ? "none" : flags.c_str(),
                r->board.connection_flag ? "connected over USB" : "connected over a UART");
  std::cout << line;
  std::cout << "controller angles (IMU):";
  for (std::size_t c = 0; c < sb::kAxes; ++c) {
    std::snprintf(line, sizeof line, "%s %s %.3f deg", c ? "," : "", sb::to_string(static_cast<sb::Axis>(c)),
                  r->angles.axis[c].imu_angle * sb::kDegPerAngleUnit);
    std::cout << line;
  }
  std::cout << "\njoints (controller angle x sign):";
  const sb::Mapping& m = dev.mapping();
  for (std::size_t c = 0; c < sb::kAxes; ++c) {
    const std::size_t j = m.joint[c];
    std::snprintf(line, sizeof line, "%s %s %.3f deg (%s x %+d)", c ? "," : "", cfg.model.axes[j].name.c_str(),
                  r->joint_rad[j] * kDegPerRad, sb::to_string(static_cast<sb::Axis>(c)), m.sign[c]);
    std::cout << line;
  }
  std::cout << "\nmotors: not switched on by probe; qservo's convention: positive pitch points the camera down\n";
  const LinkCounters c = dev.link_counters();
  std::cout << "link: " << c.count(LinkOutcome::kOk) << " ok, " << c.count(LinkOutcome::kTimeout) << " timeouts, "
            << c.count(LinkOutcome::kCrc) << " crc, " << c.count(LinkOutcome::kException) << " errors, "
            << c.count(LinkOutcome::kDisconnect) << " disconnects\n";
  return kExitOk;
}

// A MAVLink gimbal: what GIMBAL_DEVICE_INFORMATION says and the current attitude as joints;
// nothing is sent that moves it (no SET_ATTITUDE).
int probe_mavlink(const host::DeviceConfig& cfg, drivers::MavlinkGimbalDevice& dev, DeviceTime t) {
  auto r = dev.probe(t);
  if (!r) {
    std::cout << "probe failed: " << reason(r.error(), dev.link_counters()) << ": " << r.error().what() << "\n";
    std::cerr << "qservo probe: " << reason(r.error(), dev.link_counters()) << ": " << r.error().what() << "\n";
    return kExitRefused;
  }
  const mavlink::GimbalDeviceInformation& i = r->info;
  auto version = [](std::uint32_t v) {
    char b[48];
    std::snprintf(b, sizeof b, "%u.%u.%u (dev %u)", v & 0xFF, (v >> 8) & 0xFF, (v >> 16) & 0xFF, v >> 24);
    return std::string(b);
  };
  std::cout << "gimbal: system " << static_cast<int>(r->sysid) << " component " << static_cast<int>(r->compid)
            << ", vendor \"" << mavlink::text(i.vendor_name) << "\", model \"" << mavlink::text(i.model_name)
            << "\", custom name \"" << mavlink::text(i.custom_name) << "\"\n";
  std::cout << "firmware " << version(i.firmware_version) << ", hardware " << version(i.hardware_version) << "\n";
  char caps[400];
  std::cout << "capabilities: " << mavlink::describe_caps(i.caps(), caps) << "\n";
  char line[256];
  auto range = [](float lo, float hi) {
    if (!std::isfinite(lo) || !std::isfinite(hi)) return std::string("unknown");
    char b[64];
    std::snprintf(b, sizeof b, "%.1f..%.1f deg", static_cast<double>(lo) * kDegPerRad,
                  static_cast<double>(hi) * kDegPerRad);
    return std::string(b);
  };
  std::cout << "limits (MAVLink: roll + right, pitch + up, yaw + right): roll " << range(i.roll_min, i.roll_max)
            << ", pitch " << range(i.pitch_min, i.pitch_max) << ", yaw " << range(i.yaw_min, i.yaw_max) << "\n";
  // Each joint as qservo sees it: the gimbal's limit through the joint's sign, beside the file's.
  const float lo[3] = {i.roll_min, i.pitch_min, i.yaw_min};
  const float hi[3] = {i.roll_max, i.pitch_max, i.yaw_max};
  for (std::size_t k = 0; k < cfg.model.axes.size(); ++k) {
    const AxisSpec& a = cfg.model.axes[k];
    const auto j = mavlink::joint_axis(a);
    if (!j) continue;
    const auto g = static_cast<std::size_t>(j->axis);
    const double l = static_cast<double>(lo[g]) / j->sign, h = static_cast<double>(hi[g]) / j->sign;
    const std::string file = a.continuous ? std::string("continuous")
                                          : (std::to_string(std::lround(a.min_rad * kDegPerRad)) + ".." +
                                             std::to_string(std::lround(a.max_rad * kDegPerRad)) + " deg");
    std::snprintf(line, sizeof line, "joint %s = gimbal %s (%s): gimbal %s as this joint, device file %s\n",
                  a.name.c_str(), mavlink::to_string(j->axis), j->sign > 0 ? "same sign" : "opposite sign",
                  range(static_cast<float>(std::min(l, h) + a.zero_offset_rad),
                        static_cast<float>(std::max(l, h) + a.zero_offset_rad))
                      .c_str(),
                  file.c_str());
    std::cout << line;
  }
  if (r->attitude_known) {
    std::cout << "attitude as joints:";
    for (std::size_t k = 0; k < cfg.model.axes.size(); ++k) {
      std::snprintf(line, sizeof line, "%s %s %.3f deg", k ? "," : "", cfg.model.axes[k].name.c_str(),
                    r->joints_rad[static_cast<Eigen::Index>(k)] * kDegPerRad);
      std::cout << line;
    }
    std::cout << "\n";
    const char* fault = mavlink::first_fault(r->failure_flags);
    std::snprintf(line, sizeof line, "failure flags: 0x%x (%s)%s\n", r->failure_flags, fault ? fault : "no failure",
                  (r->failure_flags & mavlink::error_flags::kAtLimit) ? ", at a limit" : "");
    std::cout << line;
  } else {
    std::cout << "attitude: no GIMBAL_DEVICE_ATTITUDE_STATUS came\n";
  }
  std::cout << "to check signs: move the camera up by hand (or with the gimbal's own app); the pitch joint "
               "must go negative\n";
  if (r->mismatch) {
    std::cout << "mismatch: " << r->mismatch->what() << "\n";
    std::cerr << "qservo probe: mismatch: " << r->mismatch->what() << "\n";
    return kExitRefused;
  }
  return kExitOk;
}

void sleep_until(Clock::time_point t) {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
  const timespec ts{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace

void ProbeCommand::add_to(CLI::App& app) {
  command = app.add_subcommand("probe", "Connect to a device and print what it reports (exit 0, or 1 with the reason)");
  command->add_option("--device", device_file, "device file (YAML)")->required();
  command->add_option("--exchanges", exchanges, "cyclic exchanges to time (default 20)")->check(CLI::Range(1, 100000));
}

int ProbeCommand::run() const {
  auto cfg = host::load_device_file(device_file);
  if (!cfg) {
    std::cerr << "qservo probe: " << cfg.error().what() << "\n";
    return kExitBadInput;
  }
  const Clock::time_point t0 = Clock::now();
  auto now = [&] { return std::chrono::duration_cast<DeviceTime>(Clock::now() - t0); };
  auto made = devices::make_device(*cfg, now());
  if (!made) {
    std::cerr << "qservo probe: " << cfg->path << ": " << made.error().what() << "\n";
    return kExitBadInput;
  }
  Device& dev = **made;
  std::cout << "device: " << (cfg->model.name.empty() ? cfg->path : cfg->model.name) << " ("
            << to_string(cfg->model.kinematics) << ", " << cfg->model.axes.size() << " axes) at "
            << where(cfg->transport, cfg->cia402.has_value()) << "\n";
  if (cfg->cia402) return probe_cia402(*cfg, dynamic_cast<drivers::Cia402Device&>(dev));
  if (cfg->transport.kind == TransportKind::kPelcoD)
    return probe_pelco_d(*cfg, dynamic_cast<drivers::PelcoDDevice&>(dev));
  if (cfg->transport.kind == TransportKind::kSimpleBgc)
    return probe_simplebgc(*cfg, dynamic_cast<drivers::SimpleBgcDevice&>(dev));
  if (cfg->transport.kind == TransportKind::kMavlinkGimbal)
    return probe_mavlink(*cfg, dynamic_cast<drivers::MavlinkGimbalDevice&>(dev), now());
  auto info = dev.configure(now(), DeviceSettings{});
  if (!info) {
    std::cout << "probe failed: " << reason(info.error(), dev.link_counters()) << ": " << info.error().what() << "\n";
    std::cerr << "qservo probe: " << reason(info.error(), dev.link_counters()) << ": " << info.error().what() << "\n";
    return kExitRefused;
  }
  std::cout << "map: " << cfg->registers.name << ", version " << info->map_version << ", " << info->axis_count
            << " axes\n";
  if (dev.activate(now()) != IoResult::kOk) {
    std::cerr << "qservo probe: lost the device right after configuring it\n";
    return kExitRefused;
  }

  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / cfg->model.rate_hz));
  DeviceCommand cmd;  // control = 0: the drive stays disabled while probed
  DeviceFeedback fb;
  bool have = false;
  std::vector<double> rt_ms;
  int answered = 0, missed = 0, lost = 0;
  Clock::time_point next = Clock::now();
  for (int i = 0; i < exchanges; ++i) {
    sleep_until(next);
    next += period;
    cmd.heartbeat = static_cast<std::uint16_t>(i + 1);
    if (have) cmd.position_rad = fb.position_rad;
    const Clock::time_point a = Clock::now();
    const IoResult r = dev.exchange(now(), cmd, fb);
    const Clock::time_point b = Clock::now();
    if (r == IoResult::kOk || r == IoResult::kHold) {
      ++answered;
      have = true;
      rt_ms.push_back(std::chrono::duration<double, std::milli>(b - a).count());
    } else if (r == IoResult::kMissed) {
      ++missed;
    } else {
      ++lost;
    }
  }
  const LinkCounters c = dev.link_counters();
  if (!have) {
    std::cout << "probe failed: no valid reply in " << exchanges << " exchanges (" << missed << " missed, " << lost
              << " lost)\n";
    std::cerr << "qservo probe: " << (c.count(LinkOutcome::kTimeout) > 0 ? "timeout" : "unreachable")
              << ": no valid reply in " << exchanges << " exchanges\n";
    return kExitRefused;
  }
  char line[160];
  std::snprintf(line, sizeof line, "status: 0x%04x: %s\n", fb.status, status_words(fb.status).c_str());
  std::cout << line;
  std::cout << "fault: " << static_cast<int>(fb.fault) << " (" << to_string(fb.fault) << ")\n";
  std::cout << "axis_count register: " << fb.axis_count << ", heartbeat echo: " << fb.heartbeat_echo << "\n";
  std::cout << "positions:";
  for (std::size_t i = 0; i < cfg->model.axes.size(); ++i) {
    std::snprintf(line, sizeof line, "%s %s %.3f deg", i ? "," : "", cfg->model.axes[i].name.c_str(),
                  fb.position_rad[i] * codec::kMdegPerRad / 1000.0);
    std::cout << line;
  }
  std::cout << "\n";
  std::sort(rt_ms.begin(), rt_ms.end());
  std::snprintf(
      line, sizeof line,
      "round trip over %d exchanges: min %.3f ms, median %.3f ms, max %.3f ms; %d answered, %d missed, %d lost\n",
      exchanges, rt_ms.front(), rt_ms[rt_ms.size() / 2], rt_ms.back(), answered, missed, lost);
  std::cout << line;
  std::cout << "link: " << c.count(LinkOutcome::kOk) << " ok, " << c.count(LinkOutcome::kTimeout) << " timeouts, "
            << c.count(LinkOutcome::kCrc) << " crc, " << c.count(LinkOutcome::kFraming) << " framing, "
            << c.count(LinkOutcome::kException) << " exceptions, " << c.count(LinkOutcome::kStaleEcho) << " stale, "
            << c.count(LinkOutcome::kDisconnect) << " disconnects\n";
  return kExitOk;
}

}  // namespace qservo::app
