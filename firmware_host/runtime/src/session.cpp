#include "qservo/runtime/session.hpp"

#include <spdlog/spdlog.h>
#include <time.h>

#include <algorithm>
#include <cmath>

#include "qservo/devices/make_device.hpp"

namespace qservo::runtime {
namespace {
using Clock = std::chrono::steady_clock;

DeviceTime monotonic_now() { return SteadyClock{}.now(); }

LoopConfig loop_config(const host::DeviceConfig& config, const DeviceInfo& info) {
  LoopConfig c;
  c.period_s = 1.0 / config.model.rate_hz;
  c.link_timeout_s = config.link_timeout_s;
  // A device that steps through a state machine to enable (CiA 402) says how long it may
  // take; it reports a step that times out itself, so the loop's own check comes after that.
  const double enable_s = std::chrono::duration<double>(info.enable_time).count();
  if (enable_s > 0.0)
    c.enable_grace_cycles = std::max(c.enable_grace_cycles, static_cast<int>(std::ceil(enable_s / c.period_s)) + 2);
  return c;
}
}  // namespace

Expected<std::unique_ptr<Device>> open_device(const host::DeviceConfig& config) {
  // The in-process simulator runs on the same monotonic clock as the loop; the Modbus adapters
  // make no contact until Session::open configures them.
  return devices::make_device(config, monotonic_now());
}

Session::Session(host::DeviceConfig config, std::unique_ptr<Device> device, KinematicChain chain,
                 const SessionOptions& options, const DeviceInfo& info)
    : config_(std::move(config)),
      device_(std::move(device)),
      chain_(std::move(chain)),
      options_(options),
      loop_(std::make_unique<ControlLoop>(*device_, chain_, loop_config(config_, info), clock_)),
      runner_(*loop_) {
  for (const AxisSpec& a : config_.model.axes) axis_names_.push_back(a.name);
  summary_.set_axis_names(axis_names_);
}

Expected<std::unique_ptr<Session>> Session::open(host::DeviceConfig config, std::unique_ptr<Device> device,
                                                 const SessionOptions& options) {
  auto chain = KinematicChain::build(config.model);
  if (!chain) return chain.error();
  auto info = device->configure(monotonic_now(), DeviceSettings{options.watchdog_ms});
  if (!info) return info.error();
  if (device->activate(monotonic_now()) != IoResult::kOk) return fail("the device did not activate");
  std::unique_ptr<Session> s(new Session(std::move(config), std::move(device), std::move(*chain), options, *info));
  if (!options.trace_path.empty()) {
    s->trace_ = std::make_unique<TraceWriter>(options.trace_path, s->config_.model);
    if (!s->trace_->ok()) return fail(options.trace_path + ": cannot write the trace");
  }
  return s;
}

Session::~Session() {
  runner_.request_stop();
  runner_.join();
  stop_telemetry_ = true;
  if (telemetry_.joinable()) telemetry_.join();
}

std::vector<std::string> Session::start() {
  telemetry_ = std::thread([this] { telemetry_main(); });
  return runner_.start(options_.realtime);
}

PlanResult Session::prepare(const Program& program, bool force_retime, const std::string& source) const {
  return prepare_plan(program, chain_, config_.model, config_.model.rate_hz, force_retime, source);
}

std::optional<CommandOutcome> Session::submit(LoopCommand command, std::chrono::milliseconds timeout) {
  std::uint32_t id = 0;
  {
    std::lock_guard<std::mutex> producer(submit_mutex_);
    id = next_id_++;
    command.id = id;
    const auto deadline = Clock::now() + timeout;
    while (!loop_->commands().push(command)) {
      if (Clock::now() > deadline) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  std::unique_lock<std::mutex> lock(mutex_);
  if (!acked_.wait_for(lock, timeout, [&] { return acks_.count(id) > 0; })) return std::nullopt;
  const CommandOutcome out = acks_[id];
  acks_.erase(id);
  return out;
}

std::optional<CommandOutcome> Session::load(std::shared_ptr<const PlayPlan> plan) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    plans_.push_back(plan);
    // The loop refers only to the last plan loaded; two more cover a load still in flight.
    while (plans_.size() > 3) plans_.pop_front();
  }
  LoopCommand c;
  c.kind = CommandKind::kLoad;
  c.plan = plan.get();
  return submit(c);
}

CycleRecord Session::latest() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return latest_;
}

std::string Session::program_name() const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& p : plans_)
    if (p->id == latest_.plan_id) return p->name;
  return {};
}

nlohmann::json Session::status() const {
  const CycleRecord r = latest();
  nlohmann::json j = status_json(r, config_.model, program_name());
  // The link's counters, for the operator commissioning a drive (any thread may read them).
  const LinkCounters c = device_->link_counters();
  nlohmann::json link = nlohmann::json::object();
  for (std::size_t o = 0; o < kLinkOutcomes; ++o) {
    // Keys as scripts and jq like them: "stale echo" is "stale_echo".
    std::string key = to_string(static_cast<LinkOutcome>(o));
    std::replace(key.begin(), key.end(), ' ', '_');
    link[key] = c.outcomes[o];
  }
  link["connects"] = c.connects;
  link["connect_failures"] = c.connect_failures;
  link["flushes"] = c.flushes;
  j["link"] = link;
  return j;
}

RunSummary Session::summary() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return summary_;
}

std::uint64_t Session::add_listener(Listener listener) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::uint64_t id = next_listener_id_++;
  listeners_.emplace(id, std::make_shared<const Listener>(std::move(listener)));
  return id;
}

