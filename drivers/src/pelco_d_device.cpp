#include "qservo/drivers/pelco_d_device.hpp"

#include <algorithm>
#include <cmath>

#include "byte_link.hpp"
#include "qservo/base/units.hpp"
#include "qservo/drivers/link_timing.hpp"

namespace qservo::drivers {
namespace {

using pelco_d::Axis;
constexpr std::array<Axis, 2> kAxes{Axis::kPan, Axis::kTilt};
// configure() and probe(): tries per query, and how long each waits at least (a head answers in
// a few ms; a loaded host and a USB adapter add tens).
constexpr int kContactTries = 3;
constexpr std::chrono::milliseconds kContactWait{150};
// Below these an axis counts as standing (one wire step per second; a hundredth of a degree).
constexpr double kMovingDps = 0.01;
constexpr double kReachedDeg = 0.02;

std::size_t index(Axis a) noexcept { return static_cast<std::size_t>(a); }

}  // namespace

PelcoDDevice::PelcoDDevice(const DeviceModel& model, const TransportSpec& transport,
                           const pelco_d::HeadSettings& settings)
    : model_(model), transport_(transport), settings_(settings) {}

PelcoDDevice::~PelcoDDevice() = default;

Expected<std::unique_ptr<PelcoDDevice>> PelcoDDevice::create(const DeviceModel& model, const TransportSpec& transport,
                                                             const pelco_d::HeadSettings& settings) {
  if (transport.kind != TransportKind::kPelcoD)
    return fail_at("transport.kind",
                   std::string("the Pelco-D driver does not speak '") + to_string(transport.kind) + "'");
  if (model.kinematics != Kinematics::kPanTilt || model.axes.size() != 2)
    return fail_at("kinematics", "a Pelco-D head is a pan-tilt head (two axes)");
  auto t = validate(transport);
  if (!t) return t.error().within("transport");
  auto s = pelco_d::validate(settings);
  if (!s) return s.error().within("pelco_d");
  if (!(model.rate_hz > 0.0) || !std::isfinite(model.rate_hz)) return fail_at("rate_hz", "must be positive");
  auto rate = pelco_d::check_rate(*t, model.rate_hz);
  if (!rate) return rate.error();
  std::unique_ptr<PelcoDDevice> dev(new PelcoDDevice(model, *t, *s));
  dev->budget_ = std::chrono::nanoseconds(std::llround(kPeriodBudget / model.rate_hz * 1e9));
  return dev;
}

std::string PelcoDDevice::endpoint() const {
  return link_ ? link_->name() : transport_.device + " " + std::to_string(transport_.baud) + " 8N1";
}

Expected<bool> PelcoDDevice::open() {
  if (link_) return true;
  auto l = detail::ByteLink::open(transport_);
  if (!l) {
    stats_.connect_failed();
    return l.error();
  }
  link_ = std::move(*l);
  stats_.connected();
  return true;
}

IoResult PelcoDDevice::broken() noexcept {
  stats_.record(LinkOutcome::kDisconnect);
  link_.reset();  // frees the port; configure() opens it again
  lifecycle_ = Lifecycle::kUnconfigured;
  following_ = false;
  return IoResult::kLost;
}

PelcoDDevice::Got PelcoDDevice::await(Axis axis, Clock::time_point deadline, std::uint16_t& value) noexcept {
  std::array<std::uint8_t, 64> buf{};
  bool other = false;  // something came, but not this answer
  for (;;) {
    const std::ptrdiff_t n = link_->receive(buf, deadline);
    if (n < 0) return Got::kBroken;
    if (n == 0) {
      stats_.record(other ? LinkOutcome::kFraming : LinkOutcome::kTimeout);
      return Got::kNone;
    }
    std::span<const std::uint8_t> in(buf.data(), static_cast<std::size_t>(n));
    pelco_d::Frame f;
    while (!in.empty()) {
      in = in.subspan(parser_.feed(in));
      for (pelco_d::Parsed p; (p = parser_.next(f)) != pelco_d::Parsed::kNone;) {
        if (p != pelco_d::Parsed::kFrame) continue;  // a general response: read and ignored
        const pelco_d::Meaning m = pelco_d::classify(f);
        if (f.address == transport_.address && m.kind == pelco_d::Kind::kPositionResponse && m.axis == axis) {
          value = f.value();
          stats_.record(LinkOutcome::kOk);
          return Got::kAnswer;
        }
        other = true;  // another head's frame, or a stale answer for the other axis: skipped
      }
    }
  }
}

Expected<std::uint16_t> PelcoDDevice::query(Axis axis) {
  const auto frame = pelco_d::encode(pelco_d::query_position(transport_.address, axis));
  const auto wait = std::max<std::chrono::nanoseconds>(
      kContactWait, std::chrono::nanoseconds(std::llround(3.0 * pelco_d::cycle_time_s(transport_.baud) * 1e9)));
  for (int attempt = 0; attempt < kContactTries; ++attempt) {
    link_->discard_input();
    parser_.reset();
    if (!link_->send(frame)) break;
    std::uint16_t value = 0;
    const Got g = await(axis, Clock::now() + wait, value);
    if (g == Got::kAnswer) return value;
    if (g == Got::kBroken) break;
  }
  return Error{"no answer from the Pelco-D head at address " + std::to_string(transport_.address) + " on " +
                   link_->name() + " to a " + (axis == Axis::kPan ? "pan" : "tilt") +
                   " position query (check the head's address, its baud rate and the A/B wires)",
               "", ErrorKind::kUnreachable};
}

Expected<DeviceInfo> PelcoDDevice::configure(DeviceTime t, const DeviceSettings&) {
  if (auto ok = open(); !ok) return ok.error();
  for (const Axis a : kAxes) {
    auto v = query(a);
    if (!v) {
      link_.reset();
      return v.error();
    }
    const std::size_t i = index(a);
    joint_deg_[i] = pelco_d::joint_from_head(settings_, a, pelco_d::from_hundredths(*v));
    target_deg_[i] = joint_deg_[i];
    read_at_[i] = t;
    have_reading_[i] = false;
    velocity_dps_[i] = 0.0;
  }
  lifecycle_ = Lifecycle::kInactive;
  following_ = false;
  DeviceInfo info;
  info.axis_count = 2;
  info.map_version = 0;
  return info;
}

IoResult PelcoDDevice::activate(DeviceTime) {
  if (lifecycle_ == Lifecycle::kUnconfigured || !link_) return IoResult::kLost;
  lifecycle_ = Lifecycle::kActive;
  following_ = false;
  return IoResult::kOk;
}

IoResult PelcoDDevice::deactivate(DeviceTime) {
  if (lifecycle_ == Lifecycle::kActive) lifecycle_ = Lifecycle::kInactive;
  following_ = false;
  return IoResult::kOk;
}

IoResult PelcoDDevice::exchange(DeviceTime t, const DeviceCommand& command, DeviceFeedback& feedback) noexcept {
  if (lifecycle_ != Lifecycle::kActive || !link_) return IoResult::kLost;
  stats_.cycle();
  const auto start = Clock::now();
  const bool enable = (command.control & bits(ControlBit::kEnable)) != 0;
  const bool quick_stop = (command.control & bits(ControlBit::kQuickStop)) != 0;
  following_ = enable && !quick_stop;

  // Set pan, set tilt (when following and representable), then the query: one write.
  std::array<std::uint8_t, 3 * pelco_d::kFrameBytes> out{};
  std::size_t used = 0;
  const auto put = [&](const pelco_d::Frame& f) noexcept {
    const auto b = pelco_d::encode(f);
    std::copy(b.begin(), b.end(), out.begin() + static_cast<std::ptrdiff_t>(used));
    used += b.size();
  };
  if (following_) {
    bool sendable = true;
    std::array<double, 2> deg{};
    for (const Axis a : kAxes) {
      const std::size_t i = index(a);
      const AxisSpec& spec = model_.axes[i];
      const double p = command.position_rad[i];
      constexpr double kTolerance = 1e-9;
      sendable = sendable && std::isfinite(p) &&
                 (spec.continuous || (p >= spec.min_rad - kTolerance && p <= spec.max_rad + kTolerance));
      deg[i] = p * kDegPerRad;
    }
    if (sendable) {
      for (const Axis a : kAxes) {
        const std::size_t i = index(a);
        put(pelco_d::set_position(transport_.address, a,
                                  pelco_d::to_hundredths(pelco_d::head_from_joint(settings_, a, deg[i]))));
        target_deg_[i] = deg[i];
      }
    }
  }
  const Axis asked = next_query_;
  next_query_ = asked == Axis::kPan ? Axis::kTilt : Axis::kPan;
  put(pelco_d::query_position(transport_.address, asked));

  // What is waiting now answers an earlier cycle's query: it is not this cycle's feedback.
  link_->discard_input();
  parser_.reset();
  if (!link_->send(std::span<const std::uint8_t>(out.data(), used))) return broken();
  std::uint16_t value = 0;
  const Got g = await(asked, start + budget_, value);
  if (g == Got::kBroken) return broken();
  if (g == Got::kNone) return IoResult::kMissed;

  const std::size_t q = index(asked);
  const double joint = pelco_d::joint_from_head(settings_, asked, pelco_d::from_hundredths(value), joint_deg_[q]);
  const double dt = std::chrono::duration<double>(t - read_at_[q]).count();
  velocity_dps_[q] = have_reading_[q] && dt > 0.0 ? (joint - joint_deg_[q]) / dt : 0.0;
  joint_deg_[q] = joint;
  read_at_[q] = t;
  have_reading_[q] = true;

  DeviceFeedback fb;
  fb.heartbeat_echo = command.heartbeat;  // the answer came to this cycle's own query
  fb.axis_count = 2;
  bool moving = false;
  for (const Axis a : kAxes) {
    const std::size_t i = index(a);
    // The axis not asked this cycle was read a cycle or more ago: its reading is carried to now
    // by its estimated velocity, and no further than the target it was moving to (a head stops
    // there), so a moving axis is not reported a cycle behind where it is.
    double now_deg = joint_deg_[i];
    if (i != q && have_reading_[i]) {
      const double age = std::chrono::duration<double>(t - read_at_[i]).count();
      const double ahead = now_deg + velocity_dps_[i] * age;
      const double lo = std::min(now_deg, target_deg_[i]), hi = std::max(now_deg, target_deg_[i]);
      now_deg = following_ ? std::clamp(ahead, lo, hi) : now_deg;
    }
    fb.position_rad[i] = now_deg * kRadPerDeg;
    fb.velocity_rad_s[i] = velocity_dps_[i] * kRadPerDeg;
    moving = moving || std::abs(velocity_dps_[i]) > kMovingDps ||
             (following_ && std::abs(target_deg_[i] - joint_deg_[i]) > kReachedDeg);
  }
  if (following_) fb.status |= bits(StatusBit::kEnabled);
  if (moving) fb.status |= bits(StatusBit::kMoving);
  if (quick_stop) fb.status |= bits(StatusBit::kQuickStop);
  stats_.round_trip(Clock::now() - start);
  feedback = fb;
  return quick_stop ? IoResult::kHold : IoResult::kOk;
}

Expected<PelcoDReport> PelcoDDevice::probe() {
  if (auto ok = open(); !ok) return ok.error();
  PelcoDReport r;
  r.address = transport_.address;
  for (const Axis a : kAxes) {
    auto v = query(a);
    if (!v) return v.error();
    const double joint = pelco_d::joint_from_head(settings_, a, pelco_d::from_hundredths(*v));
    (a == Axis::kPan ? r.pan_hundredths : r.tilt_hundredths) = *v;
    (a == Axis::kPan ? r.pan_joint_deg : r.tilt_joint_deg) = joint;
  }
  return r;
}

}  // namespace qservo::drivers
