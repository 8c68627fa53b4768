#pragma once
// A jog device end to end: a ReportSource, its decoder and a shaper. poll() drains what the
// source has, decodes it and answers the command for now. This is what `qservo teach` and the
// daemon's jog poll; drivers/include/qservo/drivers/hid_jog.hpp opens one from a device file's `jog:` settings.
//
// Conventions:
//  - poll(now_s) reads without waiting, at most kMaxReportsPerPoll reports (a device cannot
//    starve the caller), and stamps each with now_s: call it at the rate you command the
//    loop (a few tens of Hz), on one thread.
//  - `pressed` accumulates the actions pressed by any report since the previous poll, so a
//    click between two polls is not lost.
//  - poll() is noexcept and allocation-free.
#include <cstddef>
#include <memory>
#include <string_view>

#include "qservo/jog/jog_decode.hpp"
#include "qservo/jog/jog_shaper.hpp"
#include "qservo/jog/report_source.hpp"

namespace qservo::jog {

class JogInput {
 public:
  static constexpr std::size_t kMaxReportsPerPoll = 64;

  /// Preconditions: source is not null, validate(shaping) succeeded.
  JogInput(std::unique_ptr<ReportSource> source, JogDecoder decoder, const JogShaping& shaping);

  [[nodiscard]] JogCommand poll(double now_s) noexcept;

  /// The source's reason once gone, else the stop's own words.
  [[nodiscard]] std::string_view stop_reason(JogStop stop) const noexcept;
  [[nodiscard]] const DecodeCounters& counters() const noexcept { return decoder_.counters(); }
  [[nodiscard]] const JogReading& reading() const noexcept { return decoder_.reading(); }
  [[nodiscard]] std::string_view name() const noexcept { return source_->name(); }
  [[nodiscard]] ReportLayout layout() const noexcept { return decoder_.layout(); }

 private:
  std::unique_ptr<ReportSource> source_;
  JogDecoder decoder_;
  JogShaper shaper_;
  std::uint32_t pressed_ = 0;
};

}  // namespace qservo::jog
