// Teach-in end to end (issue 12): a real qservod driving a real qservo-sim over Modbus TCP on
// loopback, jogged, recorded and saved through the control socket, the saved program checked
// by `qservo check` and played back; the daemon's trace says where the drive really went.
//
// "Reproduces a pose" is measured as the closest approach of the measured path to it: the
// distance from the pose to the polyline of measured orientations (each step between trace
// rows subdivided along its arc), over the rows near the key's time. Along the path the
// drive lags its plan by a few milliseconds; across it, it does not.
#include <gtest/gtest.h>
#include <signal.h>

#include <fstream>

#include "daemon/wire_fixture.hpp"
#include "qservo/config/program_file.hpp"
#include "qservo/joints/kinematics.hpp"
#include "support/process.hpp"

namespace qservo::test {
namespace {
using nlohmann::json;
using namespace std::chrono_literals;

const std::string& kGimbal = kGimbalFile;

KinematicChain gimbal_chain() {
  auto cfg = host::load_device_file(kGimbal);
  if (!cfg) throw std::runtime_error(cfg.error().what());
  auto chain = KinematicChain::build(cfg->model);
  if (!chain) throw std::runtime_error(chain.error().what());
  return *chain;
}

Quat quat_of(const json& q) {
  return Quat(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>()).normalized();
}

Quat pose_at(const KinematicChain& chain, const std::vector<double>& deg) {
  JointVector x = JointVector::Zero(chain.axis_count());
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = deg[static_cast<std::size_t>(i)] * kRadPerDeg;
  return chain.forward(x);
}

/// A request that must succeed (a stall's "no reply" fault reset, as an operator would).
json ask_ok(Daemon& d, const json& request) {
  const json r = ask_resetting_stalls(d, request);
  EXPECT_TRUE(r.value("ok", false)) << request.dump() << " -> " << r.dump();
  return r;
}

/// Waits until the daemon is idle with a measured pose (status joints_deg) to record.
void wait_measured(Daemon& d) {
  json s;
  for (int tries = 0; tries < 200; ++tries) {
    s = d.ask({{"cmd", "status"}});
    if (s.value("state", "") == "idle" && s.contains("joints_deg") && s["joints_deg"].is_array() &&
        !s["joints_deg"].empty() && s["joints_deg"][0].is_number())
      return;
    std::this_thread::sleep_for(50ms);
  }
  ADD_FAILURE() << "no measured pose: " << s.dump();
}

/// Jogs the joints at `dps` for `seconds` as an operator holding a stick would (a fresh jog
/// every 100 ms, dead-man 300 ms), lets go, and waits until the device holds still.
void jog_for(Daemon& d, const std::vector<double>& dps, double seconds) {
  SocketClient c(d.socket);
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  (void)ask_ok(d, {{"cmd", "jog"}, {"joints_dps", dps}, {"timeout_ms", 300}});
  while (std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(100ms);
    (void)c.request({{"cmd", "jog"}, {"joints_dps", dps}, {"timeout_ms", 300}});
  }
  (void)c.request({{"cmd", "jog"}, {"joints_dps", std::vector<double>(dps.size(), 0.0)}});
  const json s = d.wait_state("holding", 10);
  ASSERT_EQ(s.value("state", ""), "holding") << s.dump();
  std::this_thread::sleep_for(300ms);  // the axes settle onto the last setpoint
}

/// Loads and plays a program file to its end; returns the final status.
json play(Daemon& d, const std::string& path) {
  (void)ask_ok(d, {{"cmd", "load"}, {"path", path}});
  (void)ask_ok(d, {{"cmd", "start"}});
  json s = d.wait_state("playing", 20);
  EXPECT_EQ(s.value("state", ""), "playing") << s.dump();
  s = d.wait_state("holding", 60);
  EXPECT_EQ(s.value("last_result", ""), "completed") << s.dump();
  return s;
}

/// The closest approach to q [rad] of the path through rows [from, to) of `joints_deg` (the
/// trace's measured or commanded angles).
double closest_approach(const KinematicChain& chain, const std::vector<std::vector<double>>& joints_deg,
                        std::size_t from, std::size_t to, const Quat& q) {
  double best = 4.0;
  for (std::size_t k = from; k < to && k < joints_deg.size(); ++k) {
    const Quat a = pose_at(chain, joints_deg[k]);
    best = std::min(best, angle_between(a, q));
    if (k + 1 >= to || k + 1 >= joints_deg.size()) break;
    const Quat b = pose_at(chain, joints_deg[k + 1]);
    for (int s = 1; s < 32; ++s) best = std::min(best, angle_between(a.slerp(s / 32.0, b), q));
  }
  return best;
}

TEST(TeachOverTcp, JogRecordSaveRunReproducesEveryRecordedPose) {
  SimPeer sim(SimWire::kTcp, kGimbal);
  Daemon d(gimbal_over_tcp(sim));
  const KinematicChain chain = gimbal_chain();
  wait_measured(d);
  ASSERT_FALSE(HasFailure());
  // Four poses: where the device is, then three jogged to; the first and third hold (0.3 s,
  // 0.5 s), the second is passed through.
  std::vector<Quat> recorded;
  recorded.push_back(quat_of(ask_ok(d, {{"cmd", "record"}, {"hold", 0.3}})["quat"]));
  jog_for(d, {30, 0, 0}, 1.0);
  recorded.push_back(quat_of(ask_ok(d, {{"cmd", "record"}})["quat"]));
  jog_for(d, {0, 12, -20}, 1.0);
  recorded.push_back(quat_of(ask_ok(d, {{"cmd", "record"}, {"hold", 0.5}})["quat"]));
  jog_for(d, {-45, -6, 10}, 1.0);
  const json last = ask_ok(d, {{"cmd", "record"}});
  recorded.push_back(quat_of(last["quat"]));
  if (HasFailure()) return;
  EXPECT_EQ(last.value("keyframe", -1), 3);
  // Each pose really differs from the one before (the jogs moved the device).
  for (std::size_t k = 1; k < recorded.size(); ++k) EXPECT_GT(angle_between(recorded[k - 1], recorded[k]), 0.1);

  const std::string saved = d.device.dir() + "/taught.yaml";
  const json s = ask_ok(d, {{"cmd", "save"}, {"path", saved}});
  EXPECT_EQ(s.value("keyframes", 0), 4) << s.dump();
  EXPECT_EQ(s.value("path", ""), saved);
  const auto check = run_process(std::string(QSERVO_CLI) + " check " + saved + " --device " + kGimbal);
  EXPECT_EQ(check.exit_code, 0) << check.output;
  const auto program = host::load_program_file(saved);
  ASSERT_TRUE(program) << program.error().what();
  ASSERT_EQ(program->keyframes.size(), 4u);
  EXPECT_EQ(program->name, "taught");
  for (std::size_t k = 0; k < 4; ++k)
    EXPECT_LT(angle_between(program->keyframes[k].q, recorded[k]) * kDegPerRad, 1e-5) << "key " << k << " as saved";

  // `qservo run` plays the saved file too (on the in-process simulated gimbal).
  const TempFile sim_device(Daemon::sim_gimbal(), "sim.yaml");
  const auto run = run_process(std::string(QSERVO_CLI) + " run " + saved + " --device " + sim_device.path());
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("result: completed"), std::string::npos) << run.output;

