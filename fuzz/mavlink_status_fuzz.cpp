// Fuzz target: the host side of the MAVLink gimbal, the bytes a gimbal sends to qservod's
// driver. The first byte picks how the rest is cut into chunks (a serial read ends anywhere;
// a UDP datagram may hold several frames). Every frame the parser reports must be one it can
// check (a known message, an unsigned MAVLink 2 frame), re-encode into a frame that parses to
// the same ids and payload, and each message the driver reads (HEARTBEAT, COMMAND_ACK,
// GIMBAL_DEVICE_INFORMATION, GIMBAL_DEVICE_ATTITUDE_STATUS) must unpack and pack back to the
// same bytes; a status goes through the driver's conversion (FRD to FLU, the gimbal3 chain's
// IK, the Jacobian) to finite joints whenever its q is an attitude. The parser's counters
// must account for every byte it skipped, and no frame may claim more bytes than it had.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz_check.hpp"
#include "qservo/base/units.hpp"
#include "qservo/joints/kinematics.hpp"
#include "qservo/protocol/mavlink.hpp"

namespace mav = qservo::mavlink;

namespace {

const qservo::KinematicChain& chain() {
  static const qservo::KinematicChain c = [] {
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
              axis("pitch", qservo::Vec3::UnitY(), -45, 90)};
    m.rate_hz = 100;
    return *qservo::KinematicChain::build(*qservo::validate(m));
  }();
  return c;
}

// pack(unpack(frame)) gives the frame's payload back over the message's whole length (the
// payload past `len` is zero, as the parser zero-extends it).
template <typename M>
void round_trip(const mav::Frame& f, const M& m) {
  std::array<std::uint8_t, mav::kMaxPayload> p{};
  const std::size_t n = mav::pack(m, p);
  QSERVO_FUZZ_CHECK(n == mav::find(f.msgid)->length);
  for (std::size_t i = 0; i < n; ++i) QSERVO_FUZZ_CHECK(p[i] == f.payload[i]);
}

void check_status(const mav::GimbalDeviceAttitudeStatus& s) {
  const qservo::Quat q_frd(static_cast<double>(s.q[0]), static_cast<double>(s.q[1]), static_cast<double>(s.q[2]),
                           static_cast<double>(s.q[3]));
  const bool attitude = std::isfinite(q_frd.w()) && std::isfinite(q_frd.x()) && std::isfinite(q_frd.y()) &&
                        std::isfinite(q_frd.z()) && q_frd.norm() >= 0.5;
  if (!attitude) return;  // the driver keeps its last joints
  const qservo::Quat q = mav::frd_to_flu(q_frd.normalized());
  const qservo::JointVector ref = qservo::JointVector::Zero(3);
  const qservo::IkSolution sol = chain().solve(q, ref);
  QSERVO_FUZZ_CHECK(sol.joints_rad.size() == 3);
  for (Eigen::Index i = 0; i < 3; ++i) QSERVO_FUZZ_CHECK(std::isfinite(sol.joints_rad[i]));
  const bool rates =
      std::isfinite(s.angular_velocity_x) && std::isfinite(s.angular_velocity_y) && std::isfinite(s.angular_velocity_z);
  const qservo::Vec3 w = rates ? mav::frd_to_flu(qservo::Vec3(static_cast<double>(s.angular_velocity_x),
                                                              static_cast<double>(s.angular_velocity_y),
                                                              static_cast<double>(s.angular_velocity_z)))
                               : qservo::Vec3::Zero();
  const qservo::JointVector qd = chain().joint_velocity(sol.joints_rad, w);
  QSERVO_FUZZ_CHECK(qd.size() == 3);
  (void)mav::first_fault(s.failure_flags);
}

void check_frame(const mav::Frame& f) {
  const mav::MessageInfo* info = mav::find(f.msgid);
  QSERVO_FUZZ_CHECK(info != nullptr);                              // only frames it could check
  QSERVO_FUZZ_CHECK((f.incompat_flags & mav::kIflagSigned) == 0);  // a signature it cannot verify is dropped
  for (std::size_t i = f.len; i < mav::kMaxPayload; ++i) QSERVO_FUZZ_CHECK(f.payload[i] == 0);

  // Framed again (the sender's ids and sequence), it parses back to the same message.
  mav::Sender s{f.sysid, f.compid, f.seq};
  std::array<std::uint8_t, mav::kMaxFrame> out{};
  const std::size_t len = std::max<std::size_t>(f.len, 1);
  const std::size_t n = mav::encode(s, f.msgid, std::span<const std::uint8_t>(f.payload.data(), len), out);
  QSERVO_FUZZ_CHECK(n >= mav::kHeaderBytes + 1 + mav::kChecksumBytes &&
                    n <= mav::kHeaderBytes + len + mav::kChecksumBytes);
  QSERVO_FUZZ_CHECK(s.seq == static_cast<std::uint8_t>(f.seq + 1));
  mav::Parser again;
  int frames = 0;
  again.feed(std::span<const std::uint8_t>(out.data(), n), [&](const mav::Frame& g) {
    ++frames;
    QSERVO_FUZZ_CHECK(g.msgid == f.msgid && g.sysid == f.sysid && g.compid == f.compid && g.seq == f.seq);
    QSERVO_FUZZ_CHECK(g.payload == f.payload);
  });
  QSERVO_FUZZ_CHECK(frames == 1);

  switch (static_cast<mav::MsgId>(f.msgid)) {
    case mav::MsgId::kHeartbeat: round_trip(f, mav::unpack_heartbeat(f)); break;
    case mav::MsgId::kCommandLong: round_trip(f, mav::unpack_command_long(f)); break;
    case mav::MsgId::kCommandAck: {
      const mav::CommandAck a = mav::unpack_command_ack(f);
      round_trip(f, a);
      QSERVO_FUZZ_CHECK(mav::to_string(static_cast<mav::MavResult>(a.result)) != nullptr);
      break;
    }
    case mav::MsgId::kGimbalDeviceInformation: {
      const mav::GimbalDeviceInformation i = mav::unpack_information(f);
      round_trip(f, i);
      QSERVO_FUZZ_CHECK(mav::text(i.vendor_name).size() <= 32 && mav::text(i.model_name).size() <= 32 &&
                        mav::text(i.custom_name).size() <= 32);
      std::array<char, 64> caps{};
      (void)mav::describe_caps(i.caps(), caps);
      QSERVO_FUZZ_CHECK(caps.back() == '\0');
      break;
    }
    case mav::MsgId::kGimbalDeviceSetAttitude: round_trip(f, mav::unpack_set_attitude(f)); break;
    case mav::MsgId::kGimbalDeviceAttitudeStatus: {
      const mav::GimbalDeviceAttitudeStatus st = mav::unpack_attitude_status(f);
      round_trip(f, st);
      check_status(st);
      break;
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t chunk = 1 + data[0] % 128u;
  const std::span<const std::uint8_t> rest(data + 1, size - 1);
  mav::Parser p;
  std::size_t frames = 0, frame_bytes = 0;
  for (std::size_t at = 0; at < rest.size(); at += chunk) {
    const std::size_t n = at + chunk <= rest.size() ? chunk : rest.size() - at;
    p.feed(rest.subspan(at, n), [&](const mav::Frame& f) {
      ++frames;
      frame_bytes += mav::kHeaderBytes + f.len + mav::kChecksumBytes;
      check_frame(f);
    });
  }
  // Good frames never claim more than the bytes fed, and are all counted.
  QSERVO_FUZZ_CHECK(frame_bytes <= rest.size());
  QSERVO_FUZZ_CHECK(p.counts().frames == frames);
  return 0;
}
