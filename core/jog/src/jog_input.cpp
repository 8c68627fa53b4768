#include "qservo/jog/jog_input.hpp"

#include <array>
#include <utility>

namespace qservo::jog {

JogInput::JogInput(std::unique_ptr<ReportSource> source, JogDecoder decoder, const JogShaping& shaping)
    : source_(std::move(source)), decoder_(std::move(decoder)), shaper_(shaping) {}

JogCommand JogInput::poll(double now_s) noexcept {
  std::array<std::uint8_t, kMaxReportBytes> buffer{};
  for (std::size_t n = 0; n < kMaxReportsPerPoll && !shaper_.is_gone(); ++n) {
    const ReadResult r = source_->read(buffer, std::chrono::milliseconds(0));
    if (r.status == ReadStatus::kTimeout) break;
    if (r.status == ReadStatus::kGone) {
      shaper_.gone(r.reason);
      break;
    }
    const std::uint32_t before = decoder_.reading().buttons;
    if (decoder_.feed(std::span<const std::uint8_t>(buffer.data(), std::min(r.size, buffer.size()))) !=
        DecodeResult::kAccepted)
      continue;
    pressed_ |= decoder_.reading().buttons & ~before;
    shaper_.update(decoder_.reading(), now_s);
  }
  JogCommand c = shaper_.command(now_s);
  c.pressed = shaper_.is_gone() ? 0 : std::exchange(pressed_, 0u);
  return c;
}

std::string_view JogInput::stop_reason(JogStop stop) const noexcept {
  if (stop == JogStop::kGone) return shaper_.gone_reason();
  return to_string(stop);
}

}  // namespace qservo::jog