  // Away from the last pose, then play the saved program back.
  jog_for(d, {20, 10, 0}, 0.8);
  const std::size_t rows_before = read_trace(d.trace).size();
  (void)play(d, saved);
  std::this_thread::sleep_for(500ms);
  EXPECT_EQ(d.process->stop(SIGTERM, 20s), 0);
  const Trace tr = read_trace(d.trace);
  const std::size_t first = tr.first("playing", rows_before);
  ASSERT_LT(first, tr.size());
  std::size_t end = first;
  while (end < tr.size() && tr.state[end] == "playing") ++end;
  const std::size_t rest_end = std::min(tr.size(), end + 100);  // holding at the last pose
  for (std::size_t k = 0; k < 4; ++k) {
    const Keyframe& key = program->keyframes[k];
    // The first key is where the approach ends, so its rows count too.
    std::size_t from = k == 0 ? first - std::min<std::size_t>(first, 50) : first, to = first;
    while (from < end && tr.program_t[from] < key.t_s - 0.3) ++from;
    to = from;
    while (to < end && tr.program_t[to] <= key.t_s + key.hold_s + 0.3) ++to;
    if (k == 3) to = rest_end;
    const double miss = closest_approach(chain, tr.fb, from, to, recorded[k]) * kDegPerRad;
    std::printf("key %zu (t %.2f s): measured path within %.5f deg of the recorded pose\n", k, key.t_s, miss);
    EXPECT_LE(miss, 0.01) << "key " << k;
  }
  expect_within_limits(tr, kGimbal, rows_before);
}

TEST(TeachOverTcp, ALiveRecordedMoveReplaysWithinTheStatedTolerance) {
  SimPeer sim(SimWire::kTcp, kGimbal);
  Daemon d(gimbal_over_tcp(sim));
  const KinematicChain chain = gimbal_chain();
  wait_measured(d);
  ASSERT_FALSE(HasFailure());
  const json began = ask_ok(d, {{"cmd", "record"}, {"live", true}});
  ASSERT_TRUE(began.value("live", false));
  // A hand-made move: a pan, a combined pan and tilt, a rest, a roll back.
  jog_for(d, {25, 0, 0}, 0.8);
  jog_for(d, {-15, 8, 20}, 1.2);
  std::this_thread::sleep_for(500ms);
  jog_for(d, {0, -10, 0}, 0.6);
  const json ended = ask_ok(d, {{"cmd", "record"}, {"live", false}});
  if (HasFailure()) return;
  std::printf("live recording: %s\n", ended.dump().c_str());
  EXPECT_GT(ended.value("samples", 0), 200);
  EXPECT_LT(ended.value("keys", 1000), ended.value("samples", 0) / 5) << "reduced";
  EXPECT_LE(ended.value("max_error_deg", 1.0), 0.05);
  const std::string saved = d.device.dir() + "/live.yaml";
  const json s = ask_ok(d, {{"cmd", "save"}, {"path", saved}});
  ASSERT_TRUE(s.contains("tolerance_deg")) << s.dump();
  const double stated = s["tolerance_deg"].get<double>();
  std::printf("saved: %s\n", s.dump().c_str());
  EXPECT_LE(stated, 0.05);
  EXPECT_NE(read_text(saved).find("tolerance"), std::string::npos) << "the file states its tolerance";
  const auto check = run_process(std::string(QSERVO_CLI) + " check " + saved + " --device " + kGimbal);
  EXPECT_EQ(check.exit_code, 0) << check.output;

  jog_for(d, {-20, 0, 10}, 0.8);
  const std::size_t rows_before = read_trace(d.trace).size();
  (void)play(d, saved);
  EXPECT_EQ(d.process->stop(SIGTERM, 20s), 0);
  const Trace tr = read_trace(d.trace);
  // The recording: the measured rows from its first pose kept to its last (the reply gives
  // them on the trace's clock).
  const double t_from = ended["from_t"].get<double>(), t_to = ended["to_t"].get<double>();
  std::size_t rec_from = 0;
  while (rec_from < tr.size() && tr.t[rec_from] < t_from - 1e-6) ++rec_from;
  ASSERT_LT(rec_from, tr.size());
  EXPECT_NEAR(tr.t[rec_from], t_from, 1e-5);
  std::size_t rec_to = rec_from;
  while (rec_to < tr.size() && tr.t[rec_to] <= t_to + 1e-6) ++rec_to;
  ASSERT_GT(rec_to - rec_from, 200u);
  // The replay: the playing rows.
  const std::size_t first = tr.first("playing", rows_before);
  ASSERT_LT(first, tr.size());
  std::size_t end = first;
  while (end < tr.size() && tr.state[end] == "playing") ++end;
  const std::size_t rest_end = std::min(tr.size(), end + 100);
  // A recorded pose between keys i and i + 1 (of the saved file) is compared with the replay
  // over keys i - 1 to i + 2 (the trace's keyframe column): the saved program may be retimed
  // (playback stretches time where the recorded move was at a limit), so times do not match,
  // keys do.
  const auto program = host::load_program_file(saved);
  ASSERT_TRUE(program) << program.error().what();
  const auto& keys = program->keyframes;
  const int last_key = static_cast<int>(keys.size()) - 1;
  double worst = 0.0, worst_at = 0.0, measured_worst = 0.0;
  for (std::size_t k = rec_from; k < rec_to; k += 2) {
    if (tr.io[k] != "ok") continue;
    const double tau = tr.t[k] - tr.t[rec_from];  // the recorded move's own time of this pose
    int i = 0;
    while (i < last_key && keys[static_cast<std::size_t>(i + 1)].t_s <= tau) ++i;
    // The first key is where the approach ends, so its rows count too.
    std::size_t from = i == 0 ? first - std::min<std::size_t>(first, 50) : first;
    while (from < end && from >= first && tr.keyframe[from] < i - 1) ++from;
    std::size_t to = from;
    while (to < end && tr.keyframe[to] <= i + 2) ++to;
    if (i + 2 >= last_key) to = rest_end;
    const Quat pose = pose_at(chain, tr.fb[k]);
    const double miss = closest_approach(chain, tr.cmd, from, to, pose) * kDegPerRad;
    if (miss > worst) {
      worst = miss;
      worst_at = tau;
    }
    measured_worst = std::max(measured_worst, closest_approach(chain, tr.fb, from, to, pose) * kDegPerRad);
  }
  // The commanded replay is the product's part and is held to the stated tolerance; the
  // measured replay adds the simulated drive's tracking, which a stall of the loaded machine
  // in mid-move (docs/reference/targets.md: ~120 ms) can spoil, so it is reported, not held.
  std::printf(
      "replay commanded within %.4f deg of the recorded path (worst at %.2f s), measured within %.4f deg; "
      "stated tolerance %.4f deg\n",
      worst, worst_at, measured_worst, stated);
  EXPECT_LE(worst, stated) << "at " << worst_at << " s";
  expect_within_limits(tr, kGimbal, rows_before);
}

}  // namespace
}  // namespace qservo::test
