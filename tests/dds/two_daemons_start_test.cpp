// Issue 13, "Done when": two qservod --dds on two simulated devices, started by one
// `qservo ctl --dds start at=...`, begin moving within 2 periods of each other (from their
// /NS/joint_states stamps), and each reports its start error in `status`.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "daemon/daemon_fixture.hpp"
#include "dds/dds_participant.hpp"
#include "qservo/base/units.hpp"
#include "qservo/dds/ros_names.hpp"
#include "qservo_ros2.h"
#include "support/process.hpp"

namespace qservo::test {
namespace {

constexpr int kRateHz = 100;  // the device's rate, and the telemetry's (--dds-rate-hz)

double realtime_now_s() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct JointSample {
  double stamp_s = 0;
  std::vector<double> position_rad;
};

/// Records /NS/joint_states of several namespaces on a thread of its own.
class JointStateRecorder {
 public:
  explicit JointStateRecorder(const std::vector<std::string>& namespaces) : streams_(namespaces.size()) {
    waitset_ = dds_create_waitset(pp_.get());
    stop_ = dds_create_guardcondition(pp_.get());
    dds_waitset_attach(waitset_, stop_, 0);
    for (const std::string& ns : namespaces) {
      readers_.push_back(pp_.reader(&sensor_msgs_msg_dds__JointState__desc, ros::topic_name(ns, "joint_states")));
      dds_waitset_attach(waitset_, dds_create_readcondition(readers_.back(), DDS_ANY_STATE), 0);
    }
    thread_ = std::thread([this] { run(); });
  }
  ~JointStateRecorder() {
    dds_set_guardcondition(stop_, true);
    thread_.join();
  }
  JointStateRecorder(const JointStateRecorder&) = delete;
  JointStateRecorder& operator=(const JointStateRecorder&) = delete;

  std::vector<JointSample> stream(std::size_t i) {
    std::lock_guard<std::mutex> lock(mutex_);
    return streams_[i];
  }
  /// Waits until every stream has a sample stamped at or after `t_s` (or `timeout`).
  bool wait_until_all_past(double t_s, std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (std::all_of(streams_.begin(), streams_.end(),
                        [&](const auto& s) { return !s.empty() && s.back().stamp_s >= t_s; }))
          return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }

 private:
  void run() {
    for (;;) {
      if (dds_waitset_wait(waitset_, nullptr, 0, DDS_SECS(60)) < 0) return;
      bool stop = false;
      if (dds_read_guardcondition(stop_, &stop) == DDS_RETCODE_OK && stop) return;
      for (std::size_t i = 0; i < readers_.size(); ++i) {
        void* samples[16] = {};
        dds_sample_info_t infos[16];
        const dds_return_t n = dds_take(readers_[i], samples, infos, 16, 16);
        std::lock_guard<std::mutex> lock(mutex_);
        for (dds_return_t k = 0; k < n; ++k) {
          if (!infos[k].valid_data) continue;
          const auto* js = static_cast<const sensor_msgs_msg_dds__JointState_*>(samples[k]);
          JointSample s;
          s.stamp_s = js->header.stamp.sec + 1e-9 * js->header.stamp.nanosec;
          s.position_rad.assign(js->position._buffer, js->position._buffer + js->position._length);
          streams_[i].push_back(std::move(s));
        }
        if (n > 0) dds_return_loan(readers_[i], samples, n);
      }
    }
  }

