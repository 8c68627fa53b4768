// Fuzz target: a trajectory_msgs/JointTrajectory as a peer on the DDS domain sends it, checked by
// trajectory_check for a fixed camera gimbal (yaw continuous, roll ±45°, pitch -100°..120°) at a
// fixed time. The input bytes are decoded into the message with capped counts (names from the
// axes, near misses and raw bytes; values as small angles or raw doubles; times and stamps near
// the interesting edges or raw). The check must never throw or crash; a refusal must name a
// field and say why; an accepted goal must keep every promise of trajectory_check.hpp.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "fuzz_check.hpp"
#include "qservo/dds/trajectory_check.hpp"

namespace {

using qservo::ros::JointTrajectory;
using qservo::ros::RosTime;
using qservo::ros::TrajectoryPoint;

constexpr double kNow = 1797552000.5;
constexpr double kDeg = std::numbers::pi / 180.0;

/// Reads the input front to back; past its end every read is zero.
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  std::uint8_t byte() { return at_ < size_ ? data_[at_++] : 0; }
  /// The next sizeof(T) bytes as a T, in the host's byte order.
  template <typename T>
  T raw() {
    std::uint8_t b[sizeof(T)];
    for (std::size_t i = 0; i < sizeof b; ++i) b[i] = byte();
    T v;
    std::memcpy(&v, b, sizeof v);
    return v;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t at_ = 0;
};

std::string name(Bytes& in) {
  static const char* const kNames[] = {"yaw", "roll", "pitch", "tilt", "", "Yaw"};
  const std::uint8_t pick = in.byte() % 7;
  if (pick < 6) return kNames[pick];
  std::string s(in.byte() % 16, '\0');
  for (char& c : s) c = static_cast<char>(in.byte());
  return s;
}

double value(Bytes& in) {
  if (in.byte() % 4 != 0) return static_cast<double>(in.raw<std::int16_t>()) * 0.01 * kDeg;  // ±327°
  return in.raw<double>();
}

std::vector<double> values(Bytes& in) {
  std::vector<double> v(in.byte() % 5);
  for (double& x : v) x = value(in);
  return v;
}

/// `sec + add`, held at the largest sec a message can carry (a raw previous time may be it).
std::int32_t later(std::int32_t sec, std::int32_t add) {
  return sec > std::numeric_limits<std::int32_t>::max() - add ? std::numeric_limits<std::int32_t>::max() : sec + add;
}

RosTime duration(Bytes& in, std::int32_t previous_sec) {
  switch (in.byte() % 4) {
    case 0: return {later(previous_sec, in.byte() % 3), in.raw<std::uint32_t>() % 1'100'000'000u};
    case 1: return {0, 0};
    case 2: return {in.raw<std::int32_t>(), in.raw<std::uint32_t>()};
    default: return {later(previous_sec, 1), 0};
  }
}

RosTime stamp(Bytes& in) {
  const auto now_sec = static_cast<std::int32_t>(kNow);
  switch (in.byte() % 4) {
    case 0: return {};
    case 1: return {now_sec + static_cast<std::int8_t>(in.byte()) / 16, in.raw<std::uint32_t>() % 1'000'000'000u};
    case 2: return {now_sec, 500'000'000u - static_cast<std::uint32_t>(in.byte()) * 1'000'000u};  // near now
    default: return {in.raw<std::int32_t>(), in.raw<std::uint32_t>()};
  }
}

qservo::JointLimits gimbal_limits() {
  qservo::JointLimits l;
  l.count = 3;
  l[0] = {0.0, 0.0, 180.0 * kDeg, 720.0 * kDeg, true};
  l[1] = {-45.0 * kDeg, 45.0 * kDeg, 120.0 * kDeg, 600.0 * kDeg, false};
  l[2] = {-100.0 * kDeg, 120.0 * kDeg, 150.0 * kDeg, 600.0 * kDeg, false};
  return l;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::vector<std::string> axes = {"yaw", "roll", "pitch"};
  static const qservo::JointLimits limits = gimbal_limits();
  Bytes in(data, size);
  JointTrajectory t;
  t.stamp = stamp(in);
  t.joint_names.resize(in.byte() % 5);
  for (std::string& n : t.joint_names) n = name(in);
  t.points.resize(in.byte() % 9);
  std::int32_t sec = 0;
  for (TrajectoryPoint& p : t.points) {
    p.positions = values(in);
    if (in.byte() % 2 == 0) p.velocities = values(in);
    if (in.byte() % 2 == 0) p.accelerations = values(in);
    p.time_from_start = duration(in, sec);
    sec = p.time_from_start.sec;
  }

  const auto goal = qservo::ros::check_trajectory(t, axes, limits, kNow);
  if (!goal) {
    QSERVO_FUZZ_CHECK(!goal.error().field.empty() && !goal.error().message.empty());
    return 0;
  }
  QSERVO_FUZZ_CHECK(t.joint_names.size() == axes.size() && !t.points.empty());
  QSERVO_FUZZ_CHECK(goal->times_s.size() == t.points.size() && goal->positions_rad.size() == t.points.size());
  for (std::size_t i = 0; i < goal->times_s.size(); ++i) {
    QSERVO_FUZZ_CHECK(std::isfinite(goal->times_s[i]) && goal->times_s[i] >= 0.0);
    QSERVO_FUZZ_CHECK(i == 0 || goal->times_s[i] > goal->times_s[i - 1]);
    for (std::size_t a = 0; a < axes.size(); ++a) {
      const double x = goal->positions_rad[i][a];
      QSERVO_FUZZ_CHECK(std::isfinite(x) && limits[static_cast<Eigen::Index>(a)].within_travel(x));
    }
  }
  QSERVO_FUZZ_CHECK(goal->times_s.back() > 0.0);
  const double stamp_s = static_cast<double>(t.stamp.sec) + static_cast<double>(t.stamp.nanosec) * 1e-9;
  if (goal->start_now) {
    QSERVO_FUZZ_CHECK((t.stamp.sec == 0 && t.stamp.nanosec == 0) || stamp_s >= kNow - qservo::ros::kStampGrace_s);
  } else {
    QSERVO_FUZZ_CHECK(goal->start_realtime_s == stamp_s && stamp_s > kNow);
  }
  return 0;
}
