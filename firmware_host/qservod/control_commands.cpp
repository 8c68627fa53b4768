#include "control_commands.hpp"

#include <spdlog/spdlog.h>
#include <stdlib.h>
#include <time.h>
#include <unistd.h>

#include <cmath>
#include <fstream>

#include "qservo/base/units.hpp"
#include "qservo/config/program_file.hpp"

namespace qservo::daemon {
namespace {

using nlohmann::json;

json ok_reply() { return json{{"ok", true}}; }
json refused(const std::string& why) { return json{{"ok", false}, {"error", why}}; }

double realtime_now_s() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

// Replaces every occurrence of the temporary file's name in a loader message.
std::string rename_source(std::string message, const std::string& from, const std::string& to) {
  for (std::size_t at = message.find(from); at != std::string::npos; at = message.find(from, at + to.size()))
    message.replace(at, from.size(), to);
  return message;
}

}  // namespace

Expected<Program> program_from_json(const json& program) {
  // JSON is YAML: the program file loader reads the mapping with the same rules and messages.
  char path[] = "/tmp/qservod-program-XXXXXX.yaml";
  const int fd = mkstemps(path, 5);
  if (fd < 0) return fail("program: cannot stage the program for the loader");
  close(fd);
  {
    std::ofstream out(path, std::ios::trunc);
    out << program.dump(-1, ' ', false, json::error_handler_t::replace) << "\n";
  }
  auto loaded = host::load_program_file(path);
  unlink(path);
  if (!loaded) return fail(rename_source(loaded.error().what(), path, "program"));
  return loaded;
}

ControlCommands::ControlCommands(runtime::Session& session)
    : session_(&session), recorder_(session.chain(), session.config().model) {
  listener_id_ = session_->add_listener([this](const runtime::CycleRecord& r) {
    if (!live_.load(std::memory_order_acquire) || !r.feedback_valid || r.io != IoResult::kOk) return;
    JointVector x = JointVector::Zero(r.axis_count);
    for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = r.feedback_rad[static_cast<std::size_t>(i)];
    std::lock_guard<std::mutex> lock(recorder_mutex_);
    recorder_.add_live_sample(r.t_s, x);
  });
}

ControlCommands::~ControlCommands() { session_->remove_listener(listener_id_); }

json ControlCommands::outcome_reply(std::optional<runtime::CommandOutcome> outcome) {
  if (!outcome) return refused("the control loop did not answer");
  if (*outcome != runtime::CommandOutcome::kAccepted) return refused(runtime::to_string(*outcome));
  return ok_reply();
}

json ControlCommands::simple(runtime::CommandKind kind) {
  runtime::LoopCommand c;
  c.kind = kind;
  json reply = outcome_reply(session_->submit(c));
  if (reply["ok"].get<bool>()) reply["state"] = session_->status()["state"];
  return reply;
}

json ControlCommands::load(const json& body) {
  const bool retime = body.contains("retime") && body["retime"].get<bool>();
  if (body.contains("path")) {
    const std::string path = body["path"].get<std::string>();
    return load_plan(host::load_program_file(path), retime, path);
  }
  return load_plan(program_from_json(body["program"]), retime, "socket");
}

json ControlCommands::load_path(const std::string& path, bool retime) {
  std::lock_guard<std::mutex> serial(serial_mutex_);
  return load_plan(host::load_program_file(path), retime, path);
}

json ControlCommands::load_program(const Program& program, bool retime, const std::string& source) {
  std::lock_guard<std::mutex> serial(serial_mutex_);
  return load_plan(program, retime, source);
}

json ControlCommands::go_to_joints(const JointVector& target_rad, double duration_s) {
  std::lock_guard<std::mutex> serial(serial_mutex_);
  runtime::LoopCommand c;
  c.kind = runtime::CommandKind::kGoto;
  for (Eigen::Index i = 0; i < target_rad.size() && i < static_cast<Eigen::Index>(kMaxJoints); ++i)
    c.target_rad[static_cast<std::size_t>(i)] = target_rad[i];
  c.duration_s = duration_s;
  json reply = outcome_reply(session_->submit(c));
  if (reply["ok"].get<bool>()) {
    json target = json::array();
    for (Eigen::Index i = 0; i < target_rad.size(); ++i) target.push_back(target_rad[i] * kDegPerRad);
    reply["target_deg"] = target;
  }
  return reply;
}

json ControlCommands::load_plan(const Expected<Program>& program, bool retime, const std::string& source) {
  if (!program) return refused(program.error().what());
  const runtime::PlanResult plan = session_->prepare(*program, retime, source);
  if (!plan.ok()) {
    json r = refused(plan.refusal.message);
    r["violations"] = plan.refusal.violations;
    return r;
  }
  json reply = outcome_reply(session_->load(plan.plan));
  if (reply["ok"].get<bool>()) {
    reply["program"] = plan.plan->name;
    reply["duration"] = plan.plan->duration_s;
    reply["retimed"] = plan.plan->retimed;
    spdlog::info("loaded {} ({}, {:.3f} s{})", plan.plan->name, source, plan.plan->duration_s,
                 plan.plan->retimed ? ", retimed" : "");
  }
  return reply;
}

json ControlCommands::start(const json& body) {
  runtime::LoopCommand c;
  c.kind = runtime::CommandKind::kStart;
  double at = 0.0;
  if (body.contains("at")) {
    at = body["at"].get<double>();
    c.has_start_at = true;
    c.start_at_ns = runtime::Session::realtime_to_monotonic_ns(at);
    const double ahead = at - realtime_now_s();
    if (ahead < 0.0)
      spdlog::warn("start at {:.3f}: already {:.3f} s in the past; starting after the approach", at, -ahead);
  }
  json reply = outcome_reply(session_->submit(c));
  if (reply["ok"].get<bool>() && c.has_start_at) {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_at_ = true;
    at_realtime_s_ = at;
    at_monotonic_ns_ = c.start_at_ns;
    reply["at"] = at;
  }
  return reply;
}

void ControlCommands::recheck_start_at() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!pending_at_) return;
  const runtime::CycleRecord r = session_->latest();
  if (r.state != runtime::LoopState::kApproaching) {
    if (r.has_start_error && r.state == runtime::LoopState::kPlaying)
      spdlog::info("synchronised start: began {:.3f} ms after `at`", r.start_error_s * 1e3);
    pending_at_ = false;
    return;
  }
  const std::int64_t now_mapping = runtime::Session::realtime_to_monotonic_ns(at_realtime_s_);
  const std::int64_t shift = now_mapping - at_monotonic_ns_;
  if (std::llabs(shift) > 1'000'000) {  // 1 ms: a clock step (or a slew this large) since the last check
    spdlog::warn("CLOCK_REALTIME stepped by {:.3f} ms while waiting to start; moving the deadline",
                 static_cast<double>(shift) * 1e-6);
    runtime::LoopCommand c;
    c.kind = runtime::CommandKind::kSetStartAt;
    c.has_start_at = true;
    c.start_at_ns = now_mapping;
    if (session_->submit(c)) at_monotonic_ns_ = now_mapping;
  }
}

