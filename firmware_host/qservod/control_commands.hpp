#pragma once
// What each control-socket command does to a running Session (docs/reference/control-socket.md table). The
// socket server parses lines and calls handle(); replies are JSON objects with "ok". The DDS
// bridge calls it too, from its own thread: the public calls run one at a time.
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

#include "control_request.hpp"
#include "qservo/runtime/session.hpp"
#include "qservo/teach/recorder.hpp"

namespace qservo::daemon {

class ControlCommands {
 public:
  /// Adds a record listener to the session (a live recording samples the measured pose there).
  explicit ControlCommands(runtime::Session& session);
  ~ControlCommands();

  /// The reply to one parsed request (subscribe replies ok; the server then streams).
  [[nodiscard]] nlohmann::json handle(const Request& request);
  /// Loads a program file (qservod --program): the same path as `load`.
  [[nodiscard]] nlohmann::json load_path(const std::string& path, bool retime);
  /// Loads a program built in memory (a DDS JointTrajectory's points) through the same checks
  /// as `load`; `source` names it in the reply and the log.
  [[nodiscard]] nlohmann::json load_program(const Program& program, bool retime, const std::string& source);
  /// A goto to a joint target (chain order; travel checked by the loop) taking at least
  /// duration_s: `goto` without the orientation and its IK (a DDS JointTrajectory's point).
  [[nodiscard]] nlohmann::json go_to_joints(const JointVector& target_rad, double duration_s);

  /// Re-checks a pending synchronised start's wall-clock deadline (call periodically): a
  /// clock step moves the CLOCK_MONOTONIC deadline; logged when it does.
  void recheck_start_at();

 private:
  nlohmann::json dispatch(const Request& request);
  nlohmann::json load(const nlohmann::json& body);
  /// Checks a loaded (or refused) program against the device and hands it to the loop;
  /// `source` names it in the reply's messages and the log.
  nlohmann::json load_plan(const Expected<Program>& program, bool retime, const std::string& source);
  nlohmann::json start(const nlohmann::json& body);
  nlohmann::json go_to(const nlohmann::json& body);
  nlohmann::json simple(runtime::CommandKind kind);
  nlohmann::json jog(const nlohmann::json& body);
  nlohmann::json record(const nlohmann::json& body);
  nlohmann::json save(const nlohmann::json& body);
  nlohmann::json outcome_reply(std::optional<runtime::CommandOutcome> outcome);

  runtime::Session* session_;
  std::uint64_t listener_id_ = 0;
  std::mutex serial_mutex_;  ///< one public call at a time (the socket's thread, the DDS thread)
  std::mutex mutex_;         ///< guards the pending start below (recheck_start_at runs beside calls)
  bool pending_at_ = false;
  double at_realtime_s_ = 0.0;
  std::int64_t at_monotonic_ns_ = 0;

  // Teach-in: the keys recorded so far (record, save), and a live recording's samples, which
  // the telemetry thread adds (guarded by recorder_mutex_; live_ lets it skip the lock).
  std::mutex recorder_mutex_;
  teach::Recorder recorder_;
  std::atomic<bool> live_{false};
};

/// Reads a program given as a JSON mapping (the program file's fields) through the program
/// file loader, so the same rules and messages apply. The error names `program` as the file.
[[nodiscard]] Expected<Program> program_from_json(const nlohmann::json& program);

}  // namespace qservo::daemon
