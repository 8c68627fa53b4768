#pragma once
// A running device: the device connection, the control loop on its real-time thread, and
// the telemetry thread that drains the loop's records (trace, summary, status, listeners),
// collects command acknowledgements, logs overruns and faults, and reconnects a lost link
// with backoff. `qservo run` and `qservod` are both thin shells around a Session.
//
// Threads: the control thread (RealtimeRunner) touches only the loop; the telemetry thread
// is the single consumer of its records and acks; callers of submit() are serialised by a
// mutex as the single producer of its command queue.
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "qservo/config/device_file.hpp"
#include "qservo/device/device.hpp"
#include "qservo/joints/kinematics.hpp"
#include "qservo/runtime/control_loop.hpp"
#include "qservo/runtime/play_plan.hpp"
#include "qservo/runtime/realtime_runner.hpp"
#include "qservo/runtime/telemetry.hpp"

namespace qservo::runtime {

/// Opens the device a device file names: `sim` in process, Modbus TCP or RTU through the
/// driver. The error says why not (unreachable, mismatch, invalid).
[[nodiscard]] Expected<std::unique_ptr<Device>> open_device(const host::DeviceConfig& config);

struct SessionOptions {
  std::string trace_path;  ///< empty: no trace
  RealtimeOptions realtime;
  std::uint16_t watchdog_ms = 200;  ///< written to the device at configure
};

class Session {
 public:
  /// Configures and activates the device (the error says why not), builds the loop.
  [[nodiscard]] static Expected<std::unique_ptr<Session>> open(host::DeviceConfig config,
                                                               std::unique_ptr<Device> device,
                                                               const SessionOptions& options);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  /// Starts the threads; returns the real-time warnings (to log once).
  [[nodiscard]] std::vector<std::string> start();

  /// Checks a program for the device (as `qservo check`); does not hand it to the loop.
  [[nodiscard]] PlanResult prepare(const Program& program, bool force_retime, const std::string& source) const;
  /// Sends a command and waits for the loop's answer; nullopt when the loop did not answer
  /// within the timeout (it is not running).
  [[nodiscard]] std::optional<CommandOutcome> submit(LoopCommand command,
                                                     std::chrono::milliseconds timeout = std::chrono::seconds(2));
  /// Hands a prepared plan to the loop (kLoad), keeping it alive while the loop may use it.
  [[nodiscard]] std::optional<CommandOutcome> load(std::shared_ptr<const PlayPlan> plan);

  /// The latest record and the name of the program the loop holds.
  [[nodiscard]] CycleRecord latest() const;
  [[nodiscard]] std::string program_name() const;
  [[nodiscard]] nlohmann::json status() const;
  [[nodiscard]] RunSummary summary() const;

  /// A function called on the telemetry thread for every record, after the trace and the
  /// summary. It must be quick; it may call latest() and status(), never add_listener or
  /// remove_listener. Several may be added (the control socket's
  /// live recording, the DDS bridge); each is removed by the id add_listener returned.
  using Listener = std::function<void(const CycleRecord&)>;
  [[nodiscard]] std::uint64_t add_listener(Listener listener);
  /// Removes a listener; when this returns it is not running and will not be called again.
  void remove_listener(std::uint64_t id);

  /// Stops at rest, disables, joins the threads and deactivates the device. Returns false
  /// when the loop did not finish within the timeout (the threads are stopped anyway).
  bool shutdown(std::chrono::milliseconds timeout = std::chrono::seconds(30));
  /// Whether the loop has finished (after shutdown, or when the runner stopped).
  [[nodiscard]] bool finished() const noexcept { return loop_->finished(); }

  [[nodiscard]] const host::DeviceConfig& config() const noexcept { return config_; }
  [[nodiscard]] const KinematicChain& chain() const noexcept { return chain_; }
  [[nodiscard]] double period_s() const noexcept { return loop_->config().period_s; }
  /// Converts CLOCK_REALTIME seconds to the loop's CLOCK_MONOTONIC nanoseconds, now.
  [[nodiscard]] static std::int64_t realtime_to_monotonic_ns(double realtime_s) noexcept;

 private:
  Session(host::DeviceConfig config, std::unique_ptr<Device> device, KinematicChain chain,
          const SessionOptions& options, const DeviceInfo& info);
  void telemetry_main();
  void drain();
  void reconnect_if_needed(std::chrono::steady_clock::time_point now);

  host::DeviceConfig config_;
  std::unique_ptr<Device> device_;
  KinematicChain chain_;
  SessionOptions options_;
  SteadyClock clock_;
  std::unique_ptr<ControlLoop> loop_;
  RealtimeRunner runner_;
  std::unique_ptr<TraceWriter> trace_;

  std::thread telemetry_;
  std::atomic<bool> stop_telemetry_{false};

  std::mutex submit_mutex_;  ///< the single producer of the command queue
  std::uint32_t next_id_ = 1;

  mutable std::mutex mutex_;  ///< guards what follows
  std::condition_variable acked_;
  std::map<std::uint32_t, CommandOutcome> acks_;
  CycleRecord latest_{};
  RunSummary summary_;
  std::deque<std::shared_ptr<const PlayPlan>> plans_;  ///< the last few loaded (the loop holds at most the last)
  std::map<std::uint64_t, std::shared_ptr<const Listener>> listeners_;
  std::uint64_t next_listener_id_ = 1;
  /// Held by the telemetry thread while it calls listeners, so remove_listener can wait for a
  /// call in progress (never taken by a listener itself).
  std::mutex listener_call_mutex_;

  // Telemetry thread only.
  std::vector<std::string> axis_names_;  ///< for the faults' text
  LoopState logged_state_ = LoopState::kIdle;
  FaultCause logged_cause_ = FaultCause::kNone;
  std::uint64_t logged_misses_ = 0;
  std::chrono::steady_clock::time_point last_miss_log_{};
  std::uint64_t logged_drops_ = 0;
  int reconnect_attempts_ = 0;
  std::chrono::steady_clock::time_point next_reconnect_{};
};

}  // namespace qservo::runtime
