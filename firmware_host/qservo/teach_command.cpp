// `qservo teach`: teach-in on a terminal. One thread reads keys and draws the screen; the
// Session's threads run the loop and its telemetry. What the keys do:
//  - Jog keys send joint jogs (LoopCommand kJog, jog_world false) at the selected speed, each
//    with a dead-man time of kKeyJogTimeout_s: a terminal reports presses only, so a held key
//    keeps the jog alive through its auto-repeat and letting go stops it within that time.
//    Joint jogs because a key names one motor: left/right turns the axis about z (pan, yaw),
//    up/down the axis about y (tilt, pitch), Page Up/Down the axis about x (roll), chosen from
//    the device file's axis vectors; right turns right, up looks up, Page Up rolls clockwise
//    as seen from behind the camera (right-hand rule about the boresight).
//  - Space records the pose the device comes to rest at: it stops the jog first, then records
//    the measured pose (Recorder::record) once the loop no longer moves.
#include "teach_command.hpp"

#include <poll.h>
#include <spdlog/sinks/dist_sink.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>

#include "qservo/base/units.hpp"
#include "qservo/cli/exit_codes.hpp"
#include "qservo/cli/number_option.hpp"
#include "qservo/config/device_file.hpp"
#include "qservo/drivers/hid_jog.hpp"
#include "qservo/rotation/conversions.hpp"
#include "qservo/runtime/session.hpp"
#include "qservo/teach/recorder.hpp"
#include "terminal.hpp"

namespace qservo::app {
namespace {
using Clock = std::chrono::steady_clock;
using term::Key;
using term::KeyCode;

/// The jog speeds of levels 1..9 [deg/s], each capped by the axis's velocity limit.
constexpr std::array<double, 9> kSpeeds_dps = {0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 30.0, 45.0, 90.0};
/// The level at which a HID device jogs at its device file's full scale (others scale it).
constexpr int kHidFullScaleLevel = 4;
/// A HID device's jog is sent every poll (at most kHidPoll apart); its dead-man time covers a
/// few of them. The device's own dead-man (jog.timeout_ms) stops it when its reports stop.
constexpr auto kHidPoll = std::chrono::milliseconds(20);
constexpr double kHidJogTimeout_s = 0.25;
/// A key's jog lasts this long without the next press [s]: longer than a keyboard's repeat
/// interval (30-40 ms) and the loaded machine's stalls, short enough that letting go stops at
/// once as an operator sees it. The repeat *delay* after the first press (250-600 ms) shows as
/// a short pause of a tapped-and-held key.
constexpr double kKeyJogTimeout_s = 0.35;
constexpr auto kFrameInterval = std::chrono::milliseconds(50);  // 20 Hz
/// How long space waits for the jog to come to rest before it records anyway.
constexpr auto kRestWait = std::chrono::seconds(3);

/// Which joint each pair of jog keys moves, and the sign that makes right turn right, up look
/// up and Page Up roll clockwise (seen from behind the camera).
struct JogKeys {
  std::array<int, 3> joint = {-1, -1, -1};  ///< [0] left/right, [1] up/down, [2] page keys
  std::array<double, 3> sign = {1.0, 1.0, 1.0};
};

JogKeys jog_keys(const DeviceModel& model) {
  JogKeys k;
  const int n = static_cast<int>(model.axes.size());
  std::array<bool, kMaxJoints> used{};
  // Slot 0 is about z, slot 1 about y, slot 2 about x: the axis's largest component.
  constexpr std::array<int, 3> component = {2, 1, 0};
  // Right is a negative turn about +z, up a negative turn about +y (positive tilt looks
  // down), Page Up a positive turn about +x.
  constexpr std::array<double, 3> positive = {-1.0, -1.0, 1.0};
  for (int slot = 0; slot < 3; ++slot) {
    for (int j = 0; j < n; ++j) {
      const Vec3& a = model.axes[static_cast<std::size_t>(j)].axis;
      Eigen::Index largest = 0;
      a.cwiseAbs().maxCoeff(&largest);
      if (used[static_cast<std::size_t>(j)] || largest != component[static_cast<std::size_t>(slot)]) continue;
      used[static_cast<std::size_t>(j)] = true;
      k.joint[static_cast<std::size_t>(slot)] = j;
      k.sign[static_cast<std::size_t>(slot)] = positive[static_cast<std::size_t>(slot)] * (a[largest] < 0 ? -1.0 : 1.0);
      break;
    }
  }
  // Axes that none of the directions claimed (a roll-pitch-roll wrist) take the free slots.
  for (int slot = 0; slot < 3; ++slot) {
    if (k.joint[static_cast<std::size_t>(slot)] >= 0) continue;
    for (int j = 0; j < n; ++j) {
      if (used[static_cast<std::size_t>(j)]) continue;
      used[static_cast<std::size_t>(j)] = true;
      k.joint[static_cast<std::size_t>(slot)] = j;
      break;
    }
  }
  return k;
}

std::string format(const char* fmt, auto... args) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

/// Yaw, pitch, roll [deg] of an orientation (intrinsic ZYX).
Vec3 ypr_deg(const Quat& q) {
  static const EulerSequence zyx = *parse_euler_sequence("ZYX");
  return to_euler(q, zyx) * kDegPerRad;
}

/// The screen and the keys, around one Session.
class TeachUi {
 public:
  TeachUi(runtime::Session& session, term::RawTerminal& terminal, const TeachCommand& args,
          std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> log, std::unique_ptr<jog::JogInput> hid,
          std::string hid_note)
      : s_(session),
        t_(terminal),
        args_(args),
        log_(std::move(log)),
        hid_(std::move(hid)),
        hid_note_(std::move(hid_note)),
        keys_(jog_keys(session.config().model)),
        recorder_(session.chain(), session.config().model),
        speed_(std::clamp(args.speed, 1, 9) - 1) {}

