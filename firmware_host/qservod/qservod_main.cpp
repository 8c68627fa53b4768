// qservod: the daemon. Owns one device, plays programs in real time, serves the control
// socket (docs/guide/daemon.md). Exit 0 after SIGTERM/SIGINT (stopped at rest, disabled),
// 1 when the device, the socket or the DDS domain cannot be opened, 2 for bad input. With
// --dds it is also a ROS 2 citizen over DDS (qservo/dds/dds_bridge.hpp).
#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>

#include "control_server.hpp"
#include "qservo/cli/number_option.hpp"
#include "qservo/cli/process.hpp"
#include "qservo/config/device_file.hpp"
#include "qservo/config/program_file.hpp"
#include "qservo/dds/ros_names.hpp"
#if QSERVO_HAS_DDS
#include "qservo/dds/dds_bridge.hpp"
#endif

namespace {

int g_wake_pipe[2] = {-1, -1};
volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_signal(int sig) {
  g_signal = sig;
  const char c = 1;
  (void)!write(g_wake_pipe[1], &c, 1);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"qservod: the qservo real-time daemon"};
  std::string device_path, socket_path, program_path, trace_path, level = "info", summary_path;
  bool no_realtime = false;
  bool dds = false;
  std::string ros_namespace;
  double dds_rate_hz = 50.0;
  app.add_option("--device", device_path, "device file (YAML)")->required();
  app.add_option("--socket", socket_path, "control socket path (created 0660)")->required();
  app.add_option("--program", program_path, "program file to load at start (not played until `start`)");
  app.add_option("--trace", trace_path, "write one CSV row per control cycle");
  app.add_option("--summary-json", summary_path, "write the summary of the whole session at exit");
  app.add_option("--log-level", level, "trace, debug, info, warn, error, critical, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
  app.add_flag("--no-realtime", no_realtime, "do not ask for SCHED_FIFO and mlockall");
  app.add_flag("--dds", dds,
               "also join DDS domain $ROS_DOMAIN_ID: ROS 2 topics under /NS (CYCLONEDDS_URI configures it)");
  auto* ns_option =
      app.add_option("--ros-namespace", ros_namespace, "with --dds: the ROS namespace NS (default: the device name)");
  auto* rate_option = app.add_option("--dds-rate-hz", dds_rate_hz,
                                     "with --dds: rate of /NS/joint_states and /NS/orientation (default 50, at most "
                                     "the device rate)")
                          ->check(qservo::app::decimal_number())
                          ->check(CLI::Range(0.1, 100000.0));
  if (const auto done = qservo::app::parse_command_line(app, argc, argv)) return *done;
  qservo::app::log_to_stderr("qservod", spdlog::level::from_str(level));

  auto config = qservo::host::load_device_file(device_path);
  if (!config) {
    std::cerr << "qservod: " << config.error().what() << "\n";
    return 2;
  }
  if (!dds && (ns_option->count() > 0 || rate_option->count() > 0)) {
    std::cerr << "qservod: --ros-namespace and --dds-rate-hz need --dds\n";
    return 2;
  }
  [[maybe_unused]] std::uint32_t domain_id = 0;  // read by the DDS bridge (a build without DDS only checks it)
  if (dds) {
#if !QSERVO_HAS_DDS
    std::cerr << "qservod: --dds: this qservod was built without DDS (QSERVO_DDS=OFF)\n";
    return 2;
#endif
    if (ros_namespace.empty()) {
      ros_namespace = qservo::ros::namespace_from_device_name(config->model.name);
      if (ros_namespace != config->model.name)
        spdlog::info("ROS namespace {} (from device name {})", ros_namespace, config->model.name);
    } else if (auto ns = qservo::ros::check_namespace(ros_namespace); !ns) {
      std::cerr << "qservod: --ros-namespace '" << ros_namespace << "' " << ns.error().what() << "\n";
      return 2;
    }
    if (dds_rate_hz > config->model.rate_hz) {
      std::cerr << "qservod: --dds-rate-hz " << dds_rate_hz << " is above the device rate (" << config->model.rate_hz
                << " Hz)\n";
      return 2;
    }
    auto domain = qservo::ros::domain_id_from_env(std::getenv("ROS_DOMAIN_ID"));
    if (!domain) {
      std::cerr << "qservod: --dds: " << domain.error().what() << "\n";
      return 2;
    }
    domain_id = *domain;
  }
  std::optional<qservo::Program> program;
  if (!program_path.empty()) {
    auto p = qservo::host::load_program_file(program_path);
    if (!p) {
      std::cerr << "qservod: " << p.error().what() << "\n";
      return 2;
    }
    program = std::move(*p);
  }
  if (!summary_path.empty() && !std::ofstream(summary_path, std::ios::app)) {
    std::cerr << "qservod: --summary-json: cannot write " << summary_path << ": " << std::strerror(errno) << "\n";
    return 2;
  }
  auto device = qservo::runtime::open_device(*config);
  if (!device) {
    std::cerr << "qservod: " << device_path << ": " << device.error().what() << "\n";
    return 1;
  }
  qservo::runtime::SessionOptions options;
  options.trace_path = trace_path;
  options.realtime.realtime = !no_realtime;
  auto session = qservo::runtime::Session::open(*config, std::move(*device), options);
  if (!session) {
    std::cerr << "qservod: " << device_path << ": " << session.error().what() << "\n";
    return 1;
  }
  qservo::runtime::Session& s = **session;
  qservo::daemon::ControlCommands commands(s);
  qservo::daemon::ControlServer server(commands, s);
  if (auto l = server.listen(socket_path); !l) {
    std::cerr << "qservod: " << l.error().what() << "\n";
    return 1;
  }
  if (pipe2(g_wake_pipe, O_CLOEXEC | O_NONBLOCK) != 0) {
    std::cerr << "qservod: pipe failed\n";
    return 1;
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);

  for (const std::string& w : s.start()) spdlog::warn("{}", w);
  spdlog::info("{} ({}, {} axes, {} Hz) on {}; control socket {}", config->model.name,
               qservo::to_string(config->model.kinematics), config->model.axes.size(), config->model.rate_hz,
               qservo::to_string(config->transport.kind), socket_path);
  if (program) {
    const nlohmann::json r = commands.load_path(program_path, false);
    if (!r.value("ok", false))
      spdlog::error("--program {}: {}", program_path, r.value("error", std::string("refused")));
  }
#if QSERVO_HAS_DDS
  std::unique_ptr<qservo::dds::DdsBridge> bridge;
  if (dds) {
    auto opened = qservo::dds::DdsBridge::open(s, commands, {ros_namespace, domain_id, dds_rate_hz});
    if (!opened) {
      std::cerr << "qservod: --dds: " << opened.error().what() << "\n";
      (void)s.shutdown();
      return 1;
    }
    bridge = std::move(*opened);
  }
#endif

  // systemd: READY once the socket serves; WATCHDOG only while the control loop cycles.
  sd_notify(0, "READY=1");
  std::uint64_t watchdog_usec = 0;
  const bool watchdog = sd_watchdog_enabled(0, &watchdog_usec) > 0;
  auto next_kick = std::chrono::steady_clock::now();
  std::uint64_t last_cycle = 0;
  server.serve(g_wake_pipe[0], [&] {
    commands.recheck_start_at();
    if (!watchdog) return;
    const auto now = std::chrono::steady_clock::now();
    if (now < next_kick) return;
    const std::uint64_t cycle = s.latest().cycle;
    if (cycle != last_cycle) sd_notify(0, "WATCHDOG=1");
    last_cycle = cycle;
    next_kick = now + std::chrono::microseconds(watchdog_usec / 2);
  });

  spdlog::info("signal {}: stopping at rest, then disabling", static_cast<int>(g_signal));
  sd_notify(0, "STOPPING=1");
#if QSERVO_HAS_DDS
  if (bridge) bridge->stop();  // no request from DDS may reach the loop while it stops
#endif
  const bool clean = s.shutdown();
  qservo::runtime::RunSummary summary = s.summary();
  std::cerr << summary.text();
  bool written = true;
  if (!summary_path.empty()) {
    std::ofstream out(summary_path, std::ios::trunc);
    out << summary.to_json().dump(2) << "\n";
    out.close();
    if (!out) {
      spdlog::error("--summary-json {}: cannot write the summary: {}", summary_path, std::strerror(errno));
      written = false;
    }
  }
  if (!clean) spdlog::error("the loop did not come to rest and disable in time");
  return clean && written ? 0 : 1;
}
