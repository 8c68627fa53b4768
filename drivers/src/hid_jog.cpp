#include "qservo/drivers/hid_jog.hpp"

#include <hidapi.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cstdlib>
#include <cwchar>
#include <string_view>

namespace qservo::drivers {
namespace {

// hid_init once; hid_exit when the process exits (after every source is closed: sources are
// not static).
bool hidapi_started() {
  static const bool ok = [] {
    if (hid_init() != 0) return false;
    std::atexit([] { hid_exit(); });
    return true;
  }();
  return ok;
}

// UTF-8 of a wide string (UCS-4 on Linux) into `out`; at most `out.size()` bytes, cut at a
// whole character. Allocation-free, for the gone reason.
std::size_t utf8_into(const wchar_t* w, std::span<char> out) noexcept {
  std::size_t n = 0;
  if (w == nullptr) return 0;
  for (; *w != L'\0'; ++w) {
    const auto c = static_cast<std::uint32_t>(*w);
    std::array<char, 4> b{};
    std::size_t len = 0;
    if (c < 0x80) {
      b[0] = static_cast<char>(c);
      len = 1;
    } else if (c < 0x800) {
      b = {static_cast<char>(0xC0 | (c >> 6)), static_cast<char>(0x80 | (c & 0x3F))};
      len = 2;
    } else if (c < 0x10000) {
      b = {static_cast<char>(0xE0 | (c >> 12)), static_cast<char>(0x80 | ((c >> 6) & 0x3F)),
           static_cast<char>(0x80 | (c & 0x3F))};
      len = 3;
    } else if (c < 0x110000) {
      b = {static_cast<char>(0xF0 | (c >> 18)), static_cast<char>(0x80 | ((c >> 12) & 0x3F)),
           static_cast<char>(0x80 | ((c >> 6) & 0x3F)), static_cast<char>(0x80 | (c & 0x3F))};
      len = 4;
    } else {
      continue;
    }
    if (n + len > out.size()) break;
    std::copy_n(b.begin(), len, out.begin() + static_cast<std::ptrdiff_t>(n));
    n += len;
  }
  return n;
}

std::string utf8(const wchar_t* w) {
  if (w == nullptr) return {};
  std::string out(4 * std::wcslen(w), '\0');
  out.resize(utf8_into(w, out));
  return out;
}

std::string hid_error_text(hid_device* dev) {
  std::string t = utf8(hid_error(dev));
  return t.empty() ? "unknown hidapi error" : t;
}

class HidSource final : public jog::ReportSource {
 public:
  HidSource(hid_device* dev, std::string name) : dev_(dev), name_(std::move(name)) {}
  ~HidSource() override { hid_close(dev_); }

  jog::ReadResult read(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) noexcept override {
    if (gone_) return gone_result();
    const auto ms = static_cast<int>(std::clamp<std::chrono::milliseconds::rep>(timeout.count(), 0, INT_MAX));
    const int n = hid_read_timeout(dev_, buffer.data(), buffer.size(), ms);
    if (n > 0) return {jog::ReadStatus::kReport, static_cast<std::size_t>(n), {}};
    if (n == 0) return {jog::ReadStatus::kTimeout, 0, {}};
    gone_ = true;
    static constexpr std::string_view kPrefix = "device vanished: ";
    std::copy(kPrefix.begin(), kPrefix.end(), reason_.begin());
    reason_size_ = kPrefix.size() + utf8_into(hid_error(dev_), std::span<char>(reason_).subspan(kPrefix.size()));
    if (reason_size_ == kPrefix.size()) {
      static constexpr std::string_view kUnknown = "read failed";
      std::copy(kUnknown.begin(), kUnknown.end(), reason_.begin() + static_cast<std::ptrdiff_t>(reason_size_));
      reason_size_ += kUnknown.size();
    }
    return gone_result();
  }
  std::string_view name() const noexcept override { return name_; }

 private:
  jog::ReadResult gone_result() const noexcept {
    return {jog::ReadStatus::kGone, 0, std::string_view(reason_.data(), reason_size_)};
  }

