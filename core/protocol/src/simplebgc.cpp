#include "qservo/protocol/simplebgc.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>

#include "qservo/base/units.hpp"

namespace qservo::simplebgc {
namespace {

constexpr std::uint16_t kPolynomial = 0x8005;

void put16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v & 0xFF);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF);
}
std::uint16_t get16(const std::uint8_t* p) noexcept {
  return static_cast<std::uint16_t>(p[0] | (static_cast<std::uint16_t>(p[1]) << 8));
}
std::int16_t gets16(const std::uint8_t* p) noexcept { return static_cast<std::int16_t>(get16(p)); }
std::uint32_t get32(const std::uint8_t* p) noexcept {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

std::uint8_t header_checksum(std::uint8_t cmd, std::uint8_t size) noexcept {
  return static_cast<std::uint8_t>((cmd + size) & 0xFF);
}

// Rounds to the nearest integer unit, refusing what an int16 cannot hold.
bool to_int16(double units, std::int16_t& out) noexcept {
  if (!std::isfinite(units)) return false;
  const double r = std::round(units);
  if (r < std::numeric_limits<std::int16_t>::min() || r > std::numeric_limits<std::int16_t>::max()) return false;
  out = static_cast<std::int16_t>(r);
  return true;
}

Error size_error(const char* what, std::size_t got, std::size_t want) {
  return fail(std::string(what) + ": " + std::to_string(got) + " payload bytes, expected " + std::to_string(want));
}

}  // namespace

std::uint16_t crc16(std::span<const std::uint8_t> bytes) noexcept {
  std::uint16_t reg = 0;
  for (const std::uint8_t byte : bytes) {
    // Least significant bit first into a left-shifting (unreflected) register.
    for (int bit = 0; bit < 8; ++bit) {
      const bool in = ((byte >> bit) & 1u) != 0;
      const bool top = (reg & 0x8000u) != 0;
      reg = static_cast<std::uint16_t>(reg << 1);
      if (in != top) reg ^= kPolynomial;
    }
  }
  return reg;
}

std::size_t encode_frame(std::uint8_t cmd, std::span<const std::uint8_t> payload,
                         std::span<std::uint8_t> out) noexcept {
  if (payload.size() > kMaxPayload || out.size() < frame_bytes(payload.size())) return 0;
  const auto size = static_cast<std::uint8_t>(payload.size());
  out[0] = kStart;
  out[1] = cmd;
  out[2] = size;
  out[3] = header_checksum(cmd, size);
  if (!payload.empty()) std::memcpy(out.data() + kHeaderBytes, payload.data(), payload.size());
  const std::uint16_t crc = crc16(out.subspan(1, kHeaderBytes - 1 + payload.size()));
  put16(out.data() + kHeaderBytes + payload.size(), crc);
  return frame_bytes(payload.size());
}

void Parser::drop(std::size_t n) noexcept {
  n = std::min(n, len_);
  std::memmove(buf_.data(), buf_.data() + n, len_ - n);
  len_ -= n;
}

void Parser::push(std::uint8_t b) noexcept {
  // next() leaves at most an incomplete frame (kMaxFrame - 1 bytes), so there is room; the
  // guard keeps a caller that never calls next() from writing past the end.
  if (len_ == buf_.size()) drop(1);
  buf_[len_++] = b;
}

bool Parser::next(Frame& out) noexcept {
  for (;;) {
    // Skip to a start byte.
    std::size_t start = 0;
    while (start < len_ && buf_[start] != kStart) ++start;
    skipped_ += start;
    drop(start);
    if (len_ < kHeaderBytes) return false;
    const std::uint8_t cmd = buf_[1];
    const std::uint8_t size = buf_[2];
    if (cmd == 0 || header_checksum(cmd, size) != buf_[3]) {
      ++bad_headers_;
      drop(1);  // this '$' was not a frame's; search the bytes after it
      continue;
    }
    const std::size_t total = frame_bytes(size);
    if (len_ < total) return false;
    const std::uint16_t want = crc16({buf_.data() + 1, kHeaderBytes - 1 + size});
    if (get16(buf_.data() + kHeaderBytes + size) != want) {
      ++bad_crcs_;
      drop(1);
      continue;
    }
    out.cmd = cmd;
    out.size = size;
    std::memcpy(out.payload.data(), buf_.data() + kHeaderBytes, size);
    drop(total);
    return true;
  }
}

