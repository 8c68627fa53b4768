#include "inputs_command.hpp"

#include <time.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>

#include "qservo/base/units.hpp"
#include "qservo/cli/exit_codes.hpp"
#include "qservo/config/device_file.hpp"
#include "qservo/drivers/hid_jog.hpp"

namespace qservo::app {
namespace {

int list_devices() {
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

std::string actions(std::uint32_t buttons) {
  std::string out;
  for (std::uint8_t a = 0; a < jog::kJogActions; ++a)
    if (buttons & jog::bit(static_cast<jog::JogAction>(a)))
      out += (out.empty() ? "" : ",") + std::string(to_string(static_cast<jog::JogAction>(a)));
  return out.empty() ? "-" : out;
}

}  // namespace

void InputsCommand::add_to(CLI::App& app) {
  command = app.add_subcommand("inputs", "List HID input devices (SpaceMice, gamepads) for jogging, or watch one");
  command->add_option("--watch", watch_s, "open the jog device and print what it commands for this many seconds")
      ->check(CLI::Range(0.1, 3600.0));
  command->add_option("--device", device_file, "device file whose jog: section names the device (with --watch)");
}

int InputsCommand::run() const {
  if (watch_s <= 0.0) {
    if (!device_file.empty()) {
      std::cerr << "qservo inputs: --device goes with --watch\n";
      return kExitBadInput;
    }
    return list_devices();
  }
  jog::JogSettings settings;
  if (!device_file.empty()) {
    auto cfg = host::load_device_file(device_file);
    if (!cfg) {
      std::cerr << "qservo inputs: " << cfg.error().what() << "\n";
      return kExitBadInput;
    }
    settings = cfg->jog;
  }
  auto in = drivers::open_jog_input(settings);
  if (!in) {
    std::cerr << "qservo inputs: " << in.error().what() << "\n";
    return exit_code_for(in.error().kind);
  }
  jog::JogInput& input = **in;
  const bool world = settings.shaping.target == jog::JogTarget::kWorld;
  std::cout << "watching " << input.name() << ", " << to_string(input.layout()) << "; "
            << (world ? "world angular velocity x y z" : "joint velocities") << " [deg/s]\n";
  using Clock = std::chrono::steady_clock;
  const Clock::time_point t0 = Clock::now();
  const std::size_t n = world ? 3 : settings.shaping.joint_count;
  for (;;) {
    const double t_s = std::chrono::duration<double>(Clock::now() - t0).count();
    const jog::JogCommand c = input.poll(t_s);
    char line[160];
    int used = std::snprintf(line, sizeof line, "%7.2f s ", t_s);
    for (std::size_t k = 0; k < n && used > 0 && static_cast<std::size_t>(used) < sizeof line; ++k)
      used += std::snprintf(line + used, sizeof line - static_cast<std::size_t>(used), " %8.2f",
                            c.velocity_rad_s[k] * kDegPerRad);
    std::cout << line << "  buttons " << actions(c.buttons) << "  " << input.stop_reason(c.stop) << "\n" << std::flush;
    if (c.stop == jog::JogStop::kGone) return kExitRefused;
    if (t_s >= watch_s) break;
    const timespec ts{0, 100'000'000};  // ten lines a second are plenty to read
    nanosleep(&ts, nullptr);
  }
  const auto& k = input.counters();
  std::cout << "reports: " << k.accepted << " decoded, " << k.rejected << " rejected, " << k.ignored << " ignored\n";
  return kExitOk;
}

}  // namespace qservo::app
