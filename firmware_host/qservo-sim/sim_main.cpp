// qservo-sim: the simulated servo device on a real wire (docs/guide/simulator.md). Serves the device
// file's register map, or with `registers: {profile: cia402}` a line of CiA 402 drives (one
// unit per axis), over Modbus TCP (--listen) or Modbus RTU on a pseudo-terminal (--pty) until
// SIGINT or SIGTERM, with optional fault injection. A device file of a byte protocol
// (simplebgc, pelco_d, mavlink_gimbal) is served by its simulated device (byte_devices.hpp) on
// a pseudo-terminal (--pty) or, MAVLink over UDP, on udp:HOST:PORT (--listen). Exit codes: 0
// after a signal, 1 when the endpoint cannot be opened, 2 for bad input.
#include <arpa/inet.h>
#include <signal.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cmath>
#include <iostream>
#include <optional>
#include <string>

#include "byte_devices.hpp"
#include "qservo/cli/exit_codes.hpp"
#include "qservo/cli/number_option.hpp"
#include "qservo/cli/process.hpp"
#include "qservo/config/device_file.hpp"
#include "qservo/sim/byte_server.hpp"
#include "qservo/sim/modbus_server.hpp"

namespace {

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");
extern "C" void on_signal(int) { g_stop.store(true); }

int bad_input(const std::string& message) {
  std::cerr << "qservo-sim: " << message << "\n";
  return qservo::app::kExitBadInput;
}

// "tcp:HOST:PORT" or "tcp:PORT" (HOST defaults to loopback). HOST is a numeric IPv4 address,
// because libmodbus binds with inet_addr and would turn a name into INADDR_NONE. The same for
// "udp:" with scheme "udp".
std::optional<std::string> parse_listen(const std::string& text, std::string& host, std::uint16_t& port,
                                        const std::string& scheme = "tcp") {
  if (text.rfind(scheme + ":", 0) != 0) return "--listen: expected " + scheme + ":HOST:PORT, got '" + text + "'";
  std::string rest = text.substr(scheme.size() + 1);
  const std::size_t colon = rest.rfind(':');
  std::string port_text = rest;
  if (colon != std::string::npos) {
    host = rest.substr(0, colon);
    port_text = rest.substr(colon + 1);
  }
  if (host.empty() || host == "localhost") host = "127.0.0.1";
  in_addr addr{};
  if (inet_pton(AF_INET, host.c_str(), &addr) != 1)
    return "--listen: HOST must be a numeric IPv4 address, got '" + host + "'";
  if (port_text.empty() || port_text.find_first_not_of("0123456789") != std::string::npos || port_text.size() > 5 ||
      std::stoul(port_text) > 65535)
    return "--listen: PORT must be 0..65535 (0 picks a free port), got '" + port_text + "'";
  port = static_cast<std::uint16_t>(std::stoul(port_text));
  return std::nullopt;
}

std::optional<qservo::DeviceTime> seconds_option(const std::optional<double>& s) {
  if (!s) return std::nullopt;
  return std::chrono::duration_cast<qservo::DeviceTime>(std::chrono::duration<double>(*s));
}

// The fault flags, shared by both servers.
struct FaultFlags {
  double drop_pct = 0.0;
  double delay_ms = 0.0;
  double corrupt_pct = 0.0;
  std::optional<double> close_at;
  std::optional<double> stop_at;
  std::optional<double> fault_at;
  std::optional<double> freeze_at;
  std::uint64_t seed = 1;
};

// Fills `plan` from the flags (fault_unit stays as it is); the message names the flag.
std::optional<std::string> fill_faults(const FaultFlags& f, qservo::sim::FaultPlan& plan) {
  if (!std::isfinite(f.delay_ms) || f.delay_ms < 0 || f.delay_ms > 10000) return "--delay-replies: must be 0..10000 ms";
  plan.drop_reply_percent = f.drop_pct;
  plan.corrupt_crc_percent = f.corrupt_pct;
  plan.reply_delay = std::chrono::microseconds(static_cast<long long>(std::llround(f.delay_ms * 1000.0)));
  for (const auto* s : {&f.close_at, &f.stop_at, &f.fault_at, &f.freeze_at})
    if (*s && (!std::isfinite(**s) || **s < 0 || **s > 1e6)) return "fault times must be 0..1e6 seconds";
  plan.close_at = seconds_option(f.close_at);
  plan.stop_answering_at = seconds_option(f.stop_at);
  plan.drive_fault_at = seconds_option(f.fault_at);
  plan.freeze_feedback_at = seconds_option(f.freeze_at);
  plan.seed = f.seed;
  if (auto checked = qservo::sim::validate(plan); !checked) {
    const qservo::Error& e = checked.error();
    const std::string flag = e.field == "drop_reply_percent"    ? "--drop-replies"
                             : e.field == "corrupt_crc_percent" ? "--corrupt-crc"
                                                                : e.field;
    return flag + ": " + e.message;
  }
  return std::nullopt;
}

void on_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

// What the command line says about the wire of a byte protocol.
struct ByteFlags {
  std::string listen;
  std::string link;
  std::optional<std::uint32_t> baud;
  bool no_wire_timing = false;
  bool unit_id = false;
  bool fault_unit = false;
  bool verbose = false;
};

// Serves a byte protocol's device file (simplebgc, pelco_d, mavlink_gimbal) with ByteServer.
int serve_bytes(const qservo::host::DeviceConfig& cfg, const ByteFlags& flags, const FaultFlags& fault_flags) {
  const qservo::TransportSpec& t = cfg.transport;
  const std::string kind = qservo::to_string(t.kind);
  if (flags.unit_id) return bad_input("--unit-id: " + kind + " has no Modbus unit (the device file's transport says)");
  if (flags.fault_unit) return bad_input("--fault-unit: needs a CiA 402 device (registers: {profile: cia402})");
  const auto make = qservo::simapp::byte_maker(t.kind);
  if (make == nullptr) return bad_input("this build has no simulated device for transport kind '" + kind + "'");
  qservo::sim::ByteServerOptions opt;
  const bool over_udp = !qservo::is_serial(t);
  if (over_udp) {
    if (flags.listen.empty() || !flags.link.empty())
      return bad_input("the device file's " + kind + " is reached over UDP: give --listen udp:HOST:PORT");
    opt.wire = qservo::sim::ByteWire::kUdp;
    if (auto err = parse_listen(flags.listen, opt.host, opt.port, "udp")) return bad_input(*err);
  } else {
    if (flags.link.empty() || !flags.listen.empty())
      return bad_input("the device file's " + kind + " is on a serial line: give --pty LINK");
    opt.wire = qservo::sim::ByteWire::kPty;
    opt.link = flags.link;
  }
  opt.baud = t.baud;
  if (flags.baud) {
    if (!qservo::is_standard_baud(*flags.baud))
      return bad_input("--baud: " + std::to_string(*flags.baud) + " is not a standard serial rate");
    opt.baud = *flags.baud;
  }
  opt.wire_timing = !flags.no_wire_timing;
  if (auto err = fill_faults(fault_flags, opt.faults)) return bad_input(*err);

  qservo::app::log_to_stderr("qservo-sim", flags.verbose ? spdlog::level::debug : spdlog::level::info,
                             "[%H:%M:%S.%e] [%^%l%$] %v");
  auto device = make(cfg, opt.faults);
  if (!device) return bad_input(device.error().what());
  const std::string describe = (*device)->describe();
  auto server = qservo::sim::ByteServer::create(std::move(*device), opt);
  if (!server) {
    std::cerr << "qservo-sim: " << server.error().what() << "\n";
    return qservo::app::kExitRefused;
  }
  on_signals();
  const qservo::DeviceModel& model = cfg.model;
  std::cout << "qservo-sim: " << (model.name.empty() ? "device" : model.name) << " ("
            << qservo::to_string(model.kinematics) << ", " << model.axes.size() << " axes, " << kind << ": " << describe
            << ")\n";
  // The line scripts parse: "listening on pty:LINK (/dev/pts/N), ..." or "listening on
  // udp:HOST:PORT, ...".
  std::cout << "qservo-sim: listening on " << (*server)->endpoint();
  if (opt.wire == qservo::sim::ByteWire::kPty)
    std::cout << " (" << (*server)->pty_name() << "), " << kind << ", " << opt.baud << " 8N1, wire timing "
              << (opt.wire_timing ? "on" : "off");
  else
    std::cout << ", " << kind;
  std::cout << std::endl;
  (*server)->serve(g_stop);
  spdlog::info("stopping");
  return qservo::app::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"qservo-sim: a simulated servo device serving its register map over Modbus TCP or RTU"};
  std::string device_file;
  std::string listen;
  std::string link;
  std::optional<int> unit_id;
  std::optional<std::uint32_t> baud;
  bool no_wire_timing = false;
  double drop_pct = 0.0;
  double delay_ms = 0.0;
  double corrupt_pct = 0.0;
  std::optional<double> close_at;
  std::optional<double> stop_at;
  std::optional<double> fault_at;
  std::optional<double> freeze_at;
  std::optional<int> fault_unit;
  std::uint64_t seed = 1;
  bool verbose = false;

