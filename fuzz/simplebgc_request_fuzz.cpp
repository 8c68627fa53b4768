// Fuzz target: the simulator side of SimpleBGC, the bytes a host sends to qservo-sim's
// controller. The first byte picks the chunking; time advances 1 ms per chunk. Every reply the
// controller emits must be one whole, valid frame (it parses back alone), answer with an id
// the protocol defines, and the drive must stay finite and within its travel.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "fuzz_check.hpp"
#include "qservo/base/units.hpp"
#include "qservo/sim/simplebgc_controller.hpp"

namespace sb = qservo::simplebgc;

namespace {

qservo::DeviceModel gimbal() {
  auto axis = [](const char* name, qservo::Vec3 v, double lo, double hi) {
    qservo::AxisSpec a;
    a.name = name;
    a.axis = v;
    a.min_rad = lo * qservo::kRadPerDeg;
    a.max_rad = hi * qservo::kRadPerDeg;
    a.max_vel_rad_s = 150 * qservo::kRadPerDeg;
    a.max_acc_rad_s2 = 600 * qservo::kRadPerDeg;
    return a;
  };
  qservo::DeviceModel m;
  m.kinematics = qservo::Kinematics::kGimbal3;
  m.axes = {axis("yaw", qservo::Vec3::UnitZ(), -170, 170), axis("roll", qservo::Vec3::UnitX(), -45, 45),
            axis("pitch", qservo::Vec3::UnitY(), -100, 120)};
  m.rate_hz = 100;
  return *qservo::validate(m);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const qservo::DeviceModel model = gimbal();
  static const qservo::sim::SimParams params = *qservo::sim::validate(qservo::sim::SimParams{}, model);
  qservo::sim::FaultPlan plan;
  if (data[0] & 0x80) plan.drive_fault_at = qservo::DeviceTime(std::chrono::milliseconds(data[0] & 0x3F));
  auto made = qservo::sim::SimpleBgcController::create(model, params, sb::Mapping{{1, 2, 0}, {1, -1, 1}}, plan);
  QSERVO_FUZZ_CHECK(made.has_value());
  qservo::sim::SimpleBgcController& c = **made;
  const std::size_t chunk = 1 + data[0] % 32u;
  const std::span<const std::uint8_t> rest(data + 1, size - 1);
  qservo::sim::ByteReplies out;
  qservo::DeviceTime t{0};
  for (std::size_t at = 0; at < rest.size(); at += chunk) {
    const std::size_t n = at + chunk <= rest.size() ? chunk : rest.size() - at;
    t += std::chrono::milliseconds(1);
    out.clear();
    c.receive(t, rest.subspan(at, n), out);
    c.advance(t, out);
    for (std::size_t i = 0; i < out.count(); ++i) {
      const auto f = out.frame(i);
      sb::Parser p;
      sb::Frame g;
      for (const std::uint8_t b : f) p.push(b);
      QSERVO_FUZZ_CHECK(p.next(g));
      QSERVO_FUZZ_CHECK(sb::frame_bytes(g.size) == f.size());
      QSERVO_FUZZ_CHECK(g.cmd == sb::kCmdConfirm || g.cmd == sb::kCmdError || g.cmd == sb::kCmdGetAngles ||
                        g.cmd == sb::kCmdBoardInfo);
      QSERVO_FUZZ_CHECK(!p.next(g));
    }
  }
  const qservo::DeviceFeedback fb = c.feedback();
  for (std::size_t j = 0; j < model.axes.size(); ++j) {
    QSERVO_FUZZ_CHECK(std::isfinite(fb.position_rad[j]));
    // The drive clamps its demand to the travel; a stop may overshoot by its tolerance.
    QSERVO_FUZZ_CHECK(fb.position_rad[j] >= model.axes[j].min_rad - 0.2 &&
                      fb.position_rad[j] <= model.axes[j].max_rad + 0.2);
  }
  return 0;
}
