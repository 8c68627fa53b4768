#pragma once
// Emulated serial line timing for the RTU server. A pseudo-terminal moves bytes instantly,
// so without this a rate test would see no physics at all; with it, each exchange takes what
// it takes on a real half-duplex line (docs/reference/generic-register-map.md, register_codec.hpp):
//
//   request on the wire ─ 3.5-char gap ─ execute, reply on the wire ─ 3.5-char gap ─ next
//
// Conventions:
//  - Times are DeviceTime on one monotonic clock. A request is taken to start on the wire when
//    it arrived or when the line became free, whichever is later (a master that does not keep
//    the silence, like libmodbus, is made to wait for it, never rewarded).
//  - The device detects the end of a request after the gap, as a real slave's t3.5 timer does.
//  - Disabled (TCP, or --no-wire-timing), every time below is "now".
//  - Without gaps (the byte protocols, ByteServer: their frames carry their own length or
//    start byte, not a silence), frames only queue behind each other on the line.
#include <cstddef>

#include "qservo/device/device.hpp"
#include "qservo/protocol/register_codec.hpp"

namespace qservo::sim {

class WireLine {
 public:
  WireLine() = default;
  WireLine(codec::CharFormat format, bool enabled, bool gaps = true) noexcept
      : format_(format), enabled_(enabled), gaps_(gaps) {}

  /// When a request of `bytes` that arrived at `arrived` may be executed.
  [[nodiscard]] DeviceTime request_executes_at(DeviceTime arrived, std::size_t bytes) const noexcept {
    if (!enabled_) return arrived;
    const DeviceTime start = arrived > free_at_ ? arrived : free_at_;
    return start + duration(codec::frame_time_s(bytes, format_) + gap_s());
  }
  /// When a reply of `bytes` whose transmission starts at `start` has fully arrived.
  [[nodiscard]] DeviceTime reply_arrives_at(DeviceTime start, std::size_t bytes) const noexcept {
    return enabled_ ? start + duration(codec::frame_time_s(bytes, format_)) : start;
  }
  /// The line carried its last frame until `end`; it is free one gap later.
  void frame_ended(DeviceTime end) noexcept { free_at_ = enabled_ ? end + duration(gap_s()) : end; }
  /// When the line is free for the next frame.
  [[nodiscard]] DeviceTime free_at() const noexcept { return free_at_; }
  [[nodiscard]] bool enabled() const noexcept { return enabled_; }
  [[nodiscard]] const codec::CharFormat& format() const noexcept { return format_; }

 private:
  [[nodiscard]] double gap_s() const noexcept { return gaps_ ? codec::inter_frame_gap_s(format_) : 0.0; }
  static DeviceTime duration(double s) noexcept { return DeviceTime(static_cast<DeviceTime::rep>(s * 1e9 + 0.5)); }

  codec::CharFormat format_{};
  bool enabled_ = false;
  bool gaps_ = true;
  DeviceTime free_at_{0};
};

}  // namespace qservo::sim