  app.add_option("--device", device_file, "device file (YAML)")->required();
  auto* listen_opt = app.add_option("--listen", listen,
                                    "serve Modbus TCP on tcp:HOST:PORT, or MAVLink over UDP on udp:HOST:PORT (HOST "
                                    "127.0.0.1 by default; PORT 0 picks one)");
  auto* pty_opt = app.add_option(
      "--pty", link, "serve Modbus RTU (or a serial byte protocol) on a new pseudo-terminal, symlinked at LINK");
  listen_opt->excludes(pty_opt);
  app.add_option("--unit-id", unit_id, "Modbus unit id, 1..247 (default: the device file's, else 1)")
      ->check(qservo::app::decimal_number());
  app.add_option("--baud", baud, "pty: baud rate for wire timing (default: the device file's, else 115200)")
      ->check(qservo::app::decimal_number());
  app.add_flag("--no-wire-timing", no_wire_timing, "pty: answer at once instead of at the speed of the line");
  app.add_option("--drop-replies", drop_pct, "fault: withhold this percentage of replies (requests still execute) [%]")
      ->check(qservo::app::decimal_number());
  app.add_option("--delay-replies", delay_ms, "fault: send every reply this much later [ms]")
      ->check(qservo::app::decimal_number());
  app.add_option("--corrupt-crc", corrupt_pct,
                 "fault: break the CRC (byte protocols: the checksum) of this percentage of RTU replies [%]")
      ->check(qservo::app::decimal_number());
  app.add_option("--close-at", close_at, "fault: drop the connection once at this time [s after start]")
      ->check(qservo::app::decimal_number());
  app.add_option("--stop-answering-at", stop_at, "fault: ignore every request from this time on [s after start]")
      ->check(qservo::app::decimal_number());
  app.add_option("--drive-fault-at", fault_at, "fault: latch drive fault 4 at this time [s after start]")
      ->check(qservo::app::decimal_number());
  app.add_option("--fault-unit", fault_unit,
                 "fault: the CiA 402 drive (unit id) --drive-fault-at hits (default: every drive)")
      ->check(qservo::app::decimal_number());
  app.add_option("--freeze-feedback-at", freeze_at,
                 "fault: stop updating positions and velocities from this time [s after start]")
      ->check(qservo::app::decimal_number());
  app.add_option("--seed", seed, "seed of the drop and corruption dice (default 1)")
      ->check(qservo::app::decimal_number());
  app.add_flag("-v,--verbose", verbose, "log every exception reply and discarded frame");

