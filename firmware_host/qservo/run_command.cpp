#include "run_command.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <thread>

#include "output_file.hpp"
#include "qservo/base/units.hpp"
#include "qservo/cli/exit_codes.hpp"
#include "qservo/cli/process.hpp"
#include "qservo/config/device_file.hpp"
#include "qservo/config/program_file.hpp"
#include "qservo/runtime/session.hpp"

namespace qservo::app {
namespace {
std::atomic<int> g_signal{0};
extern "C" void on_signal(int sig) { g_signal.store(sig); }

// One progress line: time into the program, the keyframe, the tracking error.
std::string progress_line(const runtime::CycleRecord& r, std::size_t keys, bool bar) {
  char buf[200];
  const double frac = r.program_duration_s > 0 ? std::clamp(r.program_t_s / r.program_duration_s, 0.0, 1.0) : 0.0;
  std::string b;
  if (bar) {
    const int width = 30;
    const int filled = static_cast<int>(frac * width);
    b = "[" + std::string(static_cast<std::size_t>(filled), '#') +
        std::string(static_cast<std::size_t>(width - filled), '.') + "] ";
  }
  std::snprintf(buf, sizeof buf, "%s%-11s t=%7.3f/%.3f s  keyframe %d/%zu  tracking error %.4f deg", b.c_str(),
                runtime::to_string(r.state), r.program_t_s, r.program_duration_s, r.keyframe + 1, keys,
                r.playing_sample ? r.pointing_error_rad * kDegPerRad : 0.0);
  return buf;
}
}  // namespace

void RunCommand::add_to(CLI::App& app) {
  command =
      app.add_subcommand("run", "Play a program on a device in this process: approach, play, stop at rest, summary");
  command->add_option("PROGRAM", program, "program file (YAML)")->required();
  command->add_option("--device", device, "device file (YAML)")->required();
  command->add_option("--trace", trace, "write one CSV row per control cycle");
  command->add_option("--summary-json", summary_json, "write the run summary as one JSON object");
  command->add_flag("--retime", retime, "stretch time per segment until every limit holds (as `retime: true`)");
  command->add_flag("--no-realtime", no_realtime, "do not ask for SCHED_FIFO and mlockall");
}

int RunCommand::run() const {
  log_to_stderr("qservo-run");
  auto prog = host::load_program_file(program);
  if (!prog) {
    std::cerr << "qservo run: " << prog.error().what() << "\n";
    return kExitBadInput;
  }
  auto cfg = host::load_device_file(device);
  if (!cfg) {
    std::cerr << "qservo run: " << cfg.error().what() << "\n";
    return kExitBadInput;
  }
  if (!summary_json.empty()) {
    std::ofstream probe(summary_json, std::ios::app);
    if (!probe) {
      std::cerr << "qservo run: --summary-json: cannot write " << summary_json << "\n";
      return kExitBadInput;
    }
  }
  auto dev = runtime::open_device(*cfg);
  if (!dev) {
    std::cerr << "qservo run: " << device << ": " << dev.error().what() << "\n";
    return kExitRefused;
  }
  runtime::SessionOptions options;
  options.trace_path = trace;
  options.realtime.realtime = !no_realtime;
  auto session = runtime::Session::open(*cfg, std::move(*dev), options);
  if (!session) {
    std::cerr << "qservo run: " << device << ": " << session.error().what() << "\n";
    return kExitRefused;
  }
  runtime::Session& s = **session;
  const runtime::PlanResult plan = s.prepare(*prog, retime, program);
  if (!plan.ok()) {
    std::cerr << "qservo run: " << program << ": " << plan.refusal.message << "\n";
    for (const std::string& v : plan.refusal.violations) std::cout << v << "\n";
    return kExitRefused;
  }
  if (plan.plan->retimed)
    std::cout << "retimed: duration " << plan.plan->duration_s << " s (was " << plan.plan->original_duration_s
              << " s)\n";

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  for (const std::string& w : s.start()) spdlog::warn("{}", w);
  std::cout << "qservo run: " << prog->name << " on " << cfg->model.name << " (" << to_string(cfg->transport.kind)
            << ", " << cfg->model.rate_hz << " Hz), " << plan.plan->duration_s << " s\n";
  std::cout.flush();

  const auto loaded = s.load(plan.plan);
  runtime::LoopCommand start;
  start.kind = runtime::CommandKind::kStart;
  const auto started = loaded ? s.submit(start) : std::nullopt;
  bool ok_start = started && *started == runtime::CommandOutcome::kAccepted;
  if (!ok_start)
    std::cerr << "qservo run: start refused: " << (started ? runtime::to_string(*started) : "no answer from the loop")
              << "\n";

  const bool tty = isatty(STDOUT_FILENO) != 0;
  const std::size_t keys = prog->keyframes.size();
  int last_key = -2;
  runtime::LoopState last_state = runtime::LoopState::kIdle;
  const auto guard = std::chrono::steady_clock::now() +
                     std::chrono::milliseconds(static_cast<long long>((plan.plan->duration_s + 120.0) * 1000.0));
  bool interrupted = false;
  while (ok_start) {
    std::this_thread::sleep_for(std::chrono::milliseconds(tty ? 100 : 50));
    const runtime::CycleRecord r = s.latest();
    if (tty) {
      std::cout << "\r" << progress_line(r, keys, true) << "   " << std::flush;
    } else if (r.keyframe != last_key || r.state != last_state) {
      std::cout << progress_line(r, keys, false) << "\n" << std::flush;
    }
    last_key = r.keyframe;
    last_state = r.state;
    if (g_signal.load() != 0) {
      interrupted = true;
      spdlog::warn("signal {}: stopping at rest", g_signal.load());
      break;
    }
    if (r.state == runtime::LoopState::kFault) break;
    if (r.state == runtime::LoopState::kHolding && r.last_result == runtime::PlayResult::kCompleted) break;
    if (r.state == runtime::LoopState::kHolding && r.last_result == runtime::PlayResult::kStopped) break;
    if (std::chrono::steady_clock::now() > guard) {
      spdlog::error("the program did not finish in time; stopping");
      break;
    }
  }
  if (tty) std::cout << "\n";
  const bool clean = s.shutdown();
  if (!clean) spdlog::error("the loop did not come to rest and disable in time");
  runtime::RunSummary summary = s.summary();
  summary.set_program(prog->name);
  std::cout << summary.text();
  if (!summary_json.empty()) {
    if (auto failed = write_output_file("--summary-json", summary_json, summary.to_json().dump(2) + "\n",
                                        {{"the program file", program}, {"the device file", device}})) {
      std::cerr << "qservo run: " << failed->message << "\n";
      return failed->exit_code;
    }
  }
  if (!stdout_written("run")) return kExitRefused;
  if (interrupted || !ok_start || !clean) return kExitRefused;
  return summary.result() == runtime::PlayResult::kCompleted ? kExitOk : kExitRefused;
}

}  // namespace qservo::app
