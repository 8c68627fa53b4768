#pragma once
// Decoding of HID input reports from jog devices into a JogReading: six normalised channels
// and an action bitmask. Pure: bytes in, numbers out; no I/O, no clock.
//
// Conventions:
//  - A report is the bytes hid_read gives: for a device that numbers its reports, byte 0 is the
//    report id (hidapi 0.13). Offsets in a GamepadMapping count from that byte 0.
//  - Channels are tx ty tz rx ry rz (JogChannel), each in [-1, 1]; for a SpaceMouse they are in
//    the device's own frame as it reports it: x to the operator's right, y towards the
//    operator, z down (right-handed), rotations about those axes by the right-hand rule. Raw
//    counts are divided by kSpaceMouseFullScale and clamped. jog_shaper.hpp maps them to the
//    world.
//  - 3Dconnexion layouts, chosen by vendor and product id (kSpaceMouseSixAxisIds is the one
//    table of the newer models): kSeparate: report 1 = translation, report 2 = rotation (three
//    int16 little-endian each), report 3 = buttons; kSixAxis: report 1 = translation then
//    rotation (six int16 LE, 12 bytes after the id), report 3 = buttons.
//  - buttons: bit k is action k (JogAction). A SpaceMouse's button k+1 is bit k, so the left
//    button records and the right one deletes the last keyframe.
//  - A report too short for its id, or one whose id the layout uses but cannot be read, is
//    rejected and counted and leaves the reading as it was; a report id the layout does not
//    use (battery, LEDs) is ignored and counted. Nothing is read beyond the report's length.
//  - feed() is noexcept and allocation-free; building a decoder validates its mapping once.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "qservo/base/expected.hpp"
#include "qservo/jog/report_source.hpp"

