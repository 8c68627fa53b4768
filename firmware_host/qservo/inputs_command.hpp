#pragma once
#include <CLI/App.hpp>
#include <string>

namespace qservo::app {
/// `qservo inputs`: lists the HID devices hidapi sees, one a line: vendor:product, path,
/// product string, and what qservo makes of it ("SpaceMouse (separate reports)",
/// "SpaceMouse (six-axis report)" or "HID", usable through a jog.gamepad mapping). Prints
/// "no HID input device found" when there is none. Exit 0; 1 when hidapi cannot start.
///
/// `qservo inputs --watch SECONDS [--device FILE]`: opens the jog device of the file's `jog:`
/// section (default: the first SpaceMouse) and prints what it commands ten times a second, to
/// check a device, its deadband and its axes before jogging anything. Exit 0 at the end; 1
/// when it cannot be opened or vanishes (with the reason); 2 for a bad device file.
struct InputsCommand {
  double watch_s = 0.0;
  std::string device_file;
  CLI::App* command = nullptr;

  void add_to(CLI::App& app);
  [[nodiscard]] int run() const;
};
}  // namespace qservo::app