const char* to_string(Axis a) noexcept {
  switch (a) {
    case Axis::kRoll: return "roll";
    case Axis::kPitch: return "pitch";
    case Axis::kYaw: return "yaw";
  }
  return "?";
}

void encode(const Control& c, std::span<std::uint8_t, kControlPayload> out) noexcept {
  for (std::size_t i = 0; i < kAxes; ++i) out[i] = c.axis[i].mode;
  for (std::size_t i = 0; i < kAxes; ++i) {
    put16(out.data() + 3 + 4 * i, static_cast<std::uint16_t>(c.axis[i].speed));
    put16(out.data() + 5 + 4 * i, static_cast<std::uint16_t>(c.axis[i].angle));
  }
}

Expected<Control> decode_control(std::span<const std::uint8_t> p) {
  // The 13-byte form with one mode for all axes predates firmware 2.55b5; qservo sends 15.
  if (p.size() != kControlPayload) return size_error("CMD_CONTROL", p.size(), kControlPayload);
  Control c;
  for (std::size_t i = 0; i < kAxes; ++i) {
    c.axis[i].mode = p[i];
    c.axis[i].speed = gets16(p.data() + 3 + 4 * i);
    c.axis[i].angle = gets16(p.data() + 5 + 4 * i);
  }
  return c;
}

bool speed_angle(double angle_deg, double speed_dps, AxisControl& out) noexcept {
  AxisControl a;
  if (!to_int16(angle_deg / kDegPerAngleUnit, a.angle)) return false;
  if (to_int16(speed_dps / kDpsPerHighResSpeedUnit, a.speed)) {
    a.mode = static_cast<std::uint8_t>(Mode::kSpeedAngle) | kFlagHighResSpeed;
  } else {
    if (!to_int16(speed_dps / kDpsPerSpeedUnit, a.speed)) return false;
    a.mode = static_cast<std::uint8_t>(Mode::kSpeedAngle);
  }
  out = a;
  return true;
}

double speed_dps(const AxisControl& a) noexcept {
  return a.speed * ((a.mode & kFlagHighResSpeed) ? kDpsPerHighResSpeedUnit : kDpsPerSpeedUnit);
}

void encode(const Angles& a, std::span<std::uint8_t, kAnglesPayload> out) noexcept {
  for (std::size_t i = 0; i < kAxes; ++i) {
    put16(out.data() + 6 * i, static_cast<std::uint16_t>(a.axis[i].imu_angle));
    put16(out.data() + 6 * i + 2, static_cast<std::uint16_t>(a.axis[i].target_angle));
    put16(out.data() + 6 * i + 4, static_cast<std::uint16_t>(a.axis[i].target_speed));
  }
}

Expected<Angles> decode_angles(std::span<const std::uint8_t> p) {
  if (p.size() != kAnglesPayload) return size_error("CMD_GET_ANGLES", p.size(), kAnglesPayload);
  Angles a;
  for (std::size_t i = 0; i < kAxes; ++i) {
    a.axis[i].imu_angle = gets16(p.data() + 6 * i);
    a.axis[i].target_angle = gets16(p.data() + 6 * i + 2);
    a.axis[i].target_speed = gets16(p.data() + 6 * i + 4);
  }
  return a;
}

void encode(const BoardInfo& b, std::span<std::uint8_t, kBoardInfoPayload> out) noexcept {
  std::fill(out.begin(), out.end(), std::uint8_t{0});
  out[0] = b.board_version;
  put16(out.data() + 1, b.firmware_version);
  out[3] = b.state_flags;
  put16(out.data() + 4, b.board_features);
  out[6] = b.connection_flag;
  put32(out.data() + 7, b.firmware_extra_id);
  put16(out.data() + 11, b.board_features_ext);
  // 13..17: IMU sensor models, build number, base firmware version (2.73+): left 0.
}

Expected<BoardInfo> decode_board_info(std::span<const std::uint8_t> p) {
  if (p.size() < 4) return size_error("CMD_BOARD_INFO", p.size(), kBoardInfoPayload);
  BoardInfo b;
  b.board_version = p[0];
  b.firmware_version = get16(p.data() + 1);
  b.state_flags = p[3];
  if (p.size() >= 6) b.board_features = get16(p.data() + 4);
  if (p.size() >= 7) b.connection_flag = p[6];
  if (p.size() >= 11) b.firmware_extra_id = get32(p.data() + 7);
  if (p.size() >= 13) b.board_features_ext = get16(p.data() + 11);
  return b;
}