json ControlCommands::go_to(const json& body) {
  json key = json::object();
  for (auto it = body.begin(); it != body.end(); ++it)
    if (it.key() != "cmd" && it.key() != "duration") key[it.key()] = it.value();
  key["t"] = 0.0;
  key["hold"] = 1.0;
  json program = {{"name", "goto"}, {"keyframes", json::array({key})}};
  auto parsed = program_from_json(program);
  if (!parsed) return refused(rename_source(parsed.error().what(), "keyframes[0].", ""));
  const Quat q = parsed->keyframes.front().q;
  const KinematicChain& chain = session_->chain();
  const runtime::CycleRecord now = session_->latest();
  JointVector reference = JointVector::Zero(chain.axis_count());
  for (Eigen::Index i = 0; i < chain.axis_count(); ++i)
    reference[i] = now.feedback_valid ? now.feedback_rad[static_cast<std::size_t>(i)] : 0.0;
  const IkSolution ik = chain.solve(q, reference);
  if (ik.status == IkStatus::kOutsideTravel) return refused("goto: that orientation is outside the device's travel");
  runtime::LoopCommand c;
  c.kind = runtime::CommandKind::kGoto;
  for (Eigen::Index i = 0; i < chain.axis_count(); ++i) c.target_rad[static_cast<std::size_t>(i)] = ik.joints_rad[i];
  c.duration_s = body.contains("duration") ? body["duration"].get<double>() : 0.0;
  json reply = outcome_reply(session_->submit(c));
  if (reply["ok"].get<bool>()) {
    json target = json::array();
    for (Eigen::Index i = 0; i < chain.axis_count(); ++i) target.push_back(ik.joints_rad[i] * kDegPerRad);
    reply["target_deg"] = target;
  }
  return reply;
}

json ControlCommands::jog(const json& body) {
  const KinematicChain& chain = session_->chain();
  runtime::LoopCommand c;
  c.kind = runtime::CommandKind::kJog;
  c.jog_world = body.contains("world_dps");
  const json& rates = c.jog_world ? body["world_dps"] : body["joints_dps"];
  if (!c.jog_world && rates.size() != static_cast<std::size_t>(chain.axis_count()))
    return refused("joints_dps: expected " + std::to_string(chain.axis_count()) + " rates, one per axis");
  for (std::size_t i = 0; i < rates.size(); ++i) c.jog[i] = rates[i].get<double>() * kRadPerDeg;
  c.jog_timeout_s = body.value("timeout_ms", 250.0) * 1e-3;
  json reply = outcome_reply(session_->submit(c));
  if (reply["ok"].get<bool>()) reply["state"] = session_->status()["state"];
  return reply;
}

