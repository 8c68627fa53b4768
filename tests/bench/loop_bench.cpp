// qservo control-loop benchmark: the loop rows of docs/reference/targets.md, each beside its baseline from
// the same run:  <row>: <value> (<baseline>) target <target> PASS|FAIL
//   build/release/tests/qservo_loop_bench [--duration S] [--dds]
//  - per-cycle compute: Trajectory::sample_velocity + IkFollower::step + SetpointLimiter::step
//    on the demo program for the gimbal at 250 Hz, median over repetitions of the mean per cycle.
//  - wake-up lateness at 1 kHz: a bare clock_nanosleep(TIMER_ABSTIME) loop for S seconds, then
//    the real-time runner driving the control loop (in-process simulated gimbal at 1 kHz) for S
//    seconds; p50 and p90 of the lateness and the count of late cycles (later than a period).
//    docs/reference/targets.md asks for 60 s (the default); --duration 5 is a quick look.
//  - (tracking over TCP is the product demo's row: .ci/demo.)
//  - wake-up lateness with DDS (--dds; built with QSERVO_DDS): a Session on the in-process
//    gimbal at 1 kHz playing the demo over and over, in six interleaved blocks of S/6 s, three
//    with the DDS bridge publishing at 100 Hz to an in-process subscriber on loopback and three
//    without it; p50 and p90 of the loop's lateness with against without.
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "qservo/config/device_file.hpp"
#include "qservo/config/program_file.hpp"
#include "qservo/planning/ik_follower.hpp"
#include "qservo/planning/setpoint_limiter.hpp"
#include "qservo/runtime/control_loop.hpp"
#include "qservo/runtime/play_plan.hpp"
#include "qservo/runtime/realtime_runner.hpp"
#include "qservo/sim/sim_device.hpp"
#if QSERVO_HAS_DDS
#include <dds/dds.h>

#include <atomic>
#include <mutex>

#include "control_commands.hpp"
#include "dds/dds_env.hpp"
#include "qservo/dds/dds_bridge.hpp"
#include "qservo/runtime/session.hpp"
#include "qservo_ros2.h"
#endif

namespace {
using namespace qservo;
using Clock = std::chrono::steady_clock;

bool g_all = true;
void row(const char* name, double value, const char* unit, const std::string& baseline, const char* target, bool pass) {
  g_all = g_all && pass;
  std::printf("%s: %.3g %s (%s) target %s %s\n", name, value, unit, baseline.c_str(), target, pass ? "PASS" : "FAIL");
  std::fflush(stdout);
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(
      std::min<double>(static_cast<double>(v.size() - 1), std::floor(p * static_cast<double>(v.size()))));
  return v[i];
}

std::string config(const std::string& rel) { return std::string(QSERVO_CONFIG_DIR) + "/" + rel; }

void compute_row(const host::DeviceConfig& dev, const KinematicChain& chain, const runtime::PlayPlan& plan) {
  const double dt = 1.0 / dev.model.rate_hz;
  const auto n = static_cast<long>(plan.duration_s / dt);
  std::vector<double> per_cycle_ns;
  double sink = 0;
  for (int rep = 0; rep < 15; ++rep) {
    IkFollower follower(chain, FollowerConfig{dt, 0.0872664626, 0.9, 0.00436332313});
    SetpointLimiter limiter(chain.limits(), dt);
    const VelocitySample s0 = plan.trajectory->sample_velocity(0.0);
    const FollowerSample f0 = follower.start(s0.q, s0.omega, JointVector::Zero(chain.axis_count()));
    limiter.reset(JointState{f0.position_rad, JointVector::Zero(chain.axis_count())});
    const auto t0 = Clock::now();
    for (long k = 1; k <= n; ++k) {
      const VelocitySample s = plan.trajectory->sample_velocity(static_cast<double>(k) * dt);
      const FollowerSample f = follower.step(s.q, s.omega);
      const LimitedSetpoint out = limiter.step(f.position_rad, f.velocity_rad_s);
      sink += out.position_rad[0];
    }
    const auto t1 = Clock::now();
    per_cycle_ns.push_back(static_cast<double>(std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count()) /
                           static_cast<double>(n));
  }
  const double med = percentile(per_cycle_ns, 0.5) * 1e-3;
  char base[120];
  std::snprintf(base, sizeof base, "no baseline; %ld cycles of the demo per repetition, checksum %.3g", n, sink);
  row("per-cycle compute (sample + IK + limiter)", med, "us", base, "<= 2 us median", med <= 2.0);
}

class SimClock final : public runtime::MonotonicClock {
 public:
  DeviceTime now() const noexcept override { return t; }
  DeviceTime t{0};
};

void lateness_row(host::DeviceConfig dev, const KinematicChain& chain, const runtime::PlayPlan& plan, double seconds) {
  constexpr std::int64_t kPeriodNs = 1'000'000;
  const auto cycles = static_cast<std::size_t>(seconds * 1000.0);
  // Both loops under the same policy: SCHED_FIFO when permitted.
  sched_param sp{};
  sp.sched_priority = 80;
  const bool fifo = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
  std::printf("(lateness: %zu cycles at 1 kHz each, %s)\n", cycles,
              fifo ? "SCHED_FIFO" : "normal priority: SCHED_FIFO refused");
  std::fflush(stdout);
  const std::vector<std::int64_t> bare_ns = runtime::bare_sleep_lateness(kPeriodNs, cycles);
  sp.sched_priority = 0;
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &sp);

