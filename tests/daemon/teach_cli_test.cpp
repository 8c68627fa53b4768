// `qservo teach` as an operator uses it: the real process on a pseudo-terminal with the
// in-process simulated device, driven by key presses, its screen read as it draws it.
//
// No timed assertions: every step waits for the screen to say it happened, each wait up to
// QSERVO_TEACH_TIMEOUT_S seconds (default 30; the machine is loaded). Holding a key is sent
// as presses 40 ms apart (a keyboard's auto-repeat); QSERVO_TEACH_PRESSES sets how many (6).
#include <gtest/gtest.h>

#include <cmath>
#include <csignal>
#include <filesystem>

#include "daemon/daemon_fixture.hpp"
#include "qservo/config/program_file.hpp"
#include "qservo/rotation/conversions.hpp"
#include "support/process.hpp"
#include "support/pty_process.hpp"
#include "support/seeded.hpp"

namespace qservo::test {
namespace {

constexpr std::string_view kRight = "\x1b[C";
constexpr std::string_view kUp = "\x1b[A";
constexpr std::string_view kPageUp = "\x1b[5~";
constexpr std::string_view kLeaveScreen = "\x1b[?25h\x1b[?1049l";

std::chrono::milliseconds step_timeout() {
  return std::chrono::milliseconds(env_u64("QSERVO_TEACH_TIMEOUT_S", 30) * 1000);
}

/// One teach session on a pty: the simulated gimbal, the program file in a temporary directory.
class Teach {
 public:
  explicit Teach(const std::string& device_file = "devices/gimbal3.yaml")
      : device_(with_transport(device_file, "{kind: sim}"), "device.yaml"),
        out_(device_.dir() + "/taught.yaml"),
        pty_({QSERVO_CLI, "teach", "--device", device_.path(), "--out", out_}) {}

  /// Waits for `text` written after `from` (default: anything since the last key).
  bool see(std::string_view text, std::optional<std::size_t> from = {}) {
    const bool ok = pty_.wait_for(text, step_timeout(), from.value_or(key_mark_)).has_value();
    if (!ok) ADD_FAILURE() << "the screen never showed \"" << text << "\"; last screen:\n" << last_screen();
    return ok;
  }
  void press(std::string_view key) {
    key_mark_ = pty_.mark();
    ASSERT_TRUE(pty_.send(key));
  }
  /// Started, the loop running and the device measured: the screen shows the pose.
  bool ready() { return pty_.started() && see("pose [deg]:"); }
  /// Space, then the screen's word that keyframe `n` was recorded.
  bool record(int n) {
    press(" ");
    return see("keyframe " + std::to_string(n) + " recorded");
  }
  /// `q`, and the exit status (nothing when it did not exit).
  std::optional<int> quit() {
    press("q");
    const auto code = pty_.wait_exit(step_timeout());
    if (!code) ADD_FAILURE() << "qservo teach did not exit after q; last screen:\n" << last_screen();
    return code;
  }
  /// A key held down: presses as its auto-repeat sends them, then waits for the jog to start
  /// and for the dead-man time to bring it to rest.
  void hold(std::string_view key) {
    const auto presses = static_cast<int>(env_u64("QSERVO_TEACH_PRESSES", 6));
    press(key);
    for (int i = 1; i < presses; ++i) {
      pty_.pump(std::chrono::milliseconds(40));
      ASSERT_TRUE(pty_.send(key));
    }
    ASSERT_TRUE(see("state: jogging"));
    const std::size_t jogged = pty_.mark();
    ASSERT_TRUE(see("state: holding", jogged));
  }
  /// The last frame drawn, without escape sequences' noise (for failure messages).
  [[nodiscard]] std::string last_screen() const {
    const std::string& out = pty_.output();
    const std::size_t at = out.rfind("\x1b[H");
    std::string s = at == std::string::npos ? out : out.substr(at + 3);
    for (const char* seq : {"\x1b[K", "\x1b[J", "\x1b[2J", "\r"}) {
      for (std::size_t p = s.find(seq); p != std::string::npos; p = s.find(seq)) s.erase(p, std::strlen(seq));
    }
    return s;
  }