json ControlCommands::record(const json& body) {
  std::lock_guard<std::mutex> lock(recorder_mutex_);
  if (body.contains("live")) {
    if (body["live"].get<bool>()) {
      recorder_.begin_live();
      live_.store(true, std::memory_order_release);
      spdlog::info("live recording started");
      json reply = ok_reply();
      reply["live"] = true;
      return reply;
    }
    live_.store(false, std::memory_order_release);
    const double tolerance = body.value("tolerance_deg", teach::kDefaultLiveTolerance_rad * kDegPerRad) * kRadPerDeg;
    auto summary = recorder_.end_live(tolerance);
    if (!summary) return refused("record: " + summary.error().what());
    spdlog::info("live recording: {} poses over {:.2f} s reduced to {} keyframes within {:.4f} deg", summary->samples,
                 summary->duration_s, summary->keys, summary->max_error_rad * kDegPerRad);
    json reply = ok_reply();
    reply["live"] = false;
    // The recording on the loop's clock (the trace's t): its first and last pose kept.
    reply["from_t"] = summary->first_t_s;
    reply["to_t"] = summary->last_t_s;
    reply["samples"] = summary->samples;
    reply["keys"] = summary->keys;
    reply["max_error_deg"] = summary->max_error_rad * kDegPerRad;
    reply["keyframes"] = recorder_.keyframes().size();
    return reply;
  }
  if (recorder_.live()) return refused("record: a live recording is running (record live=false ends it)");
  const runtime::CycleRecord now = session_->latest();
  if (!now.feedback_valid) return refused("record: no measured pose yet (is the device answering?)");
  JointVector x = JointVector::Zero(session_->chain().axis_count());
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = now.feedback_rad[static_cast<std::size_t>(i)];
  std::optional<double> t;
  if (body.contains("t")) t = body["t"].get<double>();
  auto key = recorder_.record(x, t, body.value("hold", 0.0));
  if (!key) return refused("record: " + key.error().what());
  json reply = ok_reply();
  reply["keyframe"] = recorder_.keyframes().size() - 1;
  reply["t"] = key->t_s;
  reply["hold"] = key->hold_s;
  reply["quat"] = {key->q.w(), key->q.x(), key->q.y(), key->q.z()};
  json joints = json::array();
  for (Eigen::Index i = 0; i < x.size(); ++i) joints.push_back(x[i] * kDegPerRad);
  reply["joints_deg"] = joints;
  return reply;
}

json ControlCommands::save(const json& body) {
  const std::string path = body["path"].get<std::string>();
  std::string name = body.value("name", "");
  if (name.empty()) {
    // The file's stem names the program, as an operator would expect.
    const std::size_t slash = path.find_last_of('/');
    name = path.substr(slash == std::string::npos ? 0 : slash + 1);
    const std::size_t dot = name.find_last_of('.');
    if (dot != std::string::npos && dot > 0) name.erase(dot);
  }
  std::lock_guard<std::mutex> lock(recorder_mutex_);
  if (recorder_.live()) return refused("save: a live recording is running (record live=false ends it)");
  auto saved = recorder_.save(path, name, "recorded with qservod (record, save)");
  if (!saved) return refused("save: " + saved.error().what());
  spdlog::info("saved {} keyframes ({:.2f} s{}) to {}", saved->keys, saved->duration_s,
               saved->retime ? ", retime: true" : "", saved->path);
  json reply = ok_reply();
  reply["path"] = saved->path;
  reply["keyframes"] = saved->keys;
  reply["duration"] = saved->duration_s;
  reply["retime"] = saved->retime;
  if (saved->tolerance_rad) reply["tolerance_deg"] = *saved->tolerance_rad * kDegPerRad;
  return reply;
}

json ControlCommands::handle(const Request& request) {
  std::lock_guard<std::mutex> serial(serial_mutex_);
  return dispatch(request);
}

json ControlCommands::dispatch(const Request& request) {
  const std::string& cmd = request.cmd;
  if (cmd == "status") {
    json s = session_->status();
    s["ok"] = true;
    return s;
  }
  if (cmd == "load") return load(request.body);
  if (cmd == "start") return start(request.body);
  if (cmd == "pause") return simple(runtime::CommandKind::kPause);
  if (cmd == "resume") return simple(runtime::CommandKind::kResume);
  if (cmd == "stop") return simple(runtime::CommandKind::kStop);
  if (cmd == "reset") return simple(runtime::CommandKind::kReset);
  if (cmd == "goto") return go_to(request.body);
  if (cmd == "subscribe") return ok_reply();
  if (cmd == "jog") return jog(request.body);
  if (cmd == "record") return record(request.body);
  if (cmd == "save") return save(request.body);
  return refused("cmd: unknown command");
}

}  // namespace qservo::daemon