void Session::remove_listener(std::uint64_t id) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    listeners_.erase(id);
  }
  // A call already under way finishes before this returns.
  std::lock_guard<std::mutex> wait(listener_call_mutex_);
}

bool Session::shutdown(std::chrono::milliseconds timeout) {
  bool clean = true;
  if (runner_.running()) {
    LoopCommand c;
    c.kind = CommandKind::kShutdown;
    (void)submit(c);
    const auto deadline = Clock::now() + timeout;
    while (!loop_->finished() && runner_.running() && Clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    clean = loop_->finished();
    if (clean && loop_->disable_unconfirmed()) {
      spdlog::error("the device did not answer the disable: it may still be enabled");
      clean = false;
    }
  }
  runner_.request_stop();
  runner_.join();
  stop_telemetry_ = true;
  if (telemetry_.joinable()) telemetry_.join();
  drain();
  if (trace_) trace_->flush();
  if (device_->lifecycle() == Lifecycle::kActive) (void)device_->deactivate(monotonic_now());
  return clean;
}

std::int64_t Session::realtime_to_monotonic_ns(double realtime_s) noexcept {
  timespec rt{}, mono{};
  clock_gettime(CLOCK_REALTIME, &rt);
  clock_gettime(CLOCK_MONOTONIC, &mono);
  const double rt_now = static_cast<double>(rt.tv_sec) + static_cast<double>(rt.tv_nsec) * 1e-9;
  const std::int64_t mono_now = static_cast<std::int64_t>(mono.tv_sec) * 1'000'000'000 + mono.tv_nsec;
  return mono_now + static_cast<std::int64_t>(std::llround((realtime_s - rt_now) * 1e9));
}

void Session::telemetry_main() {
  while (!stop_telemetry_.load()) {
    drain();
    reconnect_if_needed(Clock::now());
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

void Session::drain() {
  CommandAck ack;
  bool any_ack = false;
  while (loop_->acks().pop(ack)) {
    std::lock_guard<std::mutex> lock(mutex_);
    acks_[ack.id] = ack.outcome;
    any_ack = true;
  }
  if (any_ack) acked_.notify_all();

  CycleRecord r;
  std::vector<std::shared_ptr<const Listener>> listeners;
  while (loop_->records().pop(r)) {
    if (trace_) trace_->write(r);
    std::unique_lock<std::mutex> calling(listener_call_mutex_);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      summary_.add(r);
      latest_ = r;
      listeners.clear();
      for (const auto& [id, l] : listeners_) listeners.push_back(l);
    }
    for (const auto& l : listeners) (*l)(r);
    calling.unlock();
    // Logging happens here, on this thread, never on the control thread.
    if (r.state != logged_state_) {
      if (r.state == LoopState::kFault) {
        spdlog::error("fault: {} (state was {})", describe_fault(r.cause, r.device_fault, r.fault_detail, axis_names_),
                      to_string(logged_state_));
      } else {
        spdlog::info("state: {} -> {}", to_string(logged_state_), to_string(r.state));
      }
      logged_state_ = r.state;
      logged_cause_ = r.cause;
    } else if (r.state == LoopState::kFault && r.cause != logged_cause_) {
      spdlog::error("fault: {}", describe_fault(r.cause, r.device_fault, r.fault_detail, axis_names_));
      logged_cause_ = r.cause;
    }
    if (r.deadline_misses > logged_misses_) {
      const auto now = Clock::now();
      if (logged_misses_ == 0) {
        spdlog::warn("control loop overrun at t={:.3f} s: woke {:.0f} us late, {} slot(s) skipped", r.t_s, r.late_us,
                     r.deadline_misses);
        logged_misses_ = r.deadline_misses;
        last_miss_log_ = now;
      } else if (now - last_miss_log_ >= std::chrono::seconds(1)) {
        spdlog::warn("control loop overruns: {} slot(s) skipped in total ({} since the last report)", r.deadline_misses,
                     r.deadline_misses - logged_misses_);
        logged_misses_ = r.deadline_misses;
        last_miss_log_ = now;
      }
    }
    if (r.dropped_records > logged_drops_) {
      spdlog::warn("telemetry: {} record(s) dropped (ring full)", r.dropped_records - logged_drops_);
      logged_drops_ = r.dropped_records;
    }
  }
}

void Session::reconnect_if_needed(Clock::time_point now) {
  if (!loop_->link_down()) {
    reconnect_attempts_ = 0;
    return;
  }
  if (now < next_reconnect_) return;
  // The loop does not touch the device while the link is down, so this thread may.
  auto info = device_->configure(monotonic_now(), DeviceSettings{options_.watchdog_ms});
  if (info && device_->activate(monotonic_now()) == IoResult::kOk) {
    spdlog::info("device reconnected after {} attempt(s); holding until reset", reconnect_attempts_ + 1);
    loop_->link_restored();
    reconnect_attempts_ = 0;
    return;
  }
  ++reconnect_attempts_;
  const auto backoff = std::chrono::milliseconds(std::min(5000, 100 << std::min(reconnect_attempts_, 6)));
  if (reconnect_attempts_ == 1 || reconnect_attempts_ % 10 == 0)
    spdlog::warn("device reconnect attempt {} failed ({}); next in {} ms", reconnect_attempts_,
                 info ? std::string("activate failed") : info.error().what(), backoff.count());
  next_reconnect_ = now + backoff;
}

}  // namespace qservo::runtime
