#pragma once
// A program: timed keyframe orientations and the method that interpolates them.
//
// Conventions:
//  - Times are seconds from program start, strictly increasing; a key's hold keeps its
//    orientation for hold_s seconds after t_s, so the next key must come after t_s + hold_s.
//  - Orientations are unit quaternions q_world_body (body +x is the boresight).
//  - The program ends at the last key's t_s + hold_s. It starts and ends at rest, and rests
//    at both ends of every hold.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "qservo/base/expected.hpp"
#include "qservo/rotation/quaternion.hpp"

namespace qservo {

/// Interpolation methods (docs/reference/interpolation.md).
enum class Method : std::uint8_t {
  kSquad = 0,          ///< Squad with interval-weighted control points: C1 for any spacing (default)
  kSquadShoemake = 1,  ///< classic Shoemake Squad: C1 only for equal spacing (kept to show the defect)
  kSlerp = 2,          ///< piecewise slerp: constant ω per segment, jumps at keys
  kNlerp = 3,          ///< normalised lerp: slerp's arc, non-constant speed
  kEuler = 4,          ///< linear in intrinsic ZYX Euler angles: a baseline with gimbal-lock trouble
  kSpring = 5,         ///< the seed report's minimum tangential curvature curve (offline build)
  kC2 = 6,             ///< rotation-vector cubic spline, continuous angular acceleration
};
inline constexpr Method kAllMethods[] = {Method::kSquad, Method::kSquadShoemake, Method::kSlerp, Method::kNlerp,
                                         Method::kEuler, Method::kSpring,        Method::kC2};
[[nodiscard]] std::string_view to_string(Method m) noexcept;
/// "squad", "squad-shoemake", "slerp", "nlerp", "euler", "spring", "c2".
[[nodiscard]] Expected<Method> parse_method(std::string_view name);

struct Keyframe {
  double t_s = 0.0;     ///< [s] from program start
  Quat q;               ///< q_world_body, unit
  double hold_s = 0.0;  ///< [s] >= 0: stay at q this long after t_s
};

struct Program {
  std::string name;
  Method method = Method::kSquad;
  std::vector<Keyframe> keyframes;
  bool retime = false;  ///< stretch time until the device's limits hold (planner)
};

/// Minimum angle between consecutive keys' distance and a half turn [rad]: closer to 180°
/// than this the shortest path is ill-conditioned and the program is refused.
inline constexpr double kAmbiguousHalfTurnTolerance = 1e-6;

/// Longest program accepted [s] (about 11.5 days): keeps every sample count and time grid
/// far inside exact integer and double arithmetic.
inline constexpr double kMaxProgramDuration = 1e6;

/// Shortest interval a program may contain [s]: from a key (or the end of its hold) to the next
/// key, and any non-zero hold; so also the shortest program. 1 ms is ten periods of the fastest
/// control rate a device file accepts (10 kHz): every interval then reaches a device as at
/// least ten setpoints, and lies on at least one sample of any grid down to 1 kHz. Keys closer
/// than that cannot be played by any device (a 90° turn in 1e-12 s needs 1.6e12 rad/s), and
/// on the grids of sample, joints and check they would fall between two samples unseen.
inline constexpr double kMinInterval = 1e-3;

/// Validates a program once (the error names the keyframe index and the field):
/// finite, strictly increasing times, non-negative holds that end before the next key, an end
/// (last time plus its hold) no later than kMaxProgramDuration, no interval (key to key, hold
/// end to key, a non-zero hold) shorter than kMinInterval,
/// at least two keys unless a key holds, no consecutive keys within
/// kAmbiguousHalfTurnTolerance of 180° apart. Normalises the quaternions and aligns their
/// hemispheres (once, along the sequence).
[[nodiscard]] Expected<Program> validate(Program program);

}  // namespace qservo