const char* firmware_text(std::uint16_t v, std::span<char, 16> out) noexcept {
  std::snprintf(out.data(), out.size(), "%u.%02ub%u", v / 1000u, (v / 10u) % 100u, v % 10u);
  return out.data();
}

const char* board_text(std::uint8_t v, std::span<char, 16> out) noexcept {
  std::snprintf(out.data(), out.size(), "%u.%u", v / 10u, v % 10u);
  return out.data();
}

Expected<Confirm> decode_confirm(std::span<const std::uint8_t> p) {
  if (p.empty() || p.size() > 3)
    return fail("CMD_CONFIRM: " + std::to_string(p.size()) + " payload bytes, expected 1..3");
  Confirm c;
  c.cmd = p[0];
  if (p.size() == 2) c.data = p[1];
  if (p.size() == 3) c.data = get16(p.data() + 1);
  return c;
}

const char* to_string(ErrorCode e) noexcept {
  switch (e) {
    case ErrorCode::kNone: return "no error";
    case ErrorCode::kCmdSize: return "wrong command size";
    case ErrorCode::kWrongParams: return "wrong parameters";
    case ErrorCode::kCrypto: return "crypto";
    case ErrorCode::kUnknownCommand: return "unknown command";
    case ErrorCode::kWrongState: return "wrong state";
    case ErrorCode::kNotSupported: return "not supported";
    case ErrorCode::kOperationFailed: return "operation failed";
    case ErrorCode::kTemporary: return "temporary";
  }
  return "unknown error code";
}

void encode(const ErrorReply& e, std::span<std::uint8_t, kErrorPayload> out) noexcept {
  out[0] = e.cmd;
  out[1] = e.code;
  std::copy(e.data.begin(), e.data.end(), out.begin() + 2);
}

Expected<ErrorReply> decode_error(std::span<const std::uint8_t> p) {
  // The code follows the id; its 4 data bytes are optional (the serial API reads them only
  // when the payload is longer than 2 bytes).
  if (p.size() < 2 || p.size() > kErrorPayload)
    return fail("CMD_ERROR: " + std::to_string(p.size()) + " payload bytes, expected 2..6");
  ErrorReply e;
  e.cmd = p[0];
  e.code = p[1];
  for (std::size_t i = 2; i < p.size(); ++i) e.data[i - 2] = p[i];
  return e;
}

Expected<Mapping> validate(const Mapping& m, const DeviceModel& model) {
  static constexpr const char* kNames[kAxes] = {"roll", "pitch", "yaw"};
  if (model.axes.size() != kAxes)
    return fail_at("",
                   "a SimpleBGC controller drives three joints; the device has " + std::to_string(model.axes.size()));
  std::array<int, kAxes> used{-1, -1, -1};
  for (std::size_t c = 0; c < kAxes; ++c) {
    const std::size_t j = m.joint[c];
    if (j >= model.axes.size()) return fail_at(kNames[c], "not a joint of the device");
    if (used[j] >= 0)
      return fail_at(kNames[c], "joint '" + model.axes[j].name + "' is already driven by the controller's " +
                                    kNames[used[j]] + " axis");
    used[j] = static_cast<int>(c);
    if (m.sign[c] != 1 && m.sign[c] != -1) return fail_at(std::string("signs.") + kNames[c], "must be 1 or -1");
    const AxisSpec& a = model.axes[j];
    const std::string axis = "axes[" + std::to_string(j) + "]";
    if (a.continuous)
      return fail_at(axis + ".continuous", "a SimpleBGC controller takes angles within ±720°, so its " +
                                               std::string(kNames[c]) +
                                               " joint cannot be continuous: give min_deg and max_deg");
    if (std::max(std::abs(a.min_rad), std::abs(a.max_rad)) * kDegPerRad > kMaxAngleDeg)
      return fail_at(axis + (std::abs(a.min_rad) > std::abs(a.max_rad) ? ".min_deg" : ".max_deg"),
                     "beyond the ±719.9° a SimpleBGC angle holds");
    if (a.max_vel_rad_s * kDegPerRad > kMaxSpeedDps)
      return fail_at(axis + ".max_vel_dps", "above the 4000 °/s a SimpleBGC speed holds");
  }
  return m;
}

