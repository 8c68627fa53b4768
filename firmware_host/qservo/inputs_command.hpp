#pragma once
#include <CLI/App.hpp>

namespace qservo::app {
/// `qservo inputs`: lists the HID devices hidapi sees, one a line: vendor:product, path,
/// product string, and what qservo makes of it ("SpaceMouse (separate reports)",
/// "SpaceMouse (six-axis report)" or "HID", usable through a jog.gamepad mapping). Prints
/// "no HID input device found" when there is none. Exit 0; 1 when hidapi cannot start.
struct InputsCommand {
  CLI::App* command = nullptr;

  void add_to(CLI::App& app);
  [[nodiscard]] int run() const;
};
}  // namespace qservo::app
