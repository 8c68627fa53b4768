#include "qservo/protocol/mavlink.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace qservo::mavlink {
namespace {

// CRC_EXTRA and lengths as MAVLink's generator derives them from common.xml / minimal.xml;
// tests/core/mavlink_test.cpp recomputes each from the field lists.
constexpr MessageInfo kMessages[] = {
    {MsgId::kHeartbeat, "HEARTBEAT", 50, 9, 9},
    {MsgId::kCommandLong, "COMMAND_LONG", 152, 33, 33},
    {MsgId::kCommandAck, "COMMAND_ACK", 143, 3, 10},
    {MsgId::kGimbalDeviceInformation, "GIMBAL_DEVICE_INFORMATION", 74, 144, 149},
    {MsgId::kGimbalDeviceSetAttitude, "GIMBAL_DEVICE_SET_ATTITUDE", 99, 32, 32},
    {MsgId::kGimbalDeviceAttitudeStatus, "GIMBAL_DEVICE_ATTITUDE_STATUS", 137, 40, 49},
};

// Little-endian field access at a byte offset of the payload.
class Writer {
 public:
  explicit Writer(std::span<std::uint8_t, kMaxPayload> out) : out_(out) { std::fill(out_.begin(), out_.end(), 0); }
  void u8(std::size_t at, std::uint8_t v) noexcept { out_[at] = v; }
  void u16(std::size_t at, std::uint16_t v) noexcept {
    out_[at] = static_cast<std::uint8_t>(v);
    out_[at + 1] = static_cast<std::uint8_t>(v >> 8);
  }
  void u32(std::size_t at, std::uint32_t v) noexcept {
    for (unsigned i = 0; i < 4; ++i) out_[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
  }
  void u64(std::size_t at, std::uint64_t v) noexcept {
    for (unsigned i = 0; i < 8; ++i) out_[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
  }
  void f32(std::size_t at, float v) noexcept {
    std::uint32_t bits = 0;
    std::memcpy(&bits, &v, 4);
    u32(at, bits);
  }
  void chars(std::size_t at, const std::array<char, 32>& v) noexcept {
    for (std::size_t i = 0; i < v.size(); ++i) out_[at + i] = static_cast<std::uint8_t>(v[i]);
  }

 private:
  std::span<std::uint8_t, kMaxPayload> out_;
};

class Reader {
 public:
  explicit Reader(const Frame& f) : p_(f.payload) {}
  [[nodiscard]] std::uint8_t u8(std::size_t at) const noexcept { return p_[at]; }
  [[nodiscard]] std::uint16_t u16(std::size_t at) const noexcept {
    return static_cast<std::uint16_t>(p_[at] | (p_[at + 1] << 8));
  }
  [[nodiscard]] std::uint32_t u32(std::size_t at) const noexcept {
    std::uint32_t v = 0;
    for (std::size_t i = 4; i-- > 0;) v = (v << 8) | p_[at + i];
    return v;
  }
  [[nodiscard]] std::uint64_t u64(std::size_t at) const noexcept {
    std::uint64_t v = 0;
    for (std::size_t i = 8; i-- > 0;) v = (v << 8) | p_[at + i];
    return v;
  }
  [[nodiscard]] float f32(std::size_t at) const noexcept {
    const std::uint32_t bits = u32(at);
    float v = 0.f;
    std::memcpy(&v, &bits, 4);
    return v;
  }
  void chars(std::size_t at, std::array<char, 32>& v) const noexcept {
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<char>(p_[at + i]);
  }

 private:
  const std::array<std::uint8_t, kMaxPayload>& p_;
};

std::uint32_t frame_length(std::uint8_t len, std::uint8_t incompat) noexcept {
  return static_cast<std::uint32_t>(kHeaderBytes + len + kChecksumBytes +
                                    ((incompat & kIflagSigned) ? kSignatureBytes : 0));
}

}  // namespace

std::span<const MessageInfo> messages() noexcept { return kMessages; }

const MessageInfo* find(std::uint32_t msgid) noexcept {
  for (const MessageInfo& m : kMessages)
    if (id(m.id) == msgid) return &m;
  return nullptr;
}

const char* to_string(MavResult r) noexcept {
  switch (r) {
    case MavResult::kAccepted: return "accepted";
    case MavResult::kTemporarilyRejected: return "temporarily rejected";
    case MavResult::kDenied: return "denied";
    case MavResult::kUnsupported: return "unsupported";
    case MavResult::kFailed: return "failed";
    case MavResult::kInProgress: return "in progress";
    case MavResult::kCancelled: return "cancelled";
  }
  return "unknown result";
}

const char* describe_caps(std::uint32_t caps, std::span<char> out) noexcept {
  static constexpr struct {
    std::uint32_t bit;
    const char* name;
  } kNames[] = {
      {cap_flags::kHasRetract, "retract"},
      {cap_flags::kHasNeutral, "neutral"},
      {cap_flags::kHasRollAxis, "roll axis"},
      {cap_flags::kHasRollFollow, "roll follow"},
      {cap_flags::kHasRollLock, "roll lock"},
      {cap_flags::kHasPitchAxis, "pitch axis"},
      {cap_flags::kHasPitchFollow, "pitch follow"},
      {cap_flags::kHasPitchLock, "pitch lock"},
      {cap_flags::kHasYawAxis, "yaw axis"},
      {cap_flags::kHasYawFollow, "yaw follow"},
      {cap_flags::kHasYawLock, "yaw lock"},
      {cap_flags::kSupportsInfiniteYaw, "infinite yaw"},
      {cap_flags::kSupportsYawInEarthFrame, "yaw in earth frame"},
      {cap_flags::kHasRcInputs, "rc inputs"},
  };
  if (out.empty()) return nullptr;
  std::size_t at = 0;
  out[0] = '\0';
  for (const auto& n : kNames) {
    if (!(caps & n.bit)) continue;
    const int w = std::snprintf(out.data() + at, out.size() - at, "%s%s", at ? ", " : "", n.name);
    if (w < 0 || static_cast<std::size_t>(w) >= out.size() - at) break;
    at += static_cast<std::size_t>(w);
  }
  if (at == 0) std::snprintf(out.data(), out.size(), "none");
  return out.data();
}

const char* first_fault(std::uint32_t f) noexcept {
  if (f & error_flags::kEncoderError) return "encoder error";
  if (f & error_flags::kPowerError) return "power error";
  if (f & error_flags::kMotorError) return "motor error";
  if (f & error_flags::kSoftwareError) return "software error";
  if (f & error_flags::kCommsError) return "comms error";
  return nullptr;
}

std::uint16_t crc16(std::uint8_t byte, std::uint16_t crc) noexcept {
  // CRC-16/MCRF4XX, one byte at a time without a table (the frames are short).
  std::uint8_t t = static_cast<std::uint8_t>(byte ^ (crc & 0xFF));
  t = static_cast<std::uint8_t>(t ^ (t << 4));
  return static_cast<std::uint16_t>((crc >> 8) ^ (t << 8) ^ (t << 3) ^ (t >> 4));
}

std::uint16_t crc16(std::span<const std::uint8_t> bytes, std::uint16_t crc) noexcept {
  for (const std::uint8_t b : bytes) crc = crc16(b, crc);
  return crc;
}

std::size_t encode(Sender& sender, std::uint32_t msgid, std::span<const std::uint8_t> payload,
                   std::span<std::uint8_t> out) noexcept {
  const MessageInfo* info = find(msgid);
  if (!info || payload.size() > kMaxPayload) return 0;
  std::size_t len = payload.size();
  while (len > 1 && payload[len - 1] == 0) --len;  // MAVLink 2 payload truncation
  const std::size_t total = kHeaderBytes + len + kChecksumBytes;
  if (out.size() < total) return 0;
  out[0] = kStx2;
  out[1] = static_cast<std::uint8_t>(len);
  out[2] = 0;  // incompat: unsigned
  out[3] = 0;  // compat
  out[4] = sender.seq++;
  out[5] = sender.sysid;
  out[6] = sender.compid;
  out[7] = static_cast<std::uint8_t>(msgid);
  out[8] = static_cast<std::uint8_t>(msgid >> 8);
  out[9] = static_cast<std::uint8_t>(msgid >> 16);
  std::copy_n(payload.begin(), len, out.begin() + kHeaderBytes);
  std::uint16_t crc = crc16(out.subspan(1, kHeaderBytes - 1 + len));
  crc = crc16(info->crc_extra, crc);
  out[kHeaderBytes + len] = static_cast<std::uint8_t>(crc);
  out[kHeaderBytes + len + 1] = static_cast<std::uint8_t>(crc >> 8);
  return total;
}

const char* to_string(ParseEvent e) noexcept {
  switch (e) {
    case ParseEvent::kNone: return "none";
    case ParseEvent::kFrame: return "frame";
    case ParseEvent::kBadChecksum: return "bad checksum";
    case ParseEvent::kUnknownMessage: return "unknown message";
    case ParseEvent::kSigned: return "signed frame (not verifiable)";
    case ParseEvent::kBadFlags: return "unknown incompat flags";
    case ParseEvent::kMavlink1: return "MAVLink 1 frame";
  }
  return "?";
}

void Parser::drop_frame(std::size_t length) noexcept {
  std::copy(buffer_.begin() + static_cast<std::ptrdiff_t>(length), buffer_.begin() + static_cast<std::ptrdiff_t>(size_),
            buffer_.begin());
  size_ -= length;
}

void Parser::resync() noexcept {
  // The failed start byte was not a frame: look for the next one among what is buffered.
  std::size_t next = 1;
  while (next < size_ && buffer_[next] != kStx2 && buffer_[next] != kStx1) ++next;
  counts_.skipped_bytes += static_cast<std::uint32_t>(next);
  drop_frame(next);
}

ParseEvent Parser::scan() noexcept {
  for (;;) {
    if (size_ == 0) return ParseEvent::kNone;
    if (buffer_[0] != kStx2 && buffer_[0] != kStx1) {
      resync();
      continue;
    }
    if (buffer_[0] == kStx1) {
      // MAVLink 1: 0xFE len seq sys comp msgid payload crc. Dropped whole when its checksum
      // verifies (the id is one of ours); otherwise its start may have been garbage, so the
      // search goes on inside it.
      // One whose id is not ours cannot be verified: searched on at once, so a false start
      // does not hold up to 263 bytes.
      if (size_ < 6) return ParseEvent::kNone;
      const MessageInfo* info = find(buffer_[5]);
      if (!info) {
        resync();
        continue;
      }
      const std::size_t total = 6u + buffer_[1] + kChecksumBytes;
      if (size_ < total) return ParseEvent::kNone;
      std::uint16_t crc = crc16(std::span<const std::uint8_t>(buffer_.data() + 1, 5u + buffer_[1]));
      crc = crc16(info->crc_extra, crc);
      const bool good = (crc & 0xFF) == buffer_[total - 2] && (crc >> 8) == buffer_[total - 1];
      ++counts_.mavlink1;
      if (good)
        drop_frame(total);
      else
        resync();
      return ParseEvent::kMavlink1;
    }
    if (size_ < kHeaderBytes) return ParseEvent::kNone;
    const std::uint8_t len = buffer_[1];
    const std::uint8_t incompat = buffer_[2];
    if (incompat & ~kIflagSigned) {
      ++counts_.bad_flags;
      resync();
      return ParseEvent::kBadFlags;
    }
    const std::uint32_t msgid = static_cast<std::uint32_t>(buffer_[7]) | (static_cast<std::uint32_t>(buffer_[8]) << 8) |
                                (static_cast<std::uint32_t>(buffer_[9]) << 16);
    const MessageInfo* info = find(msgid);
    if (!info) {
      // Without a CRC_EXTRA the frame cannot be told from garbage: searched on inside it at
      // once, before its claimed length arrives.
      ++counts_.unknown;
      resync();
      return ParseEvent::kUnknownMessage;
    }
    const std::size_t total = frame_length(len, incompat);
    if (size_ < total) return ParseEvent::kNone;
    std::uint16_t crc = crc16(std::span<const std::uint8_t>(buffer_.data() + 1, kHeaderBytes - 1 + len));
    crc = crc16(info->crc_extra, crc);
    const std::size_t at = kHeaderBytes + len;
    if ((crc & 0xFF) != buffer_[at] || (crc >> 8) != buffer_[at + 1]) {
      ++counts_.bad_checksum;
      resync();
      return ParseEvent::kBadChecksum;
    }
    if (incompat & kIflagSigned) {
      // A genuine signed frame (its checksum holds): qservo holds no signing key, so it cannot
      // tell it from a replayed or forged one and drops it whole.
      ++counts_.signed_frames;
      drop_frame(total);
      return ParseEvent::kSigned;
    }
    frame_.incompat_flags = incompat;
    frame_.compat_flags = buffer_[3];
    frame_.seq = buffer_[4];
    frame_.sysid = buffer_[5];
    frame_.compid = buffer_[6];
    frame_.msgid = msgid;
    frame_.len = len;
    std::fill(frame_.payload.begin(), frame_.payload.end(), 0);  // zero-extension of a truncated payload
    std::copy_n(buffer_.begin() + kHeaderBytes, len, frame_.payload.begin());
    ++counts_.frames;
    drop_frame(total);
    return ParseEvent::kFrame;
  }
}

ParseEvent Parser::push(std::uint8_t byte) noexcept {
  if (size_ == 0 && byte != kStx2 && byte != kStx1) {
    ++counts_.skipped_bytes;
    return ParseEvent::kNone;
  }
  // scan() resolves every candidate once its full length (at most kMaxFrame) is buffered, so
  // the buffer is never full here; the guard keeps that true even if it were not.
  if (size_ == buffer_.size()) resync();
  buffer_[size_++] = byte;
  return scan();
}

ParseEvent Parser::next() noexcept { return scan(); }

// ---- Messages. Offsets: wire order (tests/core/mavlink_test.cpp derives them from the XML). ----

std::size_t pack(const Heartbeat& m, std::span<std::uint8_t, kMaxPayload> out) noexcept {
  Writer w(out);
  w.u32(0, m.custom_mode);
  w.u8(4, m.type);
  w.u8(5, m.autopilot);
  w.u8(6, m.base_mode);
  w.u8(7, m.system_status);
  w.u8(8, m.mavlink_version);
  return 9;
}
Heartbeat unpack_heartbeat(const Frame& f) noexcept {
  const Reader r(f);
  Heartbeat m;
  m.custom_mode = r.u32(0);
  m.type = r.u8(4);
  m.autopilot = r.u8(5);
  m.base_mode = r.u8(6);
  m.system_status = r.u8(7);
  m.mavlink_version = r.u8(8);
  return m;
}

std::size_t pack(const CommandLong& m, std::span<std::uint8_t, kMaxPayload> out) noexcept {
  Writer w(out);
  for (std::size_t i = 0; i < 7; ++i) w.f32(4 * i, m.param[i]);
  w.u16(28, m.command);
  w.u8(30, m.target_system);
  w.u8(31, m.target_component);
  w.u8(32, m.confirmation);
  return 33;
}
CommandLong unpack_command_long(const Frame& f) noexcept {
  const Reader r(f);
  CommandLong m;
  for (std::size_t i = 0; i < 7; ++i) m.param[i] = r.f32(4 * i);
  m.command = r.u16(28);
  m.target_system = r.u8(30);
  m.target_component = r.u8(31);
  m.confirmation = r.u8(32);
  return m;
}

std::size_t pack(const CommandAck& m, std::span<std::uint8_t, kMaxPayload> out) noexcept {
  Writer w(out);
  w.u16(0, m.command);
  w.u8(2, m.result);
  w.u8(3, m.progress);  // extensions, in the XML's order
  w.u32(4, static_cast<std::uint32_t>(m.result_param2));
  w.u8(8, m.target_system);
  w.u8(9, m.target_component);
  return 10;
}
CommandAck unpack_command_ack(const Frame& f) noexcept {
  const Reader r(f);
  CommandAck m;
  m.command = r.u16(0);
  m.result = r.u8(2);
  m.progress = r.u8(3);
  m.result_param2 = static_cast<std::int32_t>(r.u32(4));
  m.target_system = r.u8(8);
  m.target_component = r.u8(9);
  return m;
}

std::size_t pack(const GimbalDeviceInformation& m, std::span<std::uint8_t, kMaxPayload> out) noexcept {
  Writer w(out);
  w.u64(0, m.uid);
  w.u32(8, m.time_boot_ms);
  w.u32(12, m.firmware_version);
  w.u32(16, m.hardware_version);
  w.f32(20, m.roll_min);
  w.f32(24, m.roll_max);
  w.f32(28, m.pitch_min);
  w.f32(32, m.pitch_max);
  w.f32(36, m.yaw_min);
  w.f32(40, m.yaw_max);
  w.u16(44, m.cap_flags);
  w.u16(46, m.custom_cap_flags);
  w.chars(48, m.vendor_name);
  w.chars(80, m.model_name);
  w.chars(112, m.custom_name);
  w.u8(144, m.gimbal_device_id);
  w.u32(145, m.cap_flags2);
  return 149;
}
GimbalDeviceInformation unpack_information(const Frame& f) noexcept {
  const Reader r(f);
  GimbalDeviceInformation m;
  m.uid = r.u64(0);
  m.time_boot_ms = r.u32(8);
  m.firmware_version = r.u32(12);
  m.hardware_version = r.u32(16);
  m.roll_min = r.f32(20);
  m.roll_max = r.f32(24);
  m.pitch_min = r.f32(28);
  m.pitch_max = r.f32(32);
  m.yaw_min = r.f32(36);
  m.yaw_max = r.f32(40);
  m.cap_flags = r.u16(44);
  m.custom_cap_flags = r.u16(46);
  r.chars(48, m.vendor_name);
  r.chars(80, m.model_name);
  r.chars(112, m.custom_name);
  m.gimbal_device_id = r.u8(144);
  m.cap_flags2 = r.u32(145);
  return m;
}

std::size_t pack(const GimbalDeviceSetAttitude& m, std::span<std::uint8_t, kMaxPayload> out) noexcept {
  Writer w(out);
  for (std::size_t i = 0; i < 4; ++i) w.f32(4 * i, m.q[i]);
  w.f32(16, m.angular_velocity_x);
  w.f32(20, m.angular_velocity_y);
  w.f32(24, m.angular_velocity_z);
  w.u16(28, m.flags);
  w.u8(30, m.target_system);
  w.u8(31, m.target_component);
  return 32;
}
GimbalDeviceSetAttitude unpack_set_attitude(const Frame& f) noexcept {
  const Reader r(f);
  GimbalDeviceSetAttitude m;
  for (std::size_t i = 0; i < 4; ++i) m.q[i] = r.f32(4 * i);
  m.angular_velocity_x = r.f32(16);
  m.angular_velocity_y = r.f32(20);
  m.angular_velocity_z = r.f32(24);
  m.flags = r.u16(28);
  m.target_system = r.u8(30);
  m.target_component = r.u8(31);
  return m;
}

std::size_t pack(const GimbalDeviceAttitudeStatus& m, std::span<std::uint8_t, kMaxPayload> out) noexcept {
  Writer w(out);
  w.u32(0, m.time_boot_ms);
  for (std::size_t i = 0; i < 4; ++i) w.f32(4 + 4 * i, m.q[i]);
  w.f32(20, m.angular_velocity_x);
  w.f32(24, m.angular_velocity_y);
  w.f32(28, m.angular_velocity_z);
  w.u32(32, m.failure_flags);
  w.u16(36, m.flags);
  w.u8(38, m.target_system);
  w.u8(39, m.target_component);
  w.f32(40, m.delta_yaw);
  w.f32(44, m.delta_yaw_velocity);
  w.u8(48, m.gimbal_device_id);
  return 49;
}
GimbalDeviceAttitudeStatus unpack_attitude_status(const Frame& f) noexcept {
  const Reader r(f);
  GimbalDeviceAttitudeStatus m;
  m.time_boot_ms = r.u32(0);
  for (std::size_t i = 0; i < 4; ++i) m.q[i] = r.f32(4 + 4 * i);
  m.angular_velocity_x = r.f32(20);
  m.angular_velocity_y = r.f32(24);
  m.angular_velocity_z = r.f32(28);
  m.failure_flags = r.u32(32);
  m.flags = r.u16(36);
  m.target_system = r.u8(38);
  m.target_component = r.u8(39);
  m.delta_yaw = r.f32(40);
  m.delta_yaw_velocity = r.f32(44);
  m.gimbal_device_id = r.u8(48);
  return m;
}

std::string_view text(const std::array<char, 32>& field) noexcept {
  const auto end = std::find(field.begin(), field.end(), '\0');
  return {field.data(), static_cast<std::size_t>(end - field.begin())};
}

void set_text(std::array<char, 32>& field, std::string_view t) noexcept {
  field.fill('\0');
  std::copy_n(t.begin(), std::min(t.size(), field.size()), field.begin());
}

Quat flu_to_frd(const Quat& q) noexcept { return Quat(q.w(), q.x(), -q.y(), -q.z()); }
Vec3 flu_to_frd(const Vec3& v) noexcept { return Vec3(v.x(), -v.y(), -v.z()); }

Vec3 frd_euler_rpy(const Quat& q) noexcept {
  // Z-Y'-X'' (yaw, pitch, roll) as MAVLink and PX4 define Euler angles; the pitch is clamped to
  // ±90° where rounding pushes |sin| past 1.
  const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
  const double roll = std::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
  const double s = std::clamp(2.0 * (w * y - z * x), -1.0, 1.0);
  const double pitch = std::asin(s);
  const double yaw = std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
  return Vec3(roll, pitch, yaw);
}

const char* to_string(GimbalAxis a) noexcept {
  switch (a) {
    case GimbalAxis::kRoll: return "roll";
    case GimbalAxis::kPitch: return "pitch";
    case GimbalAxis::kYaw: return "yaw";
  }
  return "?";
}

Expected<JointAxis> joint_axis(const AxisSpec& spec) {
  Eigen::Index k = 0;
  spec.axis.cwiseAbs().maxCoeff(&k);
  // A coordinate axis to within rounding of a normalised file value.
  if (std::abs(std::abs(spec.axis[k]) - 1.0) > 1e-9)
    return fail_at("axis", "a MAVLink gimbal's joints turn about coordinate axes ([1,0,0], [0,1,0] or [0,0,1])");
  static constexpr double kFrd[3] = {1.0, -1.0, -1.0};  // FLU -> FRD per axis
  JointAxis j;
  j.axis = static_cast<GimbalAxis>(k);
  j.sign = kFrd[k] * (spec.axis[k] > 0.0 ? 1.0 : -1.0);
  return j;
}

Travel mavlink_travel(const AxisSpec& spec, const JointAxis& axis) noexcept {
  const double a = axis.sign * (spec.min_rad - spec.zero_offset_rad);
  const double b = axis.sign * (spec.max_rad - spec.zero_offset_rad);
  return {std::min(a, b), std::max(a, b)};
}

const char* to_string(YawFrame f) noexcept {
  switch (f) {
    case YawFrame::kVehicle: return "vehicle";
    case YawFrame::kEarth: return "earth";
  }
  return "?";
}

Expected<GimbalSettings> validate(GimbalSettings s) {
  // The ids are uint8 already; 0 is the broadcast address (MAV_COMP_ID_ALL, system 0), valid as
  // neither a sender nor the one gimbal addressed.
  if (s.target_system == 0) return fail_at("target_system", "must be 1..255 (0 is MAVLink's broadcast)");
  if (s.target_component == 0) return fail_at("target_component", "must be 1..255 (0 is MAVLink's broadcast)");
  if (s.system == 0) return fail_at("system", "must be 1..255 (0 is MAVLink's broadcast)");
  if (s.component == 0) return fail_at("component", "must be 1..255 (0 is MAVLink's broadcast)");
  if (s.system == s.target_system && s.component == s.target_component)
    return fail_at("component", "qservod and the gimbal cannot be the same component (" + std::to_string(s.system) +
                                    "/" + std::to_string(s.component) + ")");
  return s;
}

std::uint16_t set_attitude_flags(YawFrame f) noexcept {
  return static_cast<std::uint16_t>(
      device_flags::kRollLock | device_flags::kPitchLock |
      (f == YawFrame::kEarth ? device_flags::kYawInEarthFrame : device_flags::kYawInVehicleFrame));
}

double cycle_bytes(double rate_hz) noexcept {
  // A serial line is full duplex: each direction carries its own frames, and the busier one
  // limits. The gimbal's ATTITUDE_STATUS (49-byte payload, 61 bytes framed) outweighs qservo's
  // SET_ATTITUDE (32, 44 framed); each side adds a 21-byte HEARTBEAT per second.
  constexpr double kStatusFrame = kHeaderBytes + 49 + kChecksumBytes;
  constexpr double kHeartbeatFrame = kHeaderBytes + 9 + kChecksumBytes;
  return kStatusFrame + (rate_hz > 0.0 ? kHeartbeatFrame / rate_hz : 0.0);
}

double wire_limit_hz(std::uint32_t baud) noexcept {
  constexpr double kStatusFrame = kHeaderBytes + 49 + kChecksumBytes;
  constexpr double kHeartbeatFrame = kHeaderBytes + 9 + kChecksumBytes;
  const double bytes_per_s = baud / 10.0;  // 8N1: start, 8 data, stop
  return std::max(0.0, (bytes_per_s - kHeartbeatFrame) / kStatusFrame);
}

}  // namespace qservo::mavlink
