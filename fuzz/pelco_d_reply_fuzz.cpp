// Fuzz target: the host side of Pelco-D, the bytes a head (or anything else on the RS-485 line)
// sends back, through the parser the driver reads them with (general responses accepted) and
// the classification and angle mapping the driver applies to what it keeps. The first byte
// picks how the rest is cut into chunks (a serial port delivers any split) and the head
// settings the answers are mapped with. Invariants:
//  - every frame the parser gives has a good checksum (it re-encodes to a valid 7-byte frame);
//  - bytes are accounted for: fed = discarded + 7 × frames + 4 × general responses + buffered;
//  - a position response is exactly cmd1 0, cmd2 0x59 / 0x5B, value < 36000, and maps to a
//    finite joint angle within half a turn of the reading it is unwrapped near;
//  - after seven bytes that are not 0xFF nothing is left pending, and a good frame then parses.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz_check.hpp"
#include "qservo/protocol/pelco_d.hpp"

namespace pd = qservo::pelco_d;

namespace {

struct Counts {
  std::uint64_t frames = 0;
  std::uint64_t general = 0;
};

void check_frame(const pd::Frame& f, const pd::HeadSettings& s, std::array<double, 2>& near_deg) {
  const pd::Bytes b = pd::encode(f);
  QSERVO_FUZZ_CHECK(b[0] == pd::kSync && b[6] == pd::checksum(f));
  const pd::Meaning m = pd::classify(f);
  const bool response = f.cmd1 == 0 && (f.cmd2 == pd::kPanPositionResponse || f.cmd2 == pd::kTiltPositionResponse);
  QSERVO_FUZZ_CHECK((m.kind == pd::Kind::kPositionResponse) == (response && f.value() < pd::kFullTurn));
  if (m.kind != pd::Kind::kPositionResponse) return;
  QSERVO_FUZZ_CHECK(m.axis == (f.cmd2 == pd::kPanPositionResponse ? pd::Axis::kPan : pd::Axis::kTilt));
  // What the driver does with an answer: head angle -> joint angle near the last reading.
  const double head = pd::from_hundredths(f.value());
  QSERVO_FUZZ_CHECK(head >= 0.0 && head < 360.0);
  QSERVO_FUZZ_CHECK(pd::to_hundredths(head) == f.value());
  const std::size_t i = static_cast<std::size_t>(m.axis);
  const double joint = pd::joint_from_head(s, m.axis, head, near_deg[i]);
  QSERVO_FUZZ_CHECK(std::isfinite(joint));
  QSERVO_FUZZ_CHECK(std::abs(joint - near_deg[i]) <= 180.0 + 1e-9);
  // And back: the same wire value (within the rounding of a hundredth).
  const std::uint16_t again = pd::to_hundredths(pd::head_from_joint(s, m.axis, joint));
  const int diff = std::abs(static_cast<int>(again) - static_cast<int>(f.value()));
  QSERVO_FUZZ_CHECK(diff <= 1 || diff >= pd::kFullTurn - 1);
  near_deg[i] = joint;
}

void drain(pd::Parser& p, Counts& c, const pd::HeadSettings& s, std::array<double, 2>& near_deg) {
  pd::Frame f;
  for (pd::Parsed r; (r = p.next(f)) != pd::Parsed::kNone;) {
    if (r == pd::Parsed::kFrame) {
      ++c.frames;
      check_frame(f, s, near_deg);
    } else {
      ++c.general;
    }
  }
  // What waits is shorter than a frame (a candidate not yet decidable).
  QSERVO_FUZZ_CHECK(p.buffered() < pd::kFrameBytes);
}

void feed_all(pd::Parser& p, std::span<const std::uint8_t> in, Counts& c, const pd::HeadSettings& s,
              std::array<double, 2>& near_deg) {
  while (!in.empty()) {
    const std::size_t took = p.feed(in);
    // There is always room after a drain: at most 6 bytes wait in a 64-byte buffer.
    QSERVO_FUZZ_CHECK(took > 0);
    in = in.subspan(took);
    drain(p, c, s, near_deg);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t chunk = 1 + data[0] % 32u;
  pd::HeadSettings s;
  s.pan_positive = (data[0] & 0x20) ? pd::PanPositive::kLeft : pd::PanPositive::kRight;
  s.tilt_positive = (data[0] & 0x40) ? pd::TiltPositive::kDown : pd::TiltPositive::kUp;
  s.zero_pan_deg = (data[0] & 0x80) ? 180.0 : 0.0;
  s.zero_tilt_deg = (data[0] & 0x80) ? 359.99 : 0.0;
  std::array<double, 2> near_deg{0.0, 0.0};
  const std::span<const std::uint8_t> rest(data + 1, size - 1);
  pd::Parser p(true);
  Counts c;
  std::uint64_t fed = 0;
  for (std::size_t at = 0; at < rest.size(); at += chunk) {
    const std::size_t n = at + chunk <= rest.size() ? chunk : rest.size() - at;
    feed_all(p, rest.subspan(at, n), c, s, near_deg);
    fed += n;
    QSERVO_FUZZ_CHECK(fed == p.discarded() + pd::kFrameBytes * c.frames + pd::kGeneralResponseBytes * c.general +
                                 p.buffered());
  }
  // Seven bytes that are not a sync settle whatever was pending; a good frame then comes whole.
  static constexpr std::array<std::uint8_t, 7> kQuiet{};
  feed_all(p, kQuiet, c, s, near_deg);
  QSERVO_FUZZ_CHECK(p.buffered() == 0);
  const pd::Frame answer = pd::position_response(1, pd::Axis::kTilt, 12345);
  const pd::Bytes bytes = pd::encode(answer);
  QSERVO_FUZZ_CHECK(p.feed(bytes) == bytes.size());
  pd::Frame got;
  QSERVO_FUZZ_CHECK(p.next(got) == pd::Parsed::kFrame && got == answer);
  QSERVO_FUZZ_CHECK(p.next(got) == pd::Parsed::kNone && p.buffered() == 0);
  return 0;
}
