#include "qservo/jog/jog_settings.hpp"

#include <array>

namespace qservo::jog {
namespace {

std::optional<std::uint16_t> hex4(std::string_view t) noexcept {
  if (t.size() != 4) return std::nullopt;
  unsigned v = 0;
  for (const char ch : t) {
    unsigned d = 0;
    if (ch >= '0' && ch <= '9')
      d = static_cast<unsigned>(ch - '0');
    else if (ch >= 'a' && ch <= 'f')
      d = static_cast<unsigned>(ch - 'a' + 10);
    else if (ch >= 'A' && ch <= 'F')
      d = static_cast<unsigned>(ch - 'A' + 10);
    else
      return std::nullopt;
    v = v * 16 + d;
  }
  return static_cast<std::uint16_t>(v);
}

}  // namespace

Expected<DeviceSelector> parse_device_selector(std::string_view text) {
  DeviceSelector s;
  if (text.empty()) return s;
  if (text.front() == '/') {
    s.kind = DeviceSelector::Kind::kPath;
    s.path = std::string(text);
    return s;
  }
  const auto colon = text.find(':');
  const auto vendor = colon == std::string_view::npos ? std::nullopt : hex4(text.substr(0, colon));
  const auto product = colon == std::string_view::npos ? std::nullopt : hex4(text.substr(colon + 1));
  if (!vendor || !product)
    return fail("'" + std::string(text) +
                "' is not a device: give VVVV:PPPP (hexadecimal vendor:product, e.g. 256f:c62e) or a path such as "
                "/dev/hidraw0");
  s.kind = DeviceSelector::Kind::kUsbId;
  s.id = {*vendor, *product};
  return s;
}

std::string to_string(UsbId id) {
  static constexpr std::array<char, 16> kDigits{'0', '1', '2', '3', '4', '5', '6', '7',
                                                '8', '9', 'a', 'b', 'c', 'd', 'e', 'f'};
  std::string out(9, ':');
  for (int i = 0; i < 4; ++i) {
    const int shift = 12 - 4 * i;
    out[static_cast<std::size_t>(i)] = kDigits[(id.vendor >> shift) & 0xF];
    out[static_cast<std::size_t>(5 + i)] = kDigits[(id.product >> shift) & 0xF];
  }
  return out;
}

}  // namespace qservo::jog