  TempFile device_;
  std::string out_;
  PtyProcess pty_;
  std::size_t key_mark_ = 0;
};

/// Yaw, pitch, roll [deg] (ZYX) of each keyframe of a program file.
std::vector<Vec3> keyframe_ypr_deg(const std::string& path) {
  auto program = host::load_program_file(path);
  EXPECT_TRUE(program) << program.error().what();
  std::vector<Vec3> out;
  if (!program) return out;
  const EulerSequence zyx = *parse_euler_sequence("ZYX");
  for (const Keyframe& k : program->keyframes) out.push_back(to_euler(k.q, zyx) * kDegPerRad);
  return out;
}

bool ends_with(const std::string& s, std::string_view tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// The "Done when": three keyframes with the keyboard, saved, accepted by qservo check.
TEST(TeachCli, RecordsThreeKeyframesWithTheKeyboardAndSavesAProgramCheckAccepts) {
  Teach t;
  ASSERT_TRUE(t.ready());  // the loop runs and the device is measured: ready

  t.hold(kRight);  // right turns right: yaw decreases
  ASSERT_TRUE(t.record(1));
  t.hold(kUp);  // up looks up: pitch decreases (positive pitch looks down)
  ASSERT_TRUE(t.record(2));
  t.hold(kPageUp);  // Page Up rolls clockwise seen from behind: roll increases
  ASSERT_TRUE(t.record(3));
  ASSERT_TRUE(t.see("keyframes: 3 (unsaved)"));

  t.press("s");
  ASSERT_TRUE(t.see("saved 3 keyframes"));
  ASSERT_TRUE(t.see(t.out_));
  EXPECT_EQ(t.quit(), 0) << t.last_screen();
  // The terminal is given back: the output ends by showing the cursor and leaving the
  // alternate screen, and nothing is drawn after that.
  EXPECT_TRUE(ends_with(t.pty_.output(), kLeaveScreen)) << t.last_screen();

  ASSERT_TRUE(std::filesystem::exists(t.out_));
  const std::vector<Vec3> ypr = keyframe_ypr_deg(t.out_);
  ASSERT_EQ(ypr.size(), 3u) << read_text(t.out_);
  SCOPED_TRACE(read_text(t.out_));
  // Each key moved what it names, by more than a degree, and the others hardly at all (at
  // 10 deg/s for at least the dead-man time of 0.35 s, each jog is over 3 degrees).
  EXPECT_LT(ypr[0][0], -1.0);  // keyframe 1: turned right from the start
  EXPECT_NEAR(ypr[0][1], 0.0, 0.2);
  EXPECT_NEAR(ypr[0][2], 0.0, 0.2);
  EXPECT_LT(ypr[1][1] - ypr[0][1], -1.0);  // keyframe 2: looked up
  EXPECT_NEAR(ypr[1][0], ypr[0][0], 0.2);
  EXPECT_NEAR(ypr[1][2], ypr[0][2], 0.2);
  EXPECT_GT(ypr[2][2] - ypr[1][2], 1.0);  // keyframe 3: rolled
  EXPECT_NEAR(ypr[2][1], ypr[1][1], 0.5);

  const auto check = run_process(std::string(QSERVO_CLI) + " check " + t.out_ + " --device " + t.device_.path());
  EXPECT_EQ(check.exit_code, 0) << check.output;
}

// A pan-tilt head: the same keys move pan and tilt the same way (its axes are z and y).
TEST(TeachCli, PanTiltHeadTurnsRightAndLooksUp) {
  Teach t("devices/pan_tilt.yaml");
  ASSERT_TRUE(t.ready());
  ASSERT_TRUE(t.see("<- -> pan  up/down tilt"));  // no page keys on two axes
  t.hold(kRight);
  ASSERT_TRUE(t.record(1));
  t.hold(kUp);
  ASSERT_TRUE(t.record(2));
  t.press("s");
  ASSERT_TRUE(t.see("saved 2 keyframes"));
  EXPECT_EQ(t.quit(), 0);
  const std::vector<Vec3> ypr = keyframe_ypr_deg(t.out_);
  ASSERT_EQ(ypr.size(), 2u);
  SCOPED_TRACE(read_text(t.out_));
  EXPECT_LT(ypr[0][0], -1.0);
  EXPECT_NEAR(ypr[0][1], 0.0, 0.2);
  EXPECT_LT(ypr[1][1], -1.0);
  EXPECT_NEAR(ypr[1][0], ypr[0][0], 0.2);
}

// Preview plays what was recorded; backspace deletes; q asks once when keys are unsaved.
TEST(TeachCli, PreviewDeleteAndTheUnsavedQuestion) {
  Teach t;
  ASSERT_TRUE(t.ready());
  ASSERT_TRUE(t.record(1));
  t.hold(kRight);
  ASSERT_TRUE(t.record(2));
  t.press("p");
  ASSERT_TRUE(t.see("preview: 2 keyframes"));
  ASSERT_TRUE(t.see("preview done"));
  t.press("\x7f");
  ASSERT_TRUE(t.see("deleted the last keyframe; 1 left"));
  t.press("q");
  ASSERT_TRUE(t.see("unsaved keyframes: press q again to quit, s to save"));
  EXPECT_EQ(t.quit(), 0);
  EXPECT_FALSE(std::filesystem::exists(t.out_));  // nothing saved
  EXPECT_TRUE(ends_with(t.pty_.output(), kLeaveScreen));
}

// SIGTERM: the terminal is restored and the device stopped; exit 1 (interrupted); the keys
// not saved are written next to --out, not over it.
TEST(TeachCli, SigtermRestoresTheTerminalStopsAndKeepsTheUnsavedKeys) {
  Teach t;
  ASSERT_TRUE(t.ready());
  ASSERT_TRUE(t.record(1));
  t.hold(kRight);
  ASSERT_TRUE(t.record(2));
  ASSERT_TRUE(t.pty_.send_signal(SIGTERM));
  const auto code = t.pty_.wait_exit(step_timeout());
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 1);
  EXPECT_NE(t.pty_.output().find(kLeaveScreen), std::string::npos);
  // Not drawn again after leaving (what follows is the log on the normal screen).
  const std::size_t left = t.pty_.output().rfind(kLeaveScreen);
  EXPECT_EQ(t.pty_.output().find("\x1b[?1049h", left), std::string::npos);
  const std::string rescued = t.device_.dir() + "/taught.unsaved.yaml";
  EXPECT_NE(t.pty_.output().find("stopped by SIGTERM; 2 unsaved keyframes written to " + rescued, left),
            std::string::npos)
      << t.pty_.output().substr(left);
  EXPECT_EQ(keyframe_ypr_deg(rescued).size(), 2u);
  EXPECT_FALSE(std::filesystem::exists(t.out_));
}

// SIGTSTP (Ctrl-Z): the terminal is given back before the stop, raw mode and the screen come
// back on SIGCONT, and the keys work again.
TEST(TeachCli, SuspendGivesTheTerminalBackAndContinueTakesItAgain) {
  Teach t;
  ASSERT_TRUE(t.ready());
  const std::size_t before = t.pty_.mark();
  ASSERT_TRUE(t.pty_.send_signal(SIGTSTP));
  const auto left = t.pty_.wait_for(kLeaveScreen, step_timeout(), before);
  ASSERT_TRUE(left.has_value());
  ASSERT_TRUE(t.pty_.send_signal(SIGCONT));
  const auto back = t.pty_.wait_for("\x1b[?1049h", step_timeout(), *left);
  ASSERT_TRUE(back.has_value());
  ASSERT_TRUE(t.see("pose [deg]:", *back));  // drawn again
  EXPECT_EQ(t.quit(), 0);
  EXPECT_TRUE(ends_with(t.pty_.output(), kLeaveScreen));
}

TEST(TeachCli, StandardInputNotATerminalIsBadInput) {
  TempFile dev(with_transport("devices/gimbal3.yaml", "{kind: sim}"), "device.yaml");
  const auto r = run_process(std::string(QSERVO_CLI) + " teach --device " + dev.path() + " --out " + dev.dir() +
                             "/p.yaml < /dev/null");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("standard input is not a terminal"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("qservod"), std::string::npos) << r.output;  // what a script uses instead
}

TEST(TeachCli, BadDeviceOrOutIsBadInputBeforeAnythingMoves) {
  TempFile dev(with_transport("devices/gimbal3.yaml", "{kind: sim}"), "device.yaml");
  auto r = run_process(std::string(QSERVO_CLI) + " teach --device " + dev.dir() + "/none.yaml --out " + dev.dir() +
                       "/p.yaml < /dev/null");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("none.yaml"), std::string::npos) << r.output;
  r = run_process(std::string(QSERVO_CLI) + " teach --device " + dev.path() + " --out " + dev.dir() +
                  "/no/such/dir/p.yaml < /dev/null");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("no such directory"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace qservo::test
