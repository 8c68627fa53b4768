// Fuzz target: the simulator side of Pelco-D, the bytes a host (or another head's controller on
// the same RS-485 line) sends to qservo-sim's head. The first byte sets the case: bits 0..3 the
// chunking (1..16 bytes a call), bit 4 the head's address (255 instead of 1), bit 5 the head's
// settings (pan left, tilt down, zeros 180° and 350° instead of right, up and 0°), bit 6 a drive
// fault at 5 ms, bit 7 feedback frozen at 3 ms. Time advances 1 ms per chunk. Invariants:
//  - every reply is one whole 7-byte frame that parses back alone, a position response from the
//    head's own address, and no more replies than queries the input could hold;
//  - the position it reports is inside the axis's travel (as the head's own angle mapped back);
//  - the drive stays finite and within its travel.
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "fuzz_check.hpp"
#include "qservo/base/units.hpp"
#include "qservo/sim/pelco_d_head.hpp"

namespace pd = qservo::pelco_d;

namespace {

qservo::DeviceModel head_model() {
  auto axis = [](const char* name, qservo::Vec3 v, double lo, double hi, double vel) {
    qservo::AxisSpec a;
    a.name = name;
    a.axis = v;
    a.min_rad = lo * qservo::kRadPerDeg;
    a.max_rad = hi * qservo::kRadPerDeg;
    a.max_vel_rad_s = vel * qservo::kRadPerDeg;
    a.max_acc_rad_s2 = 4 * vel * qservo::kRadPerDeg;
    return a;
  };
  qservo::DeviceModel m;
  m.kinematics = qservo::Kinematics::kPanTilt;
  m.axes = {axis("pan", qservo::Vec3::UnitZ(), -170, 170, 60), axis("tilt", qservo::Vec3::UnitY(), -60, 30, 40)};
  m.rate_hz = 20;
  return *qservo::validate(m);
}

// A position the drive may reach: its travel, plus what a stop may overshoot.
constexpr double kToleranceRad = 0.2;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const qservo::DeviceModel model = head_model();
  static const qservo::sim::SimParams params = *qservo::sim::validate(qservo::sim::SimParams{}, model);
  const std::uint8_t mode = data[0];
  const std::uint8_t address = (mode & 0x10) ? 255 : 1;
  pd::HeadSettings s;
  if (mode & 0x20) {
    s.pan_positive = pd::PanPositive::kLeft;
    s.tilt_positive = pd::TiltPositive::kDown;
    s.zero_pan_deg = 180.0;
    s.zero_tilt_deg = 350.0;
  }
  qservo::sim::FaultPlan plan;
  if (mode & 0x40) plan.drive_fault_at = qservo::DeviceTime(std::chrono::milliseconds(5));
  if (mode & 0x80) plan.freeze_feedback_at = qservo::DeviceTime(std::chrono::milliseconds(3));
  auto made = qservo::sim::PelcoDHead::create(model, params, address, s, plan);
  QSERVO_FUZZ_CHECK(made.has_value());
  qservo::sim::PelcoDHead& head = **made;

  const std::size_t chunk = 1 + mode % 16u;
  const std::span<const std::uint8_t> rest(data + 1, size - 1);
  qservo::sim::ByteReplies out;
  qservo::DeviceTime t{0};
  std::size_t replies = 0;
  for (std::size_t at = 0; at < rest.size(); at += chunk) {
    const std::size_t n = at + chunk <= rest.size() ? chunk : rest.size() - at;
    t += std::chrono::milliseconds(1);
    out.clear();
    head.receive(t, rest.subspan(at, n), out);
    head.advance(t, out);
    for (std::size_t i = 0; i < out.count(); ++i) {
      const auto f = out.frame(i);
      QSERVO_FUZZ_CHECK(f.size() == pd::kFrameBytes);
      pd::Parser p;
      pd::Frame g;
      QSERVO_FUZZ_CHECK(p.feed(f) == f.size());
      QSERVO_FUZZ_CHECK(p.next(g) == pd::Parsed::kFrame);
      QSERVO_FUZZ_CHECK(p.next(g) == pd::Parsed::kNone && p.buffered() == 0);
      QSERVO_FUZZ_CHECK(g.address == address);
      const pd::Meaning m = pd::classify(g);
      QSERVO_FUZZ_CHECK(m.kind == pd::Kind::kPositionResponse);
      const std::size_t j = static_cast<std::size_t>(m.axis);
      const double joint_rad = pd::joint_from_head(s, m.axis, pd::from_hundredths(g.value())) * qservo::kRadPerDeg;
      QSERVO_FUZZ_CHECK(joint_rad >= model.axes[j].min_rad - kToleranceRad &&
                        joint_rad <= model.axes[j].max_rad + kToleranceRad);
      ++replies;
    }
  }
  // One answer per query, and a query takes a whole frame of input.
  QSERVO_FUZZ_CHECK(replies <= rest.size() / pd::kFrameBytes);
  QSERVO_FUZZ_CHECK(head.executed() + head.foreign() + head.ignored() <= rest.size() / pd::kFrameBytes);
  const qservo::DeviceFeedback fb = head.feedback();
  for (std::size_t j = 0; j < model.axes.size(); ++j) {
    QSERVO_FUZZ_CHECK(std::isfinite(fb.position_rad[j]) && std::isfinite(fb.velocity_rad_s[j]));
    QSERVO_FUZZ_CHECK(fb.position_rad[j] >= model.axes[j].min_rad - kToleranceRad &&
                      fb.position_rad[j] <= model.axes[j].max_rad + kToleranceRad);
  }
  return 0;
}