  dev.model.rate_hz = 1000.0;
  auto sim = sim::SimDevice::create(dev.model, dev.sim, {}, runtime::SteadyClock{}.now());
  if (!sim) {
    std::printf("sim: %s\n", sim.error().message.c_str());
    g_all = false;
    return;
  }
  (void)(*sim)->configure(runtime::SteadyClock{}.now(), DeviceSettings{200});
  (void)(*sim)->activate(runtime::SteadyClock{}.now());
  runtime::LoopConfig lc;
  lc.period_s = 1e-3;
  runtime::SteadyClock clock;
  auto loop = std::make_unique<runtime::ControlLoop>(**sim, chain, lc, clock);
  runtime::LoopCommand c;
  c.kind = runtime::CommandKind::kLoad;
  c.plan = &plan;
  (void)loop->commands().push(c);
  c.kind = runtime::CommandKind::kStart;
  (void)loop->commands().push(c);
  runtime::RealtimeRunner runner(*loop);
  for (const auto& w : runner.start(runtime::RealtimeOptions{})) std::printf("(runner: %s)\n", w.c_str());
  std::vector<double> loop_late_us;
  std::uint64_t skipped = 0;
  loop_late_us.reserve(cycles + 64);
  bool replayed = false;
  while (loop_late_us.size() < cycles) {
    runtime::CycleRecord r;
    while (loop->records().pop(r) && loop_late_us.size() < cycles) {
      loop_late_us.push_back(r.late_us);
      skipped = r.deadline_misses;
      // Keep it moving: replay the program whenever it ends.
      if (!replayed && r.state == runtime::LoopState::kHolding) {
        runtime::LoopCommand again;
        again.kind = runtime::CommandKind::kStart;
        replayed = loop->commands().push(again);
      }
      if (r.state != runtime::LoopState::kHolding) replayed = false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  runner.request_stop();
  runner.join();

  std::vector<double> bare_us(bare_ns.size());
  std::size_t bare_late = 0, loop_late = 0;
  for (std::size_t i = 0; i < bare_ns.size(); ++i) {
    bare_us[i] = static_cast<double>(bare_ns[i]) * 1e-3;
    if (bare_ns[i] > kPeriodNs) ++bare_late;
  }
  for (double v : loop_late_us)
    if (v > 1000.0) ++loop_late;
  const double b50 = percentile(bare_us, 0.5), b90 = percentile(bare_us, 0.9);
  const double l50 = percentile(loop_late_us, 0.5), l90 = percentile(loop_late_us, 0.9);
  char base[200];
  std::snprintf(base, sizeof base, "bare clock_nanosleep p50 %.1f us, ratio %.2f", b50, b50 > 0 ? l50 / b50 : 0.0);
  row("wake-up lateness at 1 kHz, p50", l50, "us", base, "<= 1.5 x bare", l50 <= 1.5 * b50);
  std::snprintf(base, sizeof base, "bare p90 %.1f us, ratio %.2f", b90, b90 > 0 ? l90 / b90 : 0.0);
  row("wake-up lateness at 1 kHz, p90", l90, "us", base, "<= 1.5 x bare", l90 <= 1.5 * b90);
  std::snprintf(base, sizeof base, "bare %zu late cycles, max %.0f us; loop max %.0f us, %llu slots skipped", bare_late,
                percentile(bare_us, 1.0), percentile(loop_late_us, 1.0), static_cast<unsigned long long>(skipped));
  // Counts of rare events: allow one cycle of noise when the baseline saw none.
  const bool pass = static_cast<double>(loop_late) <= 1.2 * static_cast<double>(bare_late) + 1.0;
  row("late cycles (> 1 period) at 1 kHz", static_cast<double>(loop_late), "cycles", base, "<= 1.2 x bare", pass);
}

#if QSERVO_HAS_DDS
/// A ROS 2 node's share of the machine: an in-process subscriber taking every JointState of
/// /NS/joint_states on its own thread, as a node on the same host would.
class JointStateDrain {
 public:
  explicit JointStateDrain(const std::string& ns) {
    participant_ = dds_create_participant(test::test_domain_id(), nullptr, nullptr);
    const dds_entity_t topic = dds_create_topic(participant_, &sensor_msgs_msg_dds__JointState__desc,
                                                ("rt/" + ns + "/joint_states").c_str(), nullptr, nullptr);
    dds_qos_t* q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(10));
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
    reader_ = dds_create_reader(participant_, topic, q, nullptr);
    dds_delete_qos(q);
    thread_ = std::thread([this] {
      while (!stop_.load()) {
        void* samples[16] = {};
        dds_sample_info_t infos[16];
        const dds_return_t n = dds_take(reader_, samples, infos, 16, 16);
        if (n > 0) {
          count_.fetch_add(static_cast<std::size_t>(n));
          dds_return_loan(reader_, samples, n);
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
    });
  }
  ~JointStateDrain() {
    stop_ = true;
    thread_.join();
    dds_delete(participant_);
  }
  JointStateDrain(const JointStateDrain&) = delete;
  JointStateDrain& operator=(const JointStateDrain&) = delete;
  [[nodiscard]] std::size_t count() const { return count_.load(); }

 private:
  dds_entity_t participant_ = 0, reader_ = 0;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::size_t> count_{0};
};

void dds_lateness_row(host::DeviceConfig dev, const Program& program, double seconds) {
  test::enter_test_dds_environment();
  dev.model.rate_hz = 1000.0;
  dev.transport.kind = TransportKind::kSim;
  auto device = runtime::open_device(dev);
  if (!device) {
    std::printf("dds: %s\n", device.error().what().c_str());
    g_all = false;
    return;
  }
  auto session = runtime::Session::open(dev, std::move(*device), runtime::SessionOptions{});
  if (!session) {
    std::printf("dds: %s\n", session.error().what().c_str());
    g_all = false;
    return;
  }
  runtime::Session& s = **session;
  for (const auto& w : s.start()) std::printf("(session: %s)\n", w.c_str());
  daemon::ControlCommands commands(s);
  const daemon::Request start{"start", {{"cmd", "start"}}};
  if (!commands.load_program(program, true, "bench").value("ok", false) || !commands.handle(start).value("ok", false)) {
    std::printf("dds: the demo did not load and start\n");
    g_all = false;
    return;
  }
  // The loop's lateness, recorded by a listener into the current block's vector.
  std::mutex mutex;
  std::vector<double>* into = nullptr;
  std::vector<double> with_us, without_us;
  with_us.reserve(static_cast<std::size_t>(seconds * 600.0));
  without_us.reserve(static_cast<std::size_t>(seconds * 600.0));
  const std::uint64_t listener = s.add_listener([&](const runtime::CycleRecord& r) {
    std::lock_guard<std::mutex> lock(mutex);
    if (into != nullptr) into->push_back(r.late_us);
  });
  JointStateDrain drain("bench");
  const double block_s = seconds / 6.0;
  std::size_t published = 0;
  for (int block = 0; block < 6; ++block) {
    const bool with = block % 2 == 1;
    std::unique_ptr<dds::DdsBridge> bridge;
    if (with) {
      auto opened = dds::DdsBridge::open(s, commands, {"bench", test::test_domain_id(), 100.0});
      if (!opened) {
        std::printf("dds: %s\n", opened.error().what().c_str());
        g_all = false;
        break;
      }
      bridge = std::move(*opened);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // discovery, and the block's start-up
    const std::size_t drained_before = drain.count();
    {
      std::lock_guard<std::mutex> lock(mutex);
      into = with ? &with_us : &without_us;
    }
    const auto end = Clock::now() + std::chrono::duration<double>(block_s);
    while (Clock::now() < end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (s.latest().state == runtime::LoopState::kHolding) (void)commands.handle(start);  // keep it moving
    }
    {
      std::lock_guard<std::mutex> lock(mutex);
      into = nullptr;
    }
    if (with) published += drain.count() - drained_before;
    if (bridge) bridge->stop();
  }
  s.remove_listener(listener);
  (void)s.shutdown();
  const double w50 = percentile(with_us, 0.5), w90 = percentile(with_us, 0.9);
  const double o50 = percentile(without_us, 0.5), o90 = percentile(without_us, 0.9);
  std::printf(
      "(dds: %zu + %zu cycles at 1 kHz with and without, in 3 + 3 interleaved blocks of %.1f s; %zu "
      "JointStates read by the in-process subscriber, %.0f Hz)\n",
      with_us.size(), without_us.size(), block_s, published, static_cast<double>(published) / (3.0 * block_s));
  char base[160];
  std::snprintf(base, sizeof base, "without DDS p50 %.1f us, ratio %.2f", o50, o50 > 0 ? w50 / o50 : 0.0);
  row("wake-up lateness with --dds (100 Hz telemetry), p50", w50, "us", base, "<= 1.1 x without",
      w50 <= 1.1 * o50 && published > 0);
  std::snprintf(base, sizeof base, "without DDS p90 %.1f us, ratio %.2f", o90, o90 > 0 ? w90 / o90 : 0.0);
  row("wake-up lateness with --dds (100 Hz telemetry), p90", w90, "us", base, "<= 1.1 x without",
      w90 <= 1.1 * o90 && published > 0);
}
#endif

}  // namespace

int main(int argc, char** argv) {
  double duration = 60.0;
  bool dds = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--duration") == 0 && i + 1 < argc) duration = std::atof(argv[++i]);
    if (std::strcmp(argv[i], "--dds") == 0) dds = true;
  }
  auto dev = host::load_device_file(config("devices/gimbal3.yaml"));
  auto prog = host::load_program_file(config("programs/demo.yaml"));
  if (!dev || !prog) {
    std::printf("cannot load the demo: %s\n", !dev ? dev.error().message.c_str() : prog.error().message.c_str());
    return 2;
  }
  auto chain = KinematicChain::build(dev->model);
  const runtime::PlanResult plan = runtime::prepare_plan(*prog, *chain, dev->model, dev->model.rate_hz, true, "bench");
  if (!chain || !plan.ok()) {
    std::printf("cannot plan the demo\n");
    return 2;
  }
  compute_row(*dev, *chain, *plan.plan);
  // The 1 kHz loop plays the demo planned at 1 kHz.
  const runtime::PlanResult fast = runtime::prepare_plan(*prog, *chain, dev->model, 1000.0, true, "bench");
  if (dds) {
#if QSERVO_HAS_DDS
    dds_lateness_row(*dev, *prog, duration);
#else
    std::printf("--dds: built without DDS (QSERVO_DDS=OFF)\n");
    return 2;
#endif
  } else if (duration > 0) {
    lateness_row(*dev, *chain, *fast.plan, duration);
  }
  return g_all ? 0 : 1;
}