  /// Runs until `q` (0), a signal or the end of input (1).
  int run();
  /// What to tell on the normal screen after leaving (empty: nothing).
  [[nodiscard]] const std::string& farewell() const noexcept { return farewell_; }

 private:
  void rescue(const std::string& why);
  void handle(const Key& k);
  void poll_hid();
  void record();  ///< at rest: stops the jog, records once the loop no longer moves
  void delete_last();
  void change_speed(int steps);
  void jog(int slot, double direction);
  void stop_jog();
  void start_preview();
  void stop_preview(const char* why);
  void save();
  void step();
  void draw(bool clear_first);
  void say(std::string m) { message_ = std::move(m); }
  [[nodiscard]] double speed_rad_s(int joint) const;
  [[nodiscard]] std::string program_name() const;

  runtime::Session& s_;
  term::RawTerminal& t_;
  const TeachCommand& args_;
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> log_;
  std::unique_ptr<jog::JogInput> hid_;  ///< the HID jog device, when one is open
  std::string hid_note_;                ///< what the screen says about it
  bool hid_jogging_ = false;            ///< the running jog is the HID device's
  Clock::time_point epoch_ = Clock::now();
  JogKeys keys_;
  teach::Recorder recorder_;
  int speed_;  ///< index into kSpeeds_dps
  bool jogging_ = false;
  bool unsaved_ = false;
  bool quit_asked_ = false;
  bool quit_ = false;
  bool previewing_ = false;
  /// Space pressed (when, and the loop's cycle then): recording once at rest.
  std::optional<std::pair<Clock::time_point, std::uint64_t>> record_pending_;
  std::uint64_t preview_cycle_ = 0;  ///< the loop's cycle when the preview started
  bool preview_moved_ = false;       ///< a record of the preview moving was seen
  std::string message_ = "ready";
  std::string farewell_;
};

/// `taught.yaml` -> `taught.unsaved.yaml`: where keys not saved when a signal ends the session go.
std::string rescue_path(const std::string& out) {
  std::filesystem::path p(out);
  const std::string ext = p.extension().string();
  p.replace_filename(p.stem().string() + ".unsaved" + (ext.empty() ? std::string(".yaml") : ext));
  return p.string();
}

void TeachUi::rescue(const std::string& why) {
  farewell_ = "qservo teach: " + why;
  if (!unsaved_ || recorder_.keyframes().empty()) return;
  // Not --out: that may hold the last program the operator chose to keep.
  const std::string path = rescue_path(args_.out);
  auto saved = recorder_.save(path, program_name());
  farewell_ += saved ? format("; %zu unsaved keyframes written to %s", saved->keys, saved->path.c_str())
                     : "; the unsaved keyframes are lost: " + saved.error().what();
}

double TeachUi::speed_rad_s(int joint) const {
  const double v = kSpeeds_dps[static_cast<std::size_t>(speed_)] * kRadPerDeg;
  return std::min(v, s_.config().model.axes[static_cast<std::size_t>(joint)].max_vel_rad_s);
}

std::string TeachUi::program_name() const {
  return args_.name.empty() ? std::filesystem::path(args_.out).stem().string() : args_.name;
}

void TeachUi::jog(int slot, double direction) {
  const int j = keys_.joint[static_cast<std::size_t>(slot)];
  if (j < 0) return;            // Page keys on a two-axis head
  if (record_pending_) return;  // space was pressed: the pose it records is where the jog came to rest
  runtime::LoopCommand c;
  c.kind = runtime::CommandKind::kJog;
  c.jog_world = false;
  c.jog[static_cast<std::size_t>(j)] = direction * keys_.sign[static_cast<std::size_t>(slot)] * speed_rad_s(j);
  c.jog_timeout_s = kKeyJogTimeout_s;
  const auto out = s_.submit(c);
  if (!out) {
    say("jog: no answer from the loop");
  } else if (*out != runtime::CommandOutcome::kAccepted) {
    say(std::string("jog refused: ") + runtime::to_string(*out) +
        (*out == runtime::CommandOutcome::kFaulted ? " (r resets)" : ""));
  } else {
    jogging_ = true;
  }
}

void TeachUi::stop_jog() {
  if (!jogging_) return;
  runtime::LoopCommand c;
  c.kind = runtime::CommandKind::kJog;  // all zeros: decelerate to rest and hold
  (void)s_.submit(c);
  jogging_ = false;
  hid_jogging_ = false;
}

// The HID device: its buttons act as the keys do, its deflection jogs (world or joint
// velocities as its device file says), scaled by the speed level.
void TeachUi::poll_hid() {
  if (hid_ == nullptr) return;
  const double now_s = std::chrono::duration<double>(Clock::now() - epoch_).count();
  const jog::JogCommand c = hid_->poll(now_s);
  if (c.stop == jog::JogStop::kGone) {
    if (hid_jogging_) stop_jog();
    hid_note_ = "HID jog: " + std::string(hid_->name()) + " gone: " + std::string(hid_->stop_reason(c.stop));
    say(hid_note_);
    hid_.reset();
    return;
  }
  if (previewing_) {
    if (c.moving() || c.pressed != 0) stop_preview("preview stopped");
    return;
  }
  const auto pressed = [&](jog::JogAction a) { return (c.pressed & jog::bit(a)) != 0; };
  if (pressed(jog::JogAction::kStop)) {
    stop_jog();
    return;
  }
  if (pressed(jog::JogAction::kFaster)) change_speed(1);
  if (pressed(jog::JogAction::kSlower)) change_speed(-1);
  if (pressed(jog::JogAction::kDeleteLast)) delete_last();
  if (pressed(jog::JogAction::kRecord)) record();
  if (c.moving() && !record_pending_) {
    runtime::LoopCommand j;
    j.kind = runtime::CommandKind::kJog;
    j.jog_world = c.target == jog::JogTarget::kWorld;
    const double scale =
        kSpeeds_dps[static_cast<std::size_t>(speed_)] / kSpeeds_dps[static_cast<std::size_t>(kHidFullScaleLevel)];
    for (std::size_t i = 0; i < j.jog.size(); ++i) j.jog[i] = c.velocity_rad_s[i] * scale;
    j.jog_timeout_s = kHidJogTimeout_s;
    const auto out = s_.submit(j);
    if (out && *out == runtime::CommandOutcome::kAccepted) {
      jogging_ = true;
      hid_jogging_ = true;
    } else {
      say(std::string("HID jog refused: ") + (out ? runtime::to_string(*out) : "no answer from the loop"));
    }
  } else if (hid_jogging_) {
    stop_jog();  // let go: stop now rather than at the dead-man time
  }
}

void TeachUi::start_preview() {
  auto program = recorder_.program(program_name());
  if (!program) {
    say("preview: " + program.error().what());
    return;
  }
  stop_jog();
  const runtime::PlanResult plan = s_.prepare(*program, true, "teach");
  if (!plan.ok()) {
    say("preview refused: " + plan.refusal.message);
    return;
  }
  const auto loaded = s_.load(plan.plan);
  runtime::LoopCommand start;
  start.kind = runtime::CommandKind::kStart;
  const auto started = loaded && *loaded == runtime::CommandOutcome::kAccepted ? s_.submit(start) : loaded;
  if (!started || *started != runtime::CommandOutcome::kAccepted) {
    say(std::string("preview refused: ") + (started ? runtime::to_string(*started) : "no answer from the loop"));
    return;
  }
  previewing_ = true;
  preview_moved_ = false;
  preview_cycle_ = s_.latest().cycle;
  say(format("preview: %zu keyframes, %.1f s (any key stops)", program->keyframes.size(), plan.plan->duration_s));
}

void TeachUi::stop_preview(const char* why) {
  runtime::LoopCommand stop;
  stop.kind = runtime::CommandKind::kStop;
  (void)s_.submit(stop);
  previewing_ = false;
  say(why);
}

void TeachUi::save() {
  if (recorder_.keyframes().empty()) {
    say("nothing to save: record a keyframe with space first");
    return;
  }
  auto saved = recorder_.save(args_.out, program_name());
  if (!saved) {
    say("save failed: " + saved.error().what());
    return;
  }
  unsaved_ = false;
  say(format("saved %zu keyframes (%.1f s%s) to %s", saved->keys, saved->duration_s,
             saved->retime ? ", retimed on playback" : "", saved->path.c_str()));
}

void TeachUi::record() {
  stop_jog();
  record_pending_ = std::make_pair(Clock::now(), s_.latest().cycle);
}

void TeachUi::delete_last() {
  if (recorder_.remove_last()) {
    unsaved_ = true;
    say(format("deleted the last keyframe; %zu left", recorder_.keyframes().size()));
  } else {
    say("no keyframe to delete");
  }
}

void TeachUi::change_speed(int steps) {
  speed_ = std::clamp(speed_ + steps, 0, static_cast<int>(kSpeeds_dps.size()) - 1);
}

void TeachUi::handle(const Key& k) {
  if (previewing_) {  // any key stops the preview, and does nothing else
    stop_preview("preview stopped");
    return;
  }
  const bool quit_key = k.code == KeyCode::kChar && (k.ch == 'q' || k.ch == 'Q');
  if (!quit_key) quit_asked_ = false;
  switch (k.code) {
    case KeyCode::kRight: jog(0, 1.0); return;
    case KeyCode::kLeft: jog(0, -1.0); return;
    case KeyCode::kUp: jog(1, 1.0); return;
    case KeyCode::kDown: jog(1, -1.0); return;
    case KeyCode::kPageUp: jog(2, 1.0); return;
    case KeyCode::kPageDown: jog(2, -1.0); return;
    case KeyCode::kEscape: stop_jog(); return;
    case KeyCode::kBackspace: delete_last(); return;
    case KeyCode::kChar: break;
    default: return;
  }
  const char c = k.ch;
  if (c == ' ') {
    record();
  } else if (c >= '1' && c <= '9') {
    speed_ = c - '1';
  } else if (c == '+' || c == '=') {
    change_speed(1);
  } else if (c == '-' || c == '_') {
    change_speed(-1);
  } else if (c == 'p' || c == 'P') {
    start_preview();
  } else if (c == 's' || c == 'S') {
    save();
  } else if (c == 'r' || c == 'R') {
    runtime::LoopCommand reset;
    reset.kind = runtime::CommandKind::kReset;
    const auto out = s_.submit(reset);
    say(std::string("reset: ") + (out ? runtime::to_string(*out) : "no answer from the loop"));
  } else if (quit_key) {
    if (unsaved_ && !quit_asked_) {
      quit_asked_ = true;
      say("unsaved keyframes: press q again to quit, s to save");
    } else {
      quit_ = true;
    }
  }
}

// What happens without a key: a pending record once at rest, the end of a preview.
void TeachUi::step() {
  const runtime::CycleRecord r = s_.latest();
  // The latest record may be from before the last command took effect: a record counts as
  // "after it" a tenth of a second of cycles later.
  const auto settle = static_cast<std::uint64_t>(std::max(2.0, s_.config().model.rate_hz / 10.0));
  if (record_pending_) {
    const bool moving = r.state == runtime::LoopState::kJogging || r.state == runtime::LoopState::kStopping ||
                        r.cycle < record_pending_->second + settle;
    const bool waited_long = Clock::now() - record_pending_->first > kRestWait;
    if (!r.feedback_valid) {
      if (waited_long) {
        record_pending_.reset();
        say("cannot record: no measurement from the device yet");
      }
    } else if (!moving || waited_long) {
      record_pending_.reset();
      JointVector measured(r.axis_count);
      for (Eigen::Index i = 0; i < measured.size(); ++i) measured[i] = r.feedback_rad[static_cast<std::size_t>(i)];
      auto key = recorder_.record(measured);
      if (!key) {
        say("cannot record: " + key.error().what());
      } else {
        unsaved_ = true;
        const Vec3 e = ypr_deg(key->q);
        say(format("keyframe %zu recorded at t=%.2f s: yaw %.2f pitch %.2f roll %.2f deg", recorder_.keyframes().size(),
                   key->t_s, e[0], e[1], e[2]));
      }
    }
  }
  const bool at_rest = r.state == runtime::LoopState::kHolding || r.state == runtime::LoopState::kFault ||
                       r.state == runtime::LoopState::kIdle;
  if (previewing_ && !at_rest) preview_moved_ = true;
  if (previewing_ && at_rest && (preview_moved_ || r.cycle > preview_cycle_ + 10 * settle)) {
    previewing_ = false;
    say(r.state == runtime::LoopState::kFault ? "preview ended by a fault (r resets)" : "preview done");
  }
}

void TeachUi::draw(bool clear_first) {
  const runtime::CycleRecord r = s_.latest();
  const host::DeviceConfig& cfg = s_.config();
  const std::size_t n = cfg.model.axes.size();
  std::vector<std::string> lines;
  lines.push_back("qservo teach   " + cfg.model.name + " (" + to_string(cfg.transport.kind) + ", " +
                  format("%g", cfg.model.rate_hz) + " Hz)   ->  " + args_.out);
  std::string help = "keys:";
  const char* pairs[3] = {"<- ->", "up/down", "PgUp/PgDn"};
  for (int slot = 0; slot < 3; ++slot) {
    const int j = keys_.joint[static_cast<std::size_t>(slot)];
    if (j >= 0) help += std::string("  ") + pairs[slot] + " " + cfg.model.axes[static_cast<std::size_t>(j)].name;
  }
  help += "   (1-9 +/- speed, Esc stop)";
  lines.push_back(help);
  lines.push_back("       space record  Backspace delete  p preview  s save  q quit  r reset a fault");
  lines.emplace_back();
  std::string state = std::string("state: ") + runtime::to_string(r.state);
  if (r.state == runtime::LoopState::kFault) state += std::string(" (") + runtime::to_string(r.cause) + ", r resets)";
  if (previewing_ && r.state == runtime::LoopState::kPlaying)
    state += format(" %.1f/%.1f s", r.program_t_s, r.program_duration_s);
  state += format("   jog speed: %g deg/s (level %d of 9)", kSpeeds_dps[static_cast<std::size_t>(speed_)], speed_ + 1);
  lines.push_back(state);
  if (r.feedback_valid) {
    std::string joints = "joints [deg]:";
    JointVector measured(static_cast<Eigen::Index>(n));
    for (std::size_t i = 0; i < n; ++i) {
      measured[static_cast<Eigen::Index>(i)] = r.feedback_rad[i];
      joints += format("  %s %8.3f", cfg.model.axes[i].name.c_str(), r.feedback_rad[i] * kDegPerRad);
    }
    lines.push_back(joints);
    const Vec3 e = ypr_deg(s_.chain().forward(measured));
    lines.push_back(format("pose [deg]:    yaw %8.3f  pitch %8.3f  roll %8.3f   (ZYX)", e[0], e[1], e[2]));
  } else {
    lines.push_back("joints [deg]: (no measurement yet)");
    lines.emplace_back();
  }
  lines.push_back(hid_note_);
  lines.push_back("> " + message_);
  for (const std::string& l : log_->last_formatted(2)) {
    std::string line = "log: " + l;
    while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
    lines.push_back(line);
  }
  lines.emplace_back();
  const auto& keys = recorder_.keyframes();
  lines.push_back(format("keyframes: %zu%s", keys.size(), unsaved_ ? " (unsaved)" : ""));
  if (!keys.empty()) lines.push_back("    #     t [s]      yaw    pitch     roll");
  const int rows = t_.size().rows;
  const std::size_t room = static_cast<std::size_t>(std::max(rows - static_cast<int>(lines.size()) - 1, 1));
  std::size_t first = keys.size() > room ? keys.size() - room : 0;
  if (first > 0) {
    ++first;  // one row says how many are above
    lines.push_back(format("  (%zu earlier)", first));
  }
  for (std::size_t i = first; i < keys.size(); ++i) {
    const Vec3 e = ypr_deg(keys[i].q);
    lines.push_back(format("  %3zu  %8.2f  %7.2f  %7.2f  %7.2f%s", i + 1, keys[i].t_s, e[0], e[1], e[2],
                           keys[i].hold_s > 0 ? format("  hold %.1f s", keys[i].hold_s).c_str() : ""));
  }
  (void)t_.draw(lines, clear_first);
}

int TeachUi::run() {
  term::KeyDecoder decoder;
  std::vector<Key> keys;
  std::string bytes;
  bool clear_first = true;
  auto next_frame = Clock::now();
  while (!quit_) {
    const auto now = Clock::now();
    const auto until_frame = std::chrono::duration_cast<std::chrono::milliseconds>(next_frame - now);
    auto wait = std::max(until_frame, std::chrono::milliseconds(0));
    if (decoder.pending()) wait = std::min(wait, std::chrono::milliseconds(term::kEscapeTimeout));
    if (hid_ != nullptr) wait = std::min(wait, std::chrono::milliseconds(kHidPoll));
    pollfd fds[2] = {{t_.in_fd(), POLLIN, 0}, {t_.wake_fd(), POLLIN, 0}};
    const int ready = poll(fds, 2, static_cast<int>(wait.count()));
    const term::RawTerminal::Events ev = t_.take_events();
    if (ev.terminate_signal != 0) {
      const char* abbrev = sigabbrev_np(ev.terminate_signal);
      rescue(abbrev != nullptr ? "stopped by SIG" + std::string(abbrev)
                               : "stopped by signal " + std::to_string(ev.terminate_signal));
      return kExitRefused;
    }
    if (ev.redraw) clear_first = true;
    keys.clear();
    if (ready > 0 && (fds[0].revents & (POLLIN | POLLHUP | POLLERR)) != 0) {
      bytes.clear();
      if (!t_.read_input(bytes)) {
        rescue("the terminal closed");
        return kExitRefused;
      }
      decoder.feed(bytes, keys);
    } else if (decoder.pending()) {
      decoder.expire(keys);
    }
    for (const Key& k : keys) {
      handle(k);
      if (quit_) break;
    }
    if (!quit_) poll_hid();
    step();
    if (!keys.empty() || clear_first || Clock::now() >= next_frame) {
      draw(clear_first);
      clear_first = false;
      next_frame = Clock::now() + kFrameInterval;
    }
  }
  return kExitOk;
}

/// Why --out cannot be written, or nothing.
std::optional<std::string> bad_out_path(const std::string& out) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path p(out);
  if (p.filename().empty()) return "--out: " + out + " names a directory, not a file";
  if (fs::is_directory(p, ec)) return "--out: " + out + " is a directory";
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::is_directory(dir, ec)) return "--out: no such directory: " + dir.string();
  if (access(dir.c_str(), W_OK) != 0) return "--out: cannot write in " + dir.string();
  if (fs::exists(p, ec) && access(p.c_str(), W_OK) != 0) return "--out: " + out + " is not writable";
  return std::nullopt;
}

}  // namespace