  hid_device* dev_;
  std::string name_;
  bool gone_ = false;
  std::array<char, 240> reason_{};
  std::size_t reason_size_ = 0;
};

// The interface of a multi-interface device worth opening: the multi-axis controller
// (usage page 1, usage 8), else the first one.
bool better(const HidDeviceEntry& a, const HidDeviceEntry& b) {
  auto axes = [](const HidDeviceEntry& e) { return e.usage_page == 1 && e.usage == 8; };
  return axes(a) && !axes(b);
}

}  // namespace

const char* kind_of(const HidDeviceEntry& e) noexcept {
  return e.spacemouse ? to_string(*e.spacemouse) : to_string(jog::ReportLayout::kGamepad);
}

Expected<std::vector<HidDeviceEntry>> enumerate_hid_devices() {
  if (!hidapi_started()) return fail("cannot start hidapi: " + hid_error_text(nullptr), ErrorKind::kFailed);
  std::vector<HidDeviceEntry> out;
  hid_device_info* list = hid_enumerate(0, 0);
  for (const hid_device_info* d = list; d != nullptr; d = d->next) {
    HidDeviceEntry e;
    e.id = {d->vendor_id, d->product_id};
    e.path = d->path != nullptr ? d->path : "";
    e.product = utf8(d->product_string);
    e.manufacturer = utf8(d->manufacturer_string);
    e.usage_page = d->usage_page;
    e.usage = d->usage;
    e.interface_number = d->interface_number;
    e.spacemouse = jog::spacemouse_layout(e.id);
    out.push_back(std::move(e));
  }
  hid_free_enumeration(list);
  std::stable_sort(out.begin(), out.end(),
                   [](const HidDeviceEntry& a, const HidDeviceEntry& b) { return a.path < b.path; });
  return out;
}

Expected<std::unique_ptr<jog::ReportSource>> open_hid_source(const jog::DeviceSelector& selector,
                                                             HidDeviceEntry* entry) {
  auto devices = enumerate_hid_devices();
  if (!devices) return devices.error();
  using Kind = jog::DeviceSelector::Kind;
  const HidDeviceEntry* pick = nullptr;
  for (const HidDeviceEntry& e : *devices) {
    const bool match = selector.kind == Kind::kPath    ? e.path == selector.path
                       : selector.kind == Kind::kUsbId ? e.id == selector.id
                                                       : e.spacemouse.has_value();
    if (match && (pick == nullptr || better(e, *pick))) pick = &e;
  }
  HidDeviceEntry chosen;
  if (pick != nullptr) {
    chosen = *pick;
  } else if (selector.kind == Kind::kPath) {
    chosen.path = selector.path;  // not listed: let hidapi say why it cannot open it
  } else if (selector.kind == Kind::kUsbId) {
    return fail("no HID device " + jog::to_string(selector.id) + " found (qservo inputs lists the devices present)",
                ErrorKind::kUnreachable);
  } else {
    return fail("no SpaceMouse found (qservo inputs lists the HID devices present)", ErrorKind::kUnreachable);
  }
  hid_device* dev = hid_open_path(chosen.path.c_str());
  if (dev == nullptr)
    return fail("cannot open " + chosen.path + ": " + hid_error_text(nullptr) +
                    " (a hidraw node is often root's only: see README, HID jog devices)",
                ErrorKind::kUnreachable);
  if (entry != nullptr) *entry = chosen;
  std::unique_ptr<jog::ReportSource> source =
      std::make_unique<HidSource>(dev, jog::to_string(chosen.id) + " " + chosen.path);
  return source;
}

Expected<std::unique_ptr<jog::JogInput>> open_jog_input(const jog::JogSettings& settings) {
  auto selector = jog::parse_device_selector(settings.device);
  if (!selector) return selector.error();
  auto shaping = jog::validate(settings.shaping);
  if (!shaping) return shaping.error();
  std::optional<jog::JogDecoder> decoder;
  if (settings.gamepad) {
    auto d = jog::JogDecoder::gamepad(*settings.gamepad);
    if (!d) return d.error();
    decoder = std::move(*d);
  }
  HidDeviceEntry entry;
  auto source = open_hid_source(*selector, &entry);
  if (!source) return source.error();
  if (!decoder) {
    if (!entry.spacemouse)
      return fail(std::string((*source)->name()) +
                  " is not a known SpaceMouse: give its axes in the device file's jog.gamepad mapping");
    decoder = jog::JogDecoder::spacemouse(*entry.spacemouse);
  }
  return std::make_unique<jog::JogInput>(std::move(*source), std::move(*decoder), *shaping);
}

}  // namespace qservo::drivers
