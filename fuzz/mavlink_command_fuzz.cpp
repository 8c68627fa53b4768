// Fuzz target: the simulator side of the MAVLink gimbal, the bytes a manager sends to
// qservo-sim's gimbal device (sim::MavlinkGimbal::receive). The first byte picks the chunking
// (1 + byte % 32), bit 6 a continuous yaw (the gimbal then reports SUPPORTS_INFINITE_YAW and
// NaN yaw limits), bit 7 a drive fault at (byte & 0x3F) ms; time advances 1 ms per chunk, and
// the gimbal's own stream (advance) runs between chunks. Every frame the gimbal emits must be
// one whole, valid, unsigned MAVLink 2 frame from the gimbal's ids (parsing back alone), one
// of the messages it sends (HEARTBEAT, COMMAND_ACK, GIMBAL_DEVICE_INFORMATION,
// GIMBAL_DEVICE_ATTITUDE_STATUS) with a unit q in its status; the drive must stay finite and
// within its travel.
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz_check.hpp"
#include "qservo/base/units.hpp"
#include "qservo/sim/mavlink_gimbal.hpp"

namespace mav = qservo::mavlink;

namespace {

qservo::DeviceModel gimbal(bool continuous_yaw) {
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
  m.name = "fuzz-gimbal";
  m.kinematics = qservo::Kinematics::kGimbal3;
  m.axes = {axis("yaw", qservo::Vec3::UnitZ(), -170, 170), axis("roll", qservo::Vec3::UnitX(), -45, 45),
            axis("pitch", qservo::Vec3::UnitY(), -45, 90)};
  m.axes[0].continuous = continuous_yaw;
  m.rate_hz = 100;
  return *qservo::validate(m);
}

void check_emitted(std::span<const std::uint8_t> bytes, const mav::GimbalSettings& ids) {
  mav::Parser p;
  int frames = 0;
  p.feed(bytes, [&](const mav::Frame& f) {
    ++frames;
    QSERVO_FUZZ_CHECK(f.sysid == ids.target_system && f.compid == ids.target_component);
    QSERVO_FUZZ_CHECK(f.incompat_flags == 0);
    QSERVO_FUZZ_CHECK(mav::kHeaderBytes + f.len + mav::kChecksumBytes == bytes.size());
    switch (static_cast<mav::MsgId>(f.msgid)) {
      case mav::MsgId::kHeartbeat: {
        const auto hb = mav::unpack_heartbeat(f);
        QSERVO_FUZZ_CHECK(hb.type == static_cast<std::uint8_t>(mav::MavType::kGimbal));
        break;
      }
      case mav::MsgId::kCommandAck: break;
      case mav::MsgId::kGimbalDeviceInformation: {
        const auto i = mav::unpack_information(f);
        QSERVO_FUZZ_CHECK(i.caps() & mav::cap_flags::kHasPitchAxis);
        break;
      }
      case mav::MsgId::kGimbalDeviceAttitudeStatus: {
        const auto s = mav::unpack_attitude_status(f);
        double n2 = 0.0;
        for (const float c : s.q) {
          QSERVO_FUZZ_CHECK(std::isfinite(c));
          n2 += static_cast<double>(c) * static_cast<double>(c);
        }
        QSERVO_FUZZ_CHECK(std::abs(n2 - 1.0) < 1e-5);
        QSERVO_FUZZ_CHECK(std::isfinite(s.angular_velocity_x) && std::isfinite(s.angular_velocity_y) &&
                          std::isfinite(s.angular_velocity_z));
        break;
      }
      default: QSERVO_FUZZ_CHECK(false && "a message the gimbal does not send");
    }
  });
  QSERVO_FUZZ_CHECK(frames == 1);
  QSERVO_FUZZ_CHECK(p.counts().bad_checksum == 0 && p.counts().skipped_bytes == 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const qservo::DeviceModel bounded = gimbal(false);
  static const qservo::DeviceModel endless = gimbal(true);
  const qservo::DeviceModel& model = (data[0] & 0x40) ? endless : bounded;
  static const qservo::sim::SimParams params = *qservo::sim::validate(qservo::sim::SimParams{}, bounded);
  qservo::sim::FaultPlan plan;
  if (data[0] & 0x80) plan.drive_fault_at = qservo::DeviceTime(std::chrono::milliseconds(data[0] & 0x3F));
  const mav::GimbalSettings ids{};
  auto made = qservo::sim::MavlinkGimbal::create(model, params, ids, plan);
  QSERVO_FUZZ_CHECK(made.has_value());
  qservo::sim::MavlinkGimbal& g = **made;
  const std::size_t chunk = 1 + data[0] % 32u;
  const std::span<const std::uint8_t> rest(data + 1, size - 1);
  qservo::sim::ByteReplies out;
  qservo::DeviceTime t{0};
  for (std::size_t at = 0; at < rest.size(); at += chunk) {
    const std::size_t n = at + chunk <= rest.size() ? chunk : rest.size() - at;
    t += std::chrono::milliseconds(1);
    out.clear();
    g.receive(t, rest.subspan(at, n), out);
    g.advance(t, out);
    for (std::size_t i = 0; i < out.count(); ++i) check_emitted(out.frame(i), ids);
  }
  QSERVO_FUZZ_CHECK(g.status_interval() >= qservo::DeviceTime{0});
  const qservo::DeviceFeedback fb = g.feedback();
  for (std::size_t j = 0; j < model.axes.size(); ++j) {
    QSERVO_FUZZ_CHECK(std::isfinite(fb.position_rad[j]) && std::isfinite(fb.velocity_rad_s[j]));
    if (model.axes[j].continuous) continue;
    // The drive clamps its demand to the travel; a stop may overshoot by its tolerance.
    QSERVO_FUZZ_CHECK(fb.position_rad[j] >= model.axes[j].min_rad - 0.2 &&
                      fb.position_rad[j] <= model.axes[j].max_rad + 0.2);
  }
  return 0;
}