  if (const auto done = qservo::app::parse_command_line(app, argc, argv)) return *done;

  auto cfg = qservo::host::load_device_file(device_file);
  if (!cfg) return bad_input(cfg.error().what());
  const qservo::DeviceModel& model = cfg->model;
  const FaultFlags fault_flags{drop_pct, delay_ms, corrupt_pct, close_at, stop_at, fault_at, freeze_at, seed};
  if (qservo::simapp::is_byte_protocol(cfg->transport.kind))
    return serve_bytes(
        *cfg, ByteFlags{listen, link, baud, no_wire_timing, unit_id.has_value(), fault_unit.has_value(), verbose},
        fault_flags);

  qservo::sim::ServerOptions opt;
  if (listen.empty() == link.empty()) return bad_input("give exactly one of --listen tcp:HOST:PORT or --pty LINK");
  if (!listen.empty()) {
    opt.wire = qservo::sim::Wire::kTcp;
    if (auto err = parse_listen(listen, opt.host, opt.port)) return bad_input(*err);
  } else {
    opt.wire = qservo::sim::Wire::kPty;
    opt.link = link;
  }
  const qservo::TransportSpec& t = cfg->transport;
  opt.registers = cfg->registers;
  opt.cia402 = cfg->cia402;
  opt.unit_id = t.unit_id;
  if (opt.cia402 && unit_id)
    return bad_input("--unit-id: a CiA 402 line has one unit per axis (axes[i].unit_id in the device file)");
  if (fault_unit) {
    if (!opt.cia402) return bad_input("--fault-unit: needs a CiA 402 device (registers: {profile: cia402})");
    if (!fault_at) return bad_input("--fault-unit: needs --drive-fault-at (the time of the fault it places)");
    bool known = false;
    for (const auto& d : opt.cia402->drives) known = known || d.unit_id == *fault_unit;
    if (!known)
      return bad_input("--fault-unit: " + std::to_string(*fault_unit) + " is not a unit id of the device file");
    opt.faults.fault_unit = static_cast<std::uint8_t>(*fault_unit);
  }
  if (unit_id) {
    if (*unit_id < 1 || *unit_id > 247) return bad_input("--unit-id: must be 1..247, got " + std::to_string(*unit_id));
    opt.unit_id = static_cast<std::uint8_t>(*unit_id);
  }
  if (t.kind == qservo::TransportKind::kModbusRtu) opt.format = qservo::codec::char_format(t);
  if (baud) {
    if (!qservo::is_standard_baud(*baud))
      return bad_input("--baud: " + std::to_string(*baud) + " is not a standard serial rate");
    opt.format.baud = *baud;
  }
  opt.wire_timing = !no_wire_timing;
  if (auto err = fill_faults(fault_flags, opt.faults)) return bad_input(*err);
  if (opt.wire == qservo::sim::Wire::kTcp && corrupt_pct > 0.0)
    return bad_input("--corrupt-crc: Modbus TCP frames carry no CRC; use it with --pty");

