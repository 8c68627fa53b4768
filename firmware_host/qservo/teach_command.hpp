#pragma once
#include <CLI/App.hpp>
#include <string>

namespace qservo::app {
/// `qservo teach --device DEVICE --out PROGRAM.yaml [--name NAME] [--speed 1..9]`: teach-in
/// on a terminal, in one process (as `run`). The arrow keys jog the device (joint jogs with a
/// dead-man time: a terminal sends no key-up, holding a key works by its auto-repeat), space
/// records the measured pose as a keyframe, backspace deletes the last one, `p` previews the
/// keys recorded so far on the device, `s` saves them as a program file, `q` quits (stopping
/// and disabling the device). The README has the keys table.
/// Exit 0 after `q`, 1 when the device cannot be opened, faults on the way out or a signal
/// ended it (the device is stopped at rest first), 2 bad input (nothing moved), including a
/// standard input that is not a terminal (scripts use `qservod` and `qservo ctl`).
struct TeachCommand {
  std::string device;
  std::string out;
  std::string name;
  int speed = 5;  ///< jog speed level, 1..9 (README)
  bool no_realtime = false;
  CLI::App* command = nullptr;

  void add_to(CLI::App& app);
  [[nodiscard]] int run() const;
};
}  // namespace qservo::app
