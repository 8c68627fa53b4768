#pragma once
// What leaves the loop, turned into what people and scripts read
// (docs/reference/trace-and-summary.md): the trace CSV, the run summary, and the status fields.
// All of it runs on the telemetry thread, never on the control thread.
//
//  - Trace: header `t,state,` then `<axis>_cmd_deg,<axis>_fb_deg` per axis, then
//    `pointing_error_deg,late_us,exchange_us,io`, then `program_t,keyframe`; one row per
//    cycle. pointing_error_deg is empty outside the playing phase.
//  - Summary: tracking over the playing samples; timing over every cycle, in fixed 1 µs
//    histograms (a daemon left running for a season keeps constant memory).
#include <array>
#include <cstdint>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "qservo/device/device_model.hpp"
#include "qservo/runtime/loop_types.hpp"

namespace qservo::runtime {

/// Percentiles of non-negative microsecond values at 1 µs resolution up to 100 ms (the maximum exact).
class Histogram {
 public:
  Histogram();
  void add(double us) noexcept;
  [[nodiscard]] double percentile(double p) const noexcept;  ///< p in [0, 1]
  [[nodiscard]] double max() const noexcept { return max_; }
  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }

 private:
  std::vector<std::uint64_t> bins_;
  std::uint64_t count_ = 0;
  double max_ = 0.0;
};

class TraceWriter {
 public:
  /// Opens (truncates) the file and writes the header. ok() says whether it could.
  TraceWriter(const std::string& path, const DeviceModel& model);
  [[nodiscard]] bool ok() const noexcept { return static_cast<bool>(out_); }
  void write(const CycleRecord& r);
  void flush() { out_.flush(); }

 private:
  std::ofstream out_;
};

/// The status fields (docs/reference/control-socket.md `status`) of one record.
[[nodiscard]] nlohmann::json status_json(const CycleRecord& r, const DeviceModel& model, const std::string& program);

/// A fault as one line: "device fault: watchdog (code 1)", "link lost", and for a device of
/// one drive per axis where it sits: "device fault: drive fault (code 4) on axis a2 (unit 2),
/// error code 0x7305". `axis_names` (may be empty) names the detail's axis.
[[nodiscard]] std::string describe_fault(FaultCause cause, FaultCode code, const FaultDetail& detail = {},
                                         const std::vector<std::string>& axis_names = {});

class RunSummary {
 public:
  void add(const CycleRecord& r);
  /// result: "completed", "stopped" or "fault" (docs/reference/control-socket.md); the other fields as named there.
  [[nodiscard]] nlohmann::json to_json() const;
  /// The same, for a terminal: a few aligned lines.
  [[nodiscard]] std::string text() const;
  [[nodiscard]] const std::vector<std::string>& faults() const noexcept { return faults_; }
  [[nodiscard]] std::uint64_t cycles() const noexcept { return cycles_; }
  [[nodiscard]] PlayResult result() const noexcept;
  void set_program(const std::string& name) { program_ = name; }
  /// The axes' names, for the faults' text.
  void set_axis_names(std::vector<std::string> names) { axis_names_ = std::move(names); }

 private:
  std::uint64_t cycles_ = 0;
  double first_t_ = 0.0, last_t_ = 0.0;
  double sum_sq_ = 0.0, max_err_ = 0.0;
  std::uint64_t playing_samples_ = 0;
  Histogram late_, exchange_, compute_;
  std::uint64_t deadline_misses_ = 0, missed_replies_ = 0, dropped_ = 0;
  std::vector<std::string> faults_;
  FaultCause last_cause_ = FaultCause::kNone;
  PlayResult last_result_ = PlayResult::kNone;
  bool ended_in_fault_ = false;
  bool has_start_error_ = false;
  double start_error_s_ = 0.0;
  std::string program_;
  std::vector<std::string> axis_names_;
};

}  // namespace qservo::runtime