  qservo::app::log_to_stderr("qservo-sim", verbose ? spdlog::level::debug : spdlog::level::info,
                             "[%H:%M:%S.%e] [%^%l%$] %v");

  auto server = qservo::sim::ModbusServer::create(model, cfg->sim, opt);
  if (!server) {
    std::cerr << "qservo-sim: " << server.error().what() << "\n";
    return qservo::app::kExitRefused;
  }

  on_signals();

  std::cout << "qservo-sim: " << (model.name.empty() ? "device" : model.name) << " ("
            << qservo::to_string(model.kinematics) << ", " << model.axes.size() << " axes, "
            << (opt.cia402 ? std::string("profile cia402") : "register map " + cfg->registers.name + " v1") << ")\n";
  std::string units;
  if (opt.cia402) {
    for (const auto& d : opt.cia402->drives) units += (units.empty() ? "" : ", ") + std::to_string(d.unit_id);
    std::cout << "qservo-sim: serving " << opt.cia402->drives.size() << " CiA 402 drives (units " << units << ") on "
              << (*server)->endpoint() << "\n";
  }
  // The line scripts parse: "listening on tcp:HOST:PORT" or "listening on pty:LINK (/dev/pts/N)".
  std::cout << "qservo-sim: listening on " << (*server)->endpoint();
  if (opt.wire == qservo::sim::Wire::kPty) std::cout << " (" << (*server)->pty_name() << ")";
  if (opt.cia402)
    std::cout << ", units " << units;
  else
    std::cout << ", unit id " << static_cast<int>(opt.unit_id);
  if (opt.wire == qservo::sim::Wire::kPty)
    std::cout << ", " << opt.format.baud << " " << static_cast<int>(opt.format.data_bits) << opt.format.parity
              << static_cast<int>(opt.format.stop_bits) << ", wire timing " << (opt.wire_timing ? "on" : "off");
  std::cout << std::endl;

  (*server)->serve(g_stop);
  spdlog::info("stopping");
  return qservo::app::kExitOk;
}
