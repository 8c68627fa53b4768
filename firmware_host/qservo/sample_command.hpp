#pragma once
#include <CLI/App.hpp>
#include <string>

namespace qservo::app {
/// Most rows `qservo sample` writes unless --max-rows says otherwise: ~1 GB of CSV, 2 h 46 min
/// at 1 kHz. The rows are streamed, so the cap bounds time and disk, not memory: without it a
/// long program at a high rate (10^6 s at 10^6 Hz is 10^12 rows) would write for days.
inline constexpr double kDefaultMaxSampleRows = 10'000'000;

/// `qservo sample PROGRAM --rate HZ [--method M] [--max-rows N]`: the trajectory as CSV on stdout.
struct SampleCommand {
  std::string program;
  double rate_hz = 100.0;
  std::string method;
  double max_rows = kDefaultMaxSampleRows;
  CLI::App* command = nullptr;

  void add_to(CLI::App& app);
  [[nodiscard]] int run() const;
};
}  // namespace qservo::app