namespace qservo::jog {

inline constexpr std::size_t kJogChannels = 6;
/// One of the six channels of a reading.
enum class JogChannel : std::uint8_t { kTx = 0, kTy = 1, kTz = 2, kRx = 3, kRy = 4, kRz = 5 };
[[nodiscard]] constexpr const char* to_string(JogChannel c) noexcept {
  switch (c) {
    case JogChannel::kTx: return "tx";
    case JogChannel::kTy: return "ty";
    case JogChannel::kTz: return "tz";
    case JogChannel::kRx: return "rx";
    case JogChannel::kRy: return "ry";
    case JogChannel::kRz: return "rz";
  }
  return "?";
}
/// "tx" .. "rz"; nullopt for anything else.
[[nodiscard]] std::optional<JogChannel> channel_from_string(std::string_view name) noexcept;

/// What a button does; bit `k` of JogReading::buttons is action k.
enum class JogAction : std::uint8_t {
  kRecord = 0,      ///< record the current pose as a keyframe (SpaceMouse left button)
  kDeleteLast = 1,  ///< delete the last keyframe (SpaceMouse right button)
  kFaster = 2,      ///< next speed step
  kSlower = 3,      ///< previous speed step
  kStop = 4,        ///< stop jogging at once
};
inline constexpr std::size_t kJogActions = 5;
[[nodiscard]] constexpr const char* to_string(JogAction a) noexcept {
  switch (a) {
    case JogAction::kRecord: return "record";
    case JogAction::kDeleteLast: return "delete";
    case JogAction::kFaster: return "faster";
    case JogAction::kSlower: return "slower";
    case JogAction::kStop: return "stop";
  }
  return "?";
}
[[nodiscard]] std::optional<JogAction> action_from_string(std::string_view name) noexcept;
[[nodiscard]] constexpr std::uint32_t bit(JogAction a) noexcept { return 1u << static_cast<unsigned>(a); }

/// What the device last said.
struct JogReading {
  std::array<double, kJogChannels> axes{};  ///< tx ty tz rx ry rz, each in [-1, 1]
  std::uint32_t buttons = 0;                ///< bit k = JogAction k held
  bool valid = false;                       ///< at least one axis report has been decoded
};

/// How a device's reports are laid out.
enum class ReportLayout : std::uint8_t {
  kSpaceMouseSeparate = 0,  ///< 3Dconnexion: reports 1 (translation), 2 (rotation), 3 (buttons)
  kSpaceMouseSixAxis = 1,   ///< 3Dconnexion: report 1 with all six axes, report 3 (buttons)
  kGamepad = 2,             ///< any HID device, read through a GamepadMapping
};
[[nodiscard]] constexpr const char* to_string(ReportLayout l) noexcept {
  switch (l) {
    case ReportLayout::kSpaceMouseSeparate: return "SpaceMouse (separate reports)";
    case ReportLayout::kSpaceMouseSixAxis: return "SpaceMouse (six-axis report)";
    case ReportLayout::kGamepad: return "HID";
  }
  return "?";
}

/// A USB vendor and product id.
struct UsbId {
  std::uint16_t vendor = 0;
  std::uint16_t product = 0;
  friend constexpr bool operator==(UsbId, UsbId) = default;
};

/// Raw SpaceMouse count at full deflection (about; larger values are clamped to 1).
inline constexpr double kSpaceMouseFullScale = 350.0;
/// 3Dconnexion's vendor ids (Logitech's, used by older models, and 3Dconnexion's own).
inline constexpr std::array<std::uint16_t, 2> kSpaceMouseVendors{0x046D, 0x256F};
/// Models that send all six axes in one report (wireless and newer wired ones).
inline constexpr std::array<UsbId, 5> kSpaceMouseSixAxisIds{{
    {0x256F, 0xC62E},  // SpaceMouse Wireless (cable)
    {0x256F, 0xC62F},  // SpaceMouse Wireless (receiver)
    {0x256F, 0xC631},  // SpaceMouse Pro Wireless (cable)
    {0x256F, 0xC632},  // SpaceMouse Pro Wireless (receiver)
    {0x256F, 0xC652},  // Universal Receiver
}};
/// Older models (separate reports); a 3Dconnexion id outside both tables is not a SpaceMouse
/// (Logitech's vendor id covers mice and keyboards too).
inline constexpr std::array<UsbId, 11> kSpaceMouseSeparateIds{{
    {0x046D, 0xC603},  // SpaceMouse Plus XT
    {0x046D, 0xC605},  // CADman
    {0x046D, 0xC606},  // SpaceMouse Classic
    {0x046D, 0xC621},  // SpaceBall 5000
    {0x046D, 0xC623},  // SpaceTraveler
    {0x046D, 0xC625},  // SpacePilot
    {0x046D, 0xC626},  // SpaceNavigator
    {0x046D, 0xC627},  // SpaceExplorer
    {0x046D, 0xC628},  // SpaceNavigator for Notebooks
    {0x046D, 0xC629},  // SpacePilot Pro
    {0x046D, 0xC62B},  // SpaceMouse Pro
}};
/// The SpaceMouse layout of a device from the two tables above, or nullopt when it is not a
/// known SpaceMouse (a model missing from the tables is listed as "HID": add it there).
[[nodiscard]] std::optional<ReportLayout> spacemouse_layout(UsbId id) noexcept;

/// One gamepad axis: where its value sits in which report, and which channel it drives.
struct GamepadAxis {
  std::uint8_t report_id = 0;  ///< byte 0 must equal it; 0: the device does not number reports
  std::uint16_t offset = 0;    ///< [byte] of the value's first (low) byte, from byte 0
  std::uint8_t bits = 8;       ///< 8 or 16 (little-endian)
  bool is_signed = false;      ///< two's complement
  std::int32_t raw_min = 0;    ///< raw value at -1 (after sign extension)
  std::int32_t raw_max = 255;  ///< raw value at +1; the midpoint is 0
  JogChannel channel = JogChannel::kRz;
  bool invert = false;
};
/// One gamepad button: a bit of a byte of a report, and the action it triggers.
struct GamepadButton {
  std::uint8_t report_id = 0;
  std::uint16_t offset = 0;  ///< [byte]
  std::uint8_t bit = 0;      ///< 0..7
  JogAction action = JogAction::kRecord;
};
struct GamepadMapping {
  std::vector<GamepadAxis> axes;
  std::vector<GamepadButton> buttons;
};
/// Checks a mapping (bits 8/16, raw_min < raw_max within the size's range, bit 0..7); the
/// error's field names the entry ("axes[1].max").
[[nodiscard]] Expected<GamepadMapping> validate(GamepadMapping mapping);

/// Counts of what feed() did with each report.
struct DecodeCounters {
  std::uint64_t accepted = 0;  ///< decoded into the reading
  std::uint64_t rejected = 0;  ///< malformed or short: the reading did not change
  std::uint64_t ignored = 0;   ///< a report id the layout does not use
};

/// What feed() made of one report.
enum class DecodeResult : std::uint8_t {
  kAccepted = 0,  ///< the reading was updated
  kRejected = 1,  ///< malformed or short; counted, the reading is unchanged
  kIgnored = 2,   ///< a report the layout does not use
};

/// Turns reports into the current reading. Holds the state a separate-report SpaceMouse
/// spreads over several reports.
class JogDecoder {
 public:
  /// A SpaceMouse decoder (kSeparate or kSixAxis).
  static JogDecoder spacemouse(ReportLayout layout) noexcept;
  /// A gamepad decoder; the mapping is validated.
  static Expected<JogDecoder> gamepad(GamepadMapping mapping);

  DecodeResult feed(std::span<const std::uint8_t> report) noexcept;
  [[nodiscard]] const JogReading& reading() const noexcept { return reading_; }
  [[nodiscard]] const DecodeCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] ReportLayout layout() const noexcept { return layout_; }

 private:
  explicit JogDecoder(ReportLayout layout) noexcept : layout_(layout) {}
  DecodeResult feed_spacemouse(std::span<const std::uint8_t> report) noexcept;
  DecodeResult feed_gamepad(std::span<const std::uint8_t> report) noexcept;

  ReportLayout layout_;
  GamepadMapping mapping_;
  JogReading reading_;
  DecodeCounters counters_;
};

}  // namespace qservo::jog
