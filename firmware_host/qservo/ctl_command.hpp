#pragma once
#include <CLI/App.hpp>
#include <string>
#include <vector>

namespace qservo::app {
/// `qservo ctl --socket PATH CMD [key=value ...]`: sends one request to qservod and prints
/// the reply's JSON. A value is read as JSON when it parses (numbers, true, [1, 0, 0, 0],
/// {"seq": "ZYX", ...}), else as a string. `subscribe` then prints telemetry lines (--count
/// of them, or until the daemon closes; --until-done: until the play ends, exit 1 on a fault;
/// --progress: a progress line per event instead of the JSON). Exit 0 when ok, 1 when not, 2 on bad arguments or
/// when no daemon answers.
///
/// `qservo ctl --dds [--target NS] [--expect N] CMD [key=value ...]` sends the same request to
/// every qservod in the DDS domain (or the one with namespace NS) and prints one JSON line per
/// daemon, sorted by namespace, each with "ns" added; a daemon that did not answer within
/// --timeout gets {"ok": false, "ns": ..., "error": "no reply within T s"}. Exit 0 when all
/// are ok, 1 when any is not or is missing, 2 on bad arguments or when no daemon is found.
/// `subscribe` is not carried over DDS (/NS/joint_states is the telemetry there).
struct CtlCommand {
  std::string socket;
  bool dds = false;
  std::string target;  ///< --dds: one daemon's namespace
  int expect = 0;      ///< --dds: end discovery once this many daemons are found
  std::string cmd;
  std::vector<std::string> fields;
  int count = 0;
  bool progress = false;    ///< subscribe: one human line per telemetry event instead of JSON
  bool until_done = false;  ///< subscribe: exit when a play ends (holding, idle or fault after moving)
  double timeout_s = 60.0;
  CLI::App* command = nullptr;

  void add_to(CLI::App& app);
  [[nodiscard]] int run() const;

 private:
  [[nodiscard]] int run_socket(const std::string& line) const;
  [[nodiscard]] int run_dds(const std::string& line) const;
};
}  // namespace qservo::app
