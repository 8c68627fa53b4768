#pragma once
// What a device file's `jog:` section says: which HID device, how its reports are decoded,
// how readings become velocities. A value type; the config loader fills and validates it,
// drivers/include/qservo/drivers/hid_jog.hpp opens the device it names.
//
// Conventions:
//  - The device selector is "VVVV:PPPP" (hexadecimal USB vendor and product id, 4 digits
//    each, any case), a device path (it starts with '/', e.g. /dev/hidraw3), or empty: the
//    first SpaceMouse found.
//  - With a gamepad mapping the reports are decoded through it whatever the device's ids;
//    without one the device must be a SpaceMouse of jog_decode.hpp's tables.
#include <optional>
#include <string>
#include <string_view>

#include "qservo/base/expected.hpp"
#include "qservo/jog/jog_decode.hpp"
#include "qservo/jog/jog_shaper.hpp"

namespace qservo::jog {

struct JogSettings {
  std::string device;                     ///< selector; empty: the first SpaceMouse
  JogShaping shaping;                     ///< defaults: deadband 0.1, expo 0.3, 30 deg/s, 200 ms
  std::optional<GamepadMapping> gamepad;  ///< decode with this mapping instead of a SpaceMouse layout
};

/// A parsed device selector.
struct DeviceSelector {
  enum class Kind : std::uint8_t {
    kFirstSpaceMouse = 0,  ///< empty text
    kUsbId = 1,            ///< "VVVV:PPPP"
    kPath = 2,             ///< "/dev/hidrawN" or any other path hidapi accepts
  };
  Kind kind = Kind::kFirstSpaceMouse;
  UsbId id;
  std::string path;
};
/// The selector rule above; the error says what a selector looks like.
[[nodiscard]] Expected<DeviceSelector> parse_device_selector(std::string_view text);
/// "256f:c62e" (lower case, four digits each).
[[nodiscard]] std::string to_string(UsbId id);

}  // namespace qservo::jog
