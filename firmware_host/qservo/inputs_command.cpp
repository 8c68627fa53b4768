#include "inputs_command.hpp"

#include <iostream>

#include "qservo/cli/exit_codes.hpp"
#include "qservo/drivers/hid_jog.hpp"

namespace qservo::app {

void InputsCommand::add_to(CLI::App& app) {
  command = app.add_subcommand("inputs", "List HID input devices (SpaceMice, gamepads) for jogging");
}

int InputsCommand::run() const {
  const auto devices = drivers::enumerate_hid_devices();
  if (!devices) {
    std::cerr << "qservo inputs: " << devices.error().what() << "\n";
    return exit_code_for(devices.error().kind);
  }
  if (devices->empty()) {
    std::cout << "no HID input device found\n";
    return kExitOk;
  }
  std::size_t spacemice = 0;
  for (const auto& d : *devices) {
    std::cout << jog::to_string(d.id) << "  " << d.path << "  \"" << d.product << "\"  " << drivers::kind_of(d) << "\n";
    if (d.spacemouse) ++spacemice;
  }
  std::cout << devices->size() << " HID interface" << (devices->size() == 1 ? "" : "s") << ", " << spacemice
            << (spacemice == 1 ? " SpaceMouse" : " SpaceMice") << "\n";
  return kExitOk;
}

}  // namespace qservo::app
