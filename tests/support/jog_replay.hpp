#pragma once
// Replays a recorded HID report stream (tests/data/jog/README.md describes the format) through
// the jog ReportSource port on a simulated clock: a report is readable once the clock has
// reached its time stamp; a `gone` line makes the source vanish from its time on.
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "qservo/jog/jog_settings.hpp"
#include "qservo/jog/report_source.hpp"

namespace qservo::test {

struct JogRecord {
  double t_s = 0.0;
  std::vector<std::uint8_t> bytes;
  bool gone = false;
  std::string reason;
};

struct JogRecording {
  jog::UsbId device;
  std::vector<JogRecord> records;
};

/// Parses a recording; a malformed line fails the test (ADD_FAILURE) with its number.
inline JogRecording read_jog_recording(const std::string& path) {
  JogRecording rec;
  std::ifstream in(path);
  if (!in) ADD_FAILURE() << "cannot open " << path;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    std::string first;
    words >> first;
    if (first == "device") {
      std::string id;
      words >> id;
      const auto sel = jog::parse_device_selector(id);
      if (!sel || sel->kind != jog::DeviceSelector::Kind::kUsbId) ADD_FAILURE() << path << ":" << number << ": bad id";
      if (sel) rec.device = sel->id;
      continue;
    }
    JogRecord r;
    r.t_s = std::stod(first) / 1000.0;
    std::string word;
    while (words >> word) {
      if (word == "gone") {
        r.gone = true;
        std::getline(words, r.reason);
        r.reason.erase(0, r.reason.find_first_not_of(' '));
        break;
      }
      if (word.size() != 2) ADD_FAILURE() << path << ":" << number << ": '" << word << "' is not a hex byte";
      r.bytes.push_back(static_cast<std::uint8_t>(std::stoul(word, nullptr, 16)));
    }
    rec.records.push_back(std::move(r));
  }
  return rec;
}

/// The port over a recording; `now_s` is the simulated clock the test advances.
class ReplaySource final : public jog::ReportSource {
 public:
  ReplaySource(JogRecording recording, const double& now_s) : rec_(std::move(recording)), now_s_(now_s) {}

  jog::ReadResult read(std::span<std::uint8_t> buffer, std::chrono::milliseconds) noexcept override {
    if (next_ >= rec_.records.size() || rec_.records[next_].t_s > now_s_) return {jog::ReadStatus::kTimeout, 0, {}};
    const JogRecord& r = rec_.records[next_];
    if (r.gone) return {jog::ReadStatus::kGone, 0, r.reason};  // final: next_ stays here
    ++next_;
    const std::size_t n = std::min(r.bytes.size(), buffer.size());
    std::copy_n(r.bytes.begin(), n, buffer.begin());
    return {jog::ReadStatus::kReport, n, {}};
  }
  std::string_view name() const noexcept override { return "replay"; }

 private:
  JogRecording rec_;
  const double& now_s_;
  std::size_t next_ = 0;
};

}  // namespace qservo::test
