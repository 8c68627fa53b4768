#pragma once
// The port of a source of HID input reports. drivers/ implements it with hidapi; tests replay
// recorded streams through it on a simulated clock.
//
// Conventions:
//  - read() fills `buffer` with one report exactly as hid_read gives it (byte 0 is the report
//    id for a device that numbers its reports) and returns its size; a report longer than the
//    buffer is cut to it. A timeout of 0 polls without waiting.
//  - kGone is final: the device vanished (unplugged, permission revoked); `reason` says why in
//    the source's words and stays valid as long as the source. Later reads return kGone too.
//  - read() is noexcept and does not allocate.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace qservo::jog {

/// Longest report read [bytes] (a full-speed USB interrupt packet).
inline constexpr std::size_t kMaxReportBytes = 64;

enum class ReadStatus : std::uint8_t {
  kReport = 0,   ///< one report in the buffer
  kTimeout = 1,  ///< nothing within the timeout
  kGone = 2,     ///< the device vanished; final
};

struct ReadResult {
  ReadStatus status = ReadStatus::kTimeout;
  std::size_t size = 0;     ///< [bytes] of the report (kReport)
  std::string_view reason;  ///< why it is gone (kGone)
};

class ReportSource {
 public:
  virtual ~ReportSource() = default;
  ReportSource() = default;
  ReportSource(const ReportSource&) = delete;
  ReportSource& operator=(const ReportSource&) = delete;

  [[nodiscard]] virtual ReadResult read(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) noexcept = 0;
  /// What the source reads from, for messages ("256f:c62e /dev/hidraw3").
  [[nodiscard]] virtual std::string_view name() const noexcept = 0;
};

}  // namespace qservo::jog