  TestParticipant pp_;
  dds_entity_t waitset_ = 0, stop_ = 0;
  std::vector<dds_entity_t> readers_;
  std::mutex mutex_;
  std::vector<std::vector<JointSample>> streams_;
  std::thread thread_;
};

/// The stamp of the first sample after `reference_s` whose position has left the pose held at
/// `reference_s` (the last sample stamped at or before it) by more than `threshold_deg` on any
/// axis; nothing when it never does.
std::optional<double> motion_onset(const std::vector<JointSample>& s, double reference_s, double threshold_deg) {
  std::size_t ref = s.size();
  for (std::size_t k = 0; k < s.size() && s[k].stamp_s <= reference_s; ++k) ref = k;
  if (ref == s.size()) return std::nullopt;
  for (std::size_t k = ref + 1; k < s.size(); ++k)
    for (std::size_t i = 0; i < s[k].position_rad.size() && i < s[ref].position_rad.size(); ++i)
      if (std::abs(s[k].position_rad[i] - s[ref].position_rad[i]) * kDegPerRad > threshold_deg) return s[k].stamp_s;
  return std::nullopt;
}

std::vector<nlohmann::json> json_lines(const std::string& text) {
  std::vector<nlohmann::json> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line.front() == '{') out.push_back(nlohmann::json::parse(line, nullptr, false));
  return out;
}

TEST(TwoDaemonsOverDds, OneStartAtMovesBothWithinTwoPeriodsAndEachReportsItsStartError) {
  enter_test_dds_environment();
  const std::string device = with_rate(Daemon::sim_gimbal(), kRateHz);
  const std::string program = std::string(QSERVO_CONFIG_DIR) + "/programs/demo.yaml";
  auto args = [&](const std::string& ns) {
    return std::vector<std::string>{"--dds",         "--no-realtime",         "--ros-namespace", ns,
                                    "--dds-rate-hz", std::to_string(kRateHz), "--program",       program};
  };
  Daemon a(device, args("cam_a")), b(device, args("cam_b"));
  ASSERT_EQ(a.wait_state("idle", 20).value("state", ""), "idle");
  ASSERT_EQ(b.wait_state("idle", 20).value("state", ""), "idle");

  JointStateRecorder rec({"cam_a", "cam_b"});
  ASSERT_TRUE(rec.wait_until_all_past(realtime_now_s(), std::chrono::seconds(20))) << "no joint_states from both";

  char at_text[32];
  const double at = std::round((realtime_now_s() + 3.0) * 1e3) / 1e3;
  std::snprintf(at_text, sizeof at_text, "%.3f", at);
  const ProcessResult start =
      run_process(std::string(QSERVO_CLI) + " ctl --dds --expect 2 --timeout 20 start at=" + at_text);
  ASSERT_EQ(start.exit_code, 0) << start.output;
  const auto started = json_lines(start.output);
  ASSERT_EQ(started.size(), 2u) << start.output;
  EXPECT_EQ(started[0].value("ns", ""), "cam_a");
  EXPECT_EQ(started[1].value("ns", ""), "cam_b");

  // Both streams well into the play (the program's first key is 2 s away).
  ASSERT_TRUE(rec.wait_until_all_past(at + 1.0, std::chrono::seconds(30))) << "joint_states stopped";
  const double period = 1.0 / kRateHz;
  // The pose each holds at the first keyframe, half a second before `at` (after the approach).
  const auto onset_a = motion_onset(rec.stream(0), at - 0.5, 2e-3);
  const auto onset_b = motion_onset(rec.stream(1), at - 0.5, 2e-3);
  ASSERT_TRUE(onset_a && onset_b) << "a stream never moved";
  const double difference = *onset_b - *onset_a;
  EXPECT_LE(std::abs(difference), 2 * period)
      << "onsets " << *onset_a - at << " s and " << *onset_b - at << " s after at";

  const ProcessResult status = run_process(std::string(QSERVO_CLI) + " ctl --dds --expect 2 --timeout 20 status");
  EXPECT_EQ(status.exit_code, 0) << status.output;
  const auto statuses = json_lines(status.output);
  ASSERT_EQ(statuses.size(), 2u) << status.output;
  std::vector<double> start_error(2, std::nan(""));
  for (std::size_t i = 0; i < 2; ++i) {
    ASSERT_TRUE(statuses[i].contains("start_error_s") && statuses[i]["start_error_s"].is_number())
        << statuses[i].dump();
    start_error[i] = statuses[i]["start_error_s"].get<double>();
  }
  std::printf(
      "synchronised start over DDS (%d Hz): start_error_s cam_a %.6f, cam_b %.6f; motion onset cam_a %+.4f s, "
      "cam_b %+.4f s after at; onset difference %.4f s (%.2f periods, limit 2)\n",
      kRateHz, start_error[0], start_error[1], *onset_a - at, *onset_b - at, difference, difference / period);
  (void)a.process->stop(SIGTERM, std::chrono::seconds(10));
  (void)b.process->stop(SIGTERM, std::chrono::seconds(10));
}

}  // namespace
}  // namespace qservo::test
