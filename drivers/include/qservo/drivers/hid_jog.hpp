#pragma once
// HID jog devices through hidapi (hidraw backend): enumeration, a ReportSource over one
// device, and a JogInput opened from a device file's `jog:` settings.
//
// Conventions:
//  - hidapi is started once per process, on first use (hid_init), and stopped at exit.
//  - No device present is not a failure: enumerate_hid_devices() returns an empty list; opening
//    "the first SpaceMouse" when there is none fails with kUnreachable "no SpaceMouse found".
//  - A read that hidapi answers with -1 (the device vanished, or its node went away) makes the
//    source kGone for good, with hid_error's text as the reason.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "qservo/base/expected.hpp"
#include "qservo/jog/jog_decode.hpp"
#include "qservo/jog/jog_input.hpp"
#include "qservo/jog/jog_settings.hpp"
#include "qservo/jog/report_source.hpp"

namespace qservo::drivers {

/// One HID interface as hidapi lists it.
struct HidDeviceEntry {
  jog::UsbId id;
  std::string path;          ///< e.g. /dev/hidraw3
  std::string product;       ///< the product string (UTF-8), may be empty
  std::string manufacturer;  ///< may be empty
  std::uint16_t usage_page = 0;
  std::uint16_t usage = 0;
  int interface_number = -1;
  std::optional<jog::ReportLayout> spacemouse;  ///< set for a known SpaceMouse
};
/// "SpaceMouse (separate reports)", "SpaceMouse (six-axis report)" or "HID".
[[nodiscard]] const char* kind_of(const HidDeviceEntry& e) noexcept;

/// Every HID interface present (empty when none). Fails only when hidapi cannot start.
[[nodiscard]] Expected<std::vector<HidDeviceEntry>> enumerate_hid_devices();

/// Opens the device a selector names (jog_settings.hpp); `entry` receives what is known of it
/// (ids and layout from the enumeration; a path hidapi does not list has id 0:0).
[[nodiscard]] Expected<std::unique_ptr<jog::ReportSource>> open_hid_source(const jog::DeviceSelector& selector,
                                                                           HidDeviceEntry* entry = nullptr);

/// The device of `settings`, its decoder (the gamepad mapping, else its SpaceMouse layout) and
/// its shaper. Errors: kUnreachable (none found, cannot open: the message says why),
/// kInvalid (the device is not a known SpaceMouse and no gamepad mapping is given).
[[nodiscard]] Expected<std::unique_ptr<jog::JogInput>> open_jog_input(const jog::JogSettings& settings);

}  // namespace qservo::drivers
