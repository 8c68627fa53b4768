#pragma once
// Teach-in: keyframes taken from the device's measured pose, one at a time or as a whole
// hand-made move, made into a program file that plays back through the recorded poses.
// `qservod` (record, save) and `qservo teach` share it.
//
// Conventions:
//  - Poses come in as measured device angles [rad] and are kept as q_world_body = FK(angles),
//    with the angles they came from (for the timing of the next key).
//  - A key recorded without a time comes after the previous key's end (its t plus its hold)
//    by a comfortable move time: the rest-to-rest joint move between the two poses at half the
//    velocity and a quarter of the acceleration limits (twice the fastest), at least
//    kMinKeySpacing_s, rounded up to 0.1 s. The first key is at t = 0.
//  - A live recording (begin_live, add_live_sample, end_live) keeps the measured poses at up
//    to kLiveRate_hz and is reduced, at its end, to the fewest keys whose interpolation (the
//    recorder's method) stays within a pointing tolerance of every sample (refit_recording).
//    Its keys follow the keys before it as recorded keys do; times within it are the
//    recording's own.
//  - save() writes a program that the device can play: checked as `qservo check` does, and
//    marked `retime: true` only when the recorded times would break a limit (playback then
//    stretches time; the poses stay the same).
//  - Not thread-safe: one owner (qservod's command handler serialises its callers).
#include <optional>
#include <string>
#include <vector>

#include "qservo/base/expected.hpp"
#include "qservo/base/units.hpp"
#include "qservo/device/device_model.hpp"
#include "qservo/interpolation/program.hpp"
#include "qservo/interpolation/refit.hpp"
#include "qservo/joints/kinematics.hpp"

namespace qservo::teach {

inline constexpr double kMinKeySpacing_s = 0.5;
/// The default pointing tolerance of a live recording's reduction [rad] (0.05°).
inline constexpr double kDefaultLiveTolerance_rad = 0.05 * kRadPerDeg;
inline constexpr double kLiveRate_hz = 100.0;
/// Longest live recording [s] (30 min at kLiveRate_hz: 180 000 samples, ~10 MB).
inline constexpr double kMaxLiveDuration_s = 1800.0;

struct LiveSummary {
  std::size_t samples = 0;     ///< measured poses kept
  std::size_t keys = 0;        ///< keyframes the move was reduced to
  double max_error_rad = 0.0;  ///< the reduced move's largest pointing error from the samples
  double duration_s = 0.0;
  double first_t_s = 0.0;  ///< the first and last pose kept, on the clock of add_live_sample
  double last_t_s = 0.0;
};

struct SaveResult {
  std::string path;
  std::size_t keys = 0;
  double duration_s = 0.0;
  bool retime = false;                  ///< the saved program asks to be retimed
  std::optional<double> tolerance_rad;  ///< the largest live-recording error, when there was one
};

class Recorder {
 public:
  Recorder(const KinematicChain& chain, DeviceModel model, Method method = Method::kSquad);

  /// Appends FK(measured) as a keyframe at t_s (absent: after the previous key's end by a
  /// comfortable move time) holding hold_s. The error names the field (t, hold, joints).
  [[nodiscard]] Expected<Keyframe> record(const JointVector& measured_rad, std::optional<double> t_s = {},
                                          double hold_s = 0.0);
  /// Removes the last keyframe (of a live recording: its last reduced key); false when none.
  bool remove_last();
  void clear();
  [[nodiscard]] const std::vector<Keyframe>& keyframes() const noexcept { return keys_; }
  [[nodiscard]] Method method() const noexcept { return method_; }

  /// Starts keeping measured poses (a recording already running is restarted).
  void begin_live();
  [[nodiscard]] bool live() const noexcept { return live_; }
  /// One measured pose at t_s (any origin, increasing); kept at up to kLiveRate_hz, up to
  /// kMaxLiveDuration_s (then ignored; end_live says so).
  void add_live_sample(double t_s, const JointVector& measured_rad);
  /// Ends the recording and appends its reduced keys.
  [[nodiscard]] Expected<LiveSummary> end_live(double tolerance_rad = kDefaultLiveTolerance_rad);

  /// The keys as a validated program.
  [[nodiscard]] Expected<Program> program(const std::string& name) const;
  /// Writes the program file (human-friendly: see host::format_program), checked for the device.
  [[nodiscard]] Expected<SaveResult> save(const std::string& path, const std::string& name,
                                          const std::string& how = "recorded with qservo teach-in") const;

 private:
  [[nodiscard]] double next_time(const JointVector& joints_rad) const;

  const KinematicChain* chain_;
  DeviceModel model_;
  Method method_;
  std::vector<Keyframe> keys_;
  std::vector<JointVector> joints_;  ///< the measured angles of each key
  std::optional<double> tolerance_rad_;
  /// The finest time grid a live recording's refit needed (round_key_times places: 2, 3, or 4
  /// for its times as recorded): the saved file keeps it.
  int time_decimals_ = 2;

  bool live_ = false;
  bool live_truncated_ = false;
  std::vector<PoseSample> samples_;
  std::vector<JointVector> sample_joints_;
};

}  // namespace qservo::teach
