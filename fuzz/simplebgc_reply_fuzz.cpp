// Fuzz target: the host side of SimpleBGC, the bytes a controller sends back. The first byte
// picks how the rest is cut into chunks (frames split anywhere, as a serial port delivers
// them); every frame the parser accepts must carry a valid header and CRC, re-encode to the
// same bytes, and each payload the driver decodes (CMD_CONFIRM, CMD_ERROR, GET_ANGLES,
// BOARD_INFO) must round-trip or be refused, never read past its size.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz_check.hpp"
#include "qservo/protocol/simplebgc.hpp"

namespace sb = qservo::simplebgc;

namespace {

void check_frame(const sb::Frame& f) {
  QSERVO_FUZZ_CHECK(f.cmd != 0);
  std::array<std::uint8_t, sb::kMaxFrame> out{};
  const std::size_t n = sb::encode_frame(f.cmd, f.data(), out);
  QSERVO_FUZZ_CHECK(n == sb::frame_bytes(f.size));
  sb::Parser again;
  sb::Frame g;
  for (std::size_t i = 0; i < n; ++i) again.push(out[i]);
  QSERVO_FUZZ_CHECK(again.next(g));
  QSERVO_FUZZ_CHECK(g.cmd == f.cmd && g.size == f.size);
  for (std::size_t i = 0; i < f.size; ++i) QSERVO_FUZZ_CHECK(g.payload[i] == f.payload[i]);
  switch (f.cmd) {
    case sb::kCmdConfirm: {
      auto c = sb::decode_confirm(f.data());
      QSERVO_FUZZ_CHECK(c.has_value() == (f.size >= 1 && f.size <= 3));
      if (c) QSERVO_FUZZ_CHECK(c->cmd == f.payload[0]);
      break;
    }
    case sb::kCmdError: {
      auto e = sb::decode_error(f.data());
      QSERVO_FUZZ_CHECK(e.has_value() == (f.size >= 2 && f.size <= sb::kErrorPayload));
      if (e) QSERVO_FUZZ_CHECK(e->cmd == f.payload[0] && e->code == f.payload[1]);
      break;
    }
    case sb::kCmdGetAngles: {
      auto a = sb::decode_angles(f.data());
      QSERVO_FUZZ_CHECK(a.has_value() == (f.size == sb::kAnglesPayload));
      if (a) {
        std::array<std::uint8_t, sb::kAnglesPayload> p{};
        sb::encode(*a, p);
        for (std::size_t i = 0; i < p.size(); ++i) QSERVO_FUZZ_CHECK(p[i] == f.payload[i]);
        // Through a mapping to joints: finite, within the int16 range of angles.
        std::array<double, 3> q{}, qd{};
        sb::to_joints(sb::Mapping{{2, 0, 1}, {-1, 1, -1}}, *a, q, qd);
        for (const double v : q) QSERVO_FUZZ_CHECK(v == v && v <= 12.6 && v >= -12.6);
      }
      break;
    }
    case sb::kCmdBoardInfo: {
      auto b = sb::decode_board_info(f.data());
      QSERVO_FUZZ_CHECK(b.has_value() == (f.size >= 4));
      if (b) {
        std::array<char, 16> text{};
        (void)sb::firmware_text(b->firmware_version, text);
        QSERVO_FUZZ_CHECK(text[15] == '\0');
      }
      break;
    }
    default: break;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t chunk = 1 + data[0] % 64u;
  const std::span<const std::uint8_t> rest(data + 1, size - 1);
  sb::Parser p;
  std::size_t frames = 0;
  for (std::size_t at = 0; at < rest.size(); at += chunk) {
    const std::size_t n = at + chunk <= rest.size() ? chunk : rest.size() - at;
    p.feed(rest.subspan(at, n), [&](const sb::Frame& f) {
      ++frames;
      check_frame(f);
    });
  }
  // Every frame needs at least 6 bytes of its own.
  QSERVO_FUZZ_CHECK(frames <= rest.size() / sb::frame_bytes(0));
  return 0;
}