void TeachCommand::add_to(CLI::App& app) {
  command = app.add_subcommand(
      "teach", "Teach-in on a terminal: jog with the arrow keys, record keyframes with space, save a program");
  command->add_option("--device", device, "device file (YAML)")->required();
  command->add_option("--out", out, "the program file `s` writes (YAML)")->required();
  command->add_option("--name", name, "the program's name (default: the --out file's name without .yaml)");
  command->add_option("--speed", speed, "jog speed level at start, 1..9 (0.5 .. 90 deg/s; default 5: 10 deg/s)")
      ->check(decimal_number())
      ->check(CLI::Range(1, 9));
  command->add_flag("--no-realtime", no_realtime, "do not ask for SCHED_FIFO and mlockall");
}

int TeachCommand::run() const {
  // The log goes to stderr until the screen is up, then to the screen's log lines (anything
  // written to the terminal under the screen would tear it), and back to stderr at the end.
  auto to_stderr = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  auto to_screen = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(16);
  to_screen->set_pattern("%l: %v");
  to_screen->set_level(spdlog::level::warn);  // state changes are on the screen already
  auto dist = std::make_shared<spdlog::sinks::dist_sink_mt>(std::vector<spdlog::sink_ptr>{to_stderr});
  auto logger = std::make_shared<spdlog::logger>("qservo-teach", dist);
  spdlog::set_default_logger(logger);

  auto cfg = host::load_device_file(device);
  if (!cfg) {
    std::cerr << "qservo teach: " << cfg.error().what() << "\n";
    return kExitBadInput;
  }
  if (auto why = bad_out_path(out)) {
    std::cerr << "qservo teach: " << *why << "\n";
    return kExitBadInput;
  }
  if (isatty(STDIN_FILENO) == 0 || isatty(STDOUT_FILENO) == 0) {
    std::cerr << "qservo teach: standard " << (isatty(STDIN_FILENO) == 0 ? "input" : "output")
              << " is not a terminal: teach is interactive (scripts use qservod and `qservo ctl jog/record/save`)\n";
    return kExitBadInput;
  }
  auto dev = runtime::open_device(*cfg);
  if (!dev) {
    std::cerr << "qservo teach: " << device << ": " << dev.error().what() << "\n";
    return kExitRefused;
  }
  runtime::SessionOptions options;
  options.realtime.realtime = !no_realtime;
  auto session = runtime::Session::open(*cfg, std::move(*dev), options);
  if (!session) {
    std::cerr << "qservo teach: " << device << ": " << session.error().what() << "\n";
    return kExitRefused;
  }
  runtime::Session& s = **session;
  // A HID jog device when the device file's `jog:` names one (or a SpaceMouse is present);
  // without one the keyboard alone jogs.
  std::unique_ptr<jog::JogInput> hid;
  std::string hid_note;
  if (auto in = drivers::open_jog_input(cfg->jog)) {
    hid = std::move(*in);
    hid_note = "HID jog: " + std::string(hid->name());
  } else {
    hid_note = "HID jog: none, keyboard only (" + in.error().what() + ")";
  }
  auto terminal = term::RawTerminal::open(STDIN_FILENO, STDOUT_FILENO);
  if (!terminal) {
    std::cerr << "qservo teach: " << terminal.error().what() << "\n";
    return kExitBadInput;
  }
  dist->set_sinks({to_screen});
  {
    // The loop's threads inherit a mask without the terminal's signals: their handlers run on
    // this thread, which owns the screen.
    sigset_t set, previous;
    sigemptyset(&set);
    for (const int sig : {SIGINT, SIGTERM, SIGHUP, SIGTSTP, SIGCONT, SIGWINCH}) sigaddset(&set, sig);
    pthread_sigmask(SIG_BLOCK, &set, &previous);
    for (const std::string& w : s.start()) spdlog::warn("{}", w);
    pthread_sigmask(SIG_SETMASK, &previous, nullptr);
  }
  int code = kExitOk;
  std::string farewell;
  {
    TeachUi ui(s, **terminal, *this, to_screen, std::move(hid), hid_note);
    code = ui.run();
    farewell = ui.farewell();
    (*terminal)->draw({"qservo teach: stopping the device at rest and disabling it ..."}, true);
  }
  const bool clean = s.shutdown();
  (*terminal)->leave();
  dist->set_sinks({to_stderr});
  if (!farewell.empty()) std::cerr << farewell << "\n";
  if (!clean) {
    spdlog::error("the loop did not come to rest and disable in time");
    return kExitRefused;
  }
  return code;
}

}  // namespace qservo::app