bool to_control(const Mapping& m, std::span<const double> q, std::span<const double> qd, Control& out) noexcept {
  Control c;
  for (std::size_t i = 0; i < kAxes; ++i) {
    const std::size_t j = m.joint[i];
    if (j >= q.size() || j >= qd.size()) return false;
    const double s = m.sign[i];
    if (!speed_angle(s * q[j] * kDegPerRad, s * qd[j] * kDegPerRad, c.axis[i])) return false;
  }
  out = c;
  return true;
}

void to_joints(const Mapping& m, const Angles& a, std::span<double> q, std::span<double> qd) noexcept {
  for (std::size_t i = 0; i < kAxes; ++i) {
    const std::size_t j = m.joint[i];
    if (j >= q.size() || j >= qd.size()) continue;
    // sign is ±1, its own inverse.
    q[j] = m.sign[i] * a.axis[i].imu_angle * kDegPerAngleUnit * kRadPerDeg;
    qd[j] = m.sign[i] * a.axis[i].target_speed * kDpsPerSpeedUnit * kRadPerDeg;
  }
}

void control_to_joints(const Mapping& m, const Control& c, std::span<double> q, std::span<double> qd) noexcept {
  for (std::size_t i = 0; i < kAxes; ++i) {
    const std::size_t j = m.joint[i];
    if (j >= q.size() || j >= qd.size()) continue;
    q[j] = m.sign[i] * c.axis[i].angle * kDegPerAngleUnit * kRadPerDeg;
    qd[j] = m.sign[i] * speed_dps(c.axis[i]) * kRadPerDeg;
  }
}

void joints_to_angles(const Mapping& m, std::span<const double> q, std::span<const double> qd, Angles& out) noexcept {
  for (std::size_t i = 0; i < kAxes; ++i) {
    const std::size_t j = m.joint[i];
    AxisAngles& a = out.axis[i];
    if (j >= q.size() || j >= qd.size()) continue;
    const double s = m.sign[i];
    std::int16_t v = 0;
    a.imu_angle = to_int16(s * q[j] * kDegPerRad / kDegPerAngleUnit, v) ? v : a.imu_angle;
    a.target_speed = to_int16(s * qd[j] * kDegPerRad / kDpsPerSpeedUnit, v) ? v : a.target_speed;
  }
}

WireCycle cycle(std::uint32_t baud) noexcept {
  WireCycle w;
  w.request_bytes = frame_bytes(kControlPayload) + frame_bytes(0);          // CMD_CONTROL, CMD_GET_ANGLES
  w.reply_bytes = frame_bytes(1) + frame_bytes(kAnglesPayload);             // CMD_CONFIRM, the angles
  const double byte_s = baud > 0 ? 10.0 / static_cast<double>(baud) : 0.0;  // 8N1: start + 8 + stop
  w.time_s = static_cast<double>(w.request_bytes + w.reply_bytes) * byte_s + 2.0 * kTurnaroundS;
  return w;
}

double wire_limit_hz(const TransportSpec& t) noexcept {
  if (t.kind != TransportKind::kSimpleBgc || t.baud == 0) return 0.0;
  return 1.0 / cycle(t.baud).time_s;
}

Expected<double> check_rate(const TransportSpec& t, double rate_hz) {
  const double limit = wire_limit_hz(t);
  if (limit <= 0.0 || rate_hz <= limit) return rate_hz;
  const WireCycle w = cycle(t.baud);
  char text[320];
  // Rounded down, so the figure given is always a rate the line carries.
  std::snprintf(text, sizeof text,
                "%g Hz is above the wire limit of %.1f Hz (SimpleBGC at %u 8N1, each cycle CMD_CONTROL + "
                "CMD_GET_ANGLES: %zu bytes out, %zu back with the confirmation, %.2f ms with %.1f ms turnaround per "
                "request)",
                rate_hz, std::floor(limit * 10.0) / 10.0, t.baud, w.request_bytes, w.reply_bytes, w.time_s * 1e3,
                kTurnaroundS * 1e3);
  return fail_at("rate_hz", text);
}

}  // namespace qservo::simplebgc
