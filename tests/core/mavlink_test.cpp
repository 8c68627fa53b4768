// MAVLink 2 codec (core/protocol/include/qservo/protocol/mavlink.hpp) against MAVLink's own definitions: CRC_EXTRA and
// the field offsets recomputed from the XML's field lists by the generator's rule, a published
// frame, payload truncation both ways, the parser's resynchronisation, and the FLU <-> FRD signs
// through the gimbal3 chain.
#include "qservo/protocol/mavlink.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "qservo/base/units.hpp"
#include "qservo/device/device_model.hpp"
#include "qservo/joints/kinematics.hpp"

namespace qservo {
namespace {

using namespace mavlink;

// ---- The field lists of mavlink/mavlink message_definitions/v1.0 (minimal.xml: HEARTBEAT;
// common.xml: the rest), in the XML's order; "ext" marks the <extensions/> line. ----
struct XmlField {
  std::string type;  // as written in the XML
  std::string name;
};
struct XmlMessage {
  std::uint32_t id;
  std::string name;
  std::vector<XmlField> fields;
};

const std::vector<XmlMessage>& xml_messages() {
  static const std::vector<XmlMessage> kXml = {
      {0,
       "HEARTBEAT",
       {{"uint8_t", "type"},
        {"uint8_t", "autopilot"},
        {"uint8_t", "base_mode"},
        {"uint32_t", "custom_mode"},
        {"uint8_t", "system_status"},
        {"uint8_t_mavlink_version", "mavlink_version"}}},
      {76,
       "COMMAND_LONG",
       {{"uint8_t", "target_system"},
        {"uint8_t", "target_component"},
        {"uint16_t", "command"},
        {"uint8_t", "confirmation"},
        {"float", "param1"},
        {"float", "param2"},
        {"float", "param3"},
        {"float", "param4"},
        {"float", "param5"},
        {"float", "param6"},
        {"float", "param7"}}},
      {77,
       "COMMAND_ACK",
       {{"uint16_t", "command"},
        {"uint8_t", "result"},
        {"ext", ""},
        {"uint8_t", "progress"},
        {"int32_t", "result_param2"},
        {"uint8_t", "target_system"},
        {"uint8_t", "target_component"}}},
      {283,
       "GIMBAL_DEVICE_INFORMATION",
       {{"uint32_t", "time_boot_ms"},
        {"char[32]", "vendor_name"},
        {"char[32]", "model_name"},
        {"char[32]", "custom_name"},
        {"uint32_t", "firmware_version"},
        {"uint32_t", "hardware_version"},
        {"uint64_t", "uid"},
        {"uint16_t", "cap_flags"},
        {"uint16_t", "custom_cap_flags"},
        {"float", "roll_min"},
        {"float", "roll_max"},
        {"float", "pitch_min"},
        {"float", "pitch_max"},
        {"float", "yaw_min"},
        {"float", "yaw_max"},
        {"ext", ""},
        {"uint8_t", "gimbal_device_id"},
        {"uint32_t", "cap_flags2"}}},
      {284,
       "GIMBAL_DEVICE_SET_ATTITUDE",
       {{"uint8_t", "target_system"},
        {"uint8_t", "target_component"},
        {"uint16_t", "flags"},
        {"float[4]", "q"},
        {"float", "angular_velocity_x"},
        {"float", "angular_velocity_y"},
        {"float", "angular_velocity_z"}}},
      {285,
       "GIMBAL_DEVICE_ATTITUDE_STATUS",
       {{"uint8_t", "target_system"},
        {"uint8_t", "target_component"},
        {"uint32_t", "time_boot_ms"},
        {"uint16_t", "flags"},
        {"float[4]", "q"},
        {"float", "angular_velocity_x"},
        {"float", "angular_velocity_y"},
        {"float", "angular_velocity_z"},
        {"uint32_t", "failure_flags"},
        {"ext", ""},
        {"float", "delta_yaw"},
        {"float", "delta_yaw_velocity"},
        {"uint8_t", "gimbal_device_id"}}},
  };
  return kXml;
}

// The generator's view of a field: base type, its size, the array length (0: scalar).
struct WireField {
  std::string base;
  std::string name;
  std::size_t size = 0;
  std::size_t count = 0;
  bool extension = false;
  std::size_t offset = 0;
};

std::size_t type_size(const std::string& t) {
  if (t == "uint8_t" || t == "int8_t" || t == "char") return 1;
  if (t == "uint16_t" || t == "int16_t") return 2;
  if (t == "uint32_t" || t == "int32_t" || t == "float") return 4;
  if (t == "uint64_t" || t == "int64_t" || t == "double") return 8;
  ADD_FAILURE() << "type " << t;
  return 0;
}

// Wire order: the base fields stably sorted by element size, largest first; extensions after,
// unsorted (mavgen: mavparse.py orders fields this way and crc_extra covers the base fields).
std::vector<WireField> wire_order(const XmlMessage& m) {
  std::vector<WireField> base, ext;
  bool in_ext = false;
  for (const XmlField& f : m.fields) {
    if (f.type == "ext") {
      in_ext = true;
      continue;
    }
    WireField w;
    w.name = f.name;
    std::string t = f.type;
    if (t == "uint8_t_mavlink_version") t = "uint8_t";
    const auto br = t.find('[');
    if (br != std::string::npos) {
      w.count = std::stoul(t.substr(br + 1));
      t = t.substr(0, br);
    }
    w.base = t;
    w.size = type_size(t);
    w.extension = in_ext;
    (in_ext ? ext : base).push_back(w);
  }
  std::stable_sort(base.begin(), base.end(), [](const WireField& a, const WireField& b) { return a.size > b.size; });
  std::size_t at = 0;
  for (WireField& w : base) {
    w.offset = at;
    at += w.size * std::max<std::size_t>(1, w.count);
  }
  for (WireField& w : ext) {
    w.offset = at;
    at += w.size * std::max<std::size_t>(1, w.count);
  }
  base.insert(base.end(), ext.begin(), ext.end());
  return base;
}

std::uint8_t generator_crc_extra(const XmlMessage& m) {
  std::uint16_t crc = 0xFFFF;
  auto text = [&](const std::string& s) {
    for (const char c : s) crc = crc16(static_cast<std::uint8_t>(c), crc);
  };
  text(m.name + " ");
  for (const WireField& f : wire_order(m)) {
    if (f.extension) continue;
    text(f.base + " ");
    text(f.name + " ");
    if (f.count) crc = crc16(static_cast<std::uint8_t>(f.count), crc);
  }
  return static_cast<std::uint8_t>((crc & 0xFF) ^ (crc >> 8));
}

std::size_t total_length(const std::vector<WireField>& w, bool with_ext) {
  std::size_t n = 0;
  for (const WireField& f : w)
    if (with_ext || !f.extension) n += f.size * std::max<std::size_t>(1, f.count);
  return n;
}

const WireField& field(const std::vector<WireField>& w, const std::string& name) {
  for (const WireField& f : w)
    if (f.name == name) return f;
  throw std::runtime_error("no field " + name);
}

TEST(MavlinkCrc, CheckValueOfCrc16Mcrf4xx) {
  // The catalogue's check value of CRC-16/MCRF4XX: "123456789" -> 0x6F91.
  const std::string s = "123456789";
  EXPECT_EQ(crc16(std::span(reinterpret_cast<const std::uint8_t*>(s.data()), s.size())), 0x6F91);
}

TEST(MavlinkCrc, CrcExtraAndLengthsFollowFromTheXmlFieldLists) {
  ASSERT_EQ(messages().size(), xml_messages().size());
  for (const XmlMessage& x : xml_messages()) {
    SCOPED_TRACE(x.name);
    const MessageInfo* info = find(x.id);
    ASSERT_NE(info, nullptr);
    EXPECT_EQ(std::string(info->name), x.name);
    EXPECT_EQ(info->crc_extra, generator_crc_extra(x));
    const auto w = wire_order(x);
    EXPECT_EQ(info->base_length, total_length(w, false));
    EXPECT_EQ(info->length, total_length(w, true));
  }
  // And the values every MAVLink library carries for them (node-mavlink's MAGIC_NUMBER, the
  // C library's MAVLINK_MSG_ID_*_CRC).
  EXPECT_EQ(find(0)->crc_extra, 50);
  EXPECT_EQ(find(76)->crc_extra, 152);
  EXPECT_EQ(find(77)->crc_extra, 143);
  EXPECT_EQ(find(283)->crc_extra, 74);
  EXPECT_EQ(find(284)->crc_extra, 99);
  EXPECT_EQ(find(285)->crc_extra, 137);
  EXPECT_EQ(find(1), nullptr);
}

// Each field, set alone to a pattern, lands exactly at the generator's offset.
template <typename M>
void expect_offsets(const std::string& name, const std::vector<std::pair<std::string, std::function<void(M&)>>>& set) {
  SCOPED_TRACE(name);
  const XmlMessage* x = nullptr;
  for (const XmlMessage& m : xml_messages())
    if (m.name == name) x = &m;
  ASSERT_NE(x, nullptr);
  const auto w = wire_order(*x);
  std::size_t covered = 0;
  for (const auto& [fname, setter] : set) {
    SCOPED_TRACE(fname);
    M m{};
    if constexpr (std::is_same_v<M, Heartbeat>) m.mavlink_version = 0;
    if constexpr (std::is_same_v<M, Heartbeat>) m.autopilot = 0;
    setter(m);
    std::array<std::uint8_t, kMaxPayload> p{};
    const std::size_t n = pack(m, p);
    EXPECT_EQ(n, total_length(w, true));
    const WireField& f = field(w, fname);
    const std::size_t bytes = f.size * std::max<std::size_t>(1, f.count);
    covered += bytes;
    for (std::size_t i = 0; i < n; ++i) {
      const bool inside = i >= f.offset && i < f.offset + bytes;
      if (!inside) {
        EXPECT_EQ(p[i], 0) << "byte " << i;
      }
    }
    bool any = false;
    for (std::size_t i = f.offset; i < f.offset + bytes; ++i) any = any || p[i] != 0;
    EXPECT_TRUE(any);
  }
  EXPECT_EQ(covered, total_length(w, true)) << "every field checked";
}

TEST(MavlinkMessages, FieldOffsetsAreTheWireOrder) {
  expect_offsets<Heartbeat>("HEARTBEAT", {{"type", [](Heartbeat& m) { m.type = 0xA1; }},
                                          {"autopilot", [](Heartbeat& m) { m.autopilot = 0xA2; }},
                                          {"base_mode", [](Heartbeat& m) { m.base_mode = 0xA3; }},
                                          {"custom_mode", [](Heartbeat& m) { m.custom_mode = 0x01020304; }},
                                          {"system_status", [](Heartbeat& m) { m.system_status = 0xA5; }},
                                          {"mavlink_version", [](Heartbeat& m) { m.mavlink_version = 3; }}});
  std::vector<std::pair<std::string, std::function<void(CommandLong&)>>> cl = {
      {"target_system", [](CommandLong& m) { m.target_system = 1; }},
      {"target_component", [](CommandLong& m) { m.target_component = 2; }},
      {"command", [](CommandLong& m) { m.command = 0x0201; }},
      {"confirmation", [](CommandLong& m) { m.confirmation = 3; }}};
  for (int i = 0; i < 7; ++i)
    cl.push_back(
        {"param" + std::to_string(i + 1), [i](CommandLong& m) { m.param[static_cast<std::size_t>(i)] = 1.5f; }});
  expect_offsets<CommandLong>("COMMAND_LONG", cl);
  expect_offsets<CommandAck>("COMMAND_ACK", {{"command", [](CommandAck& m) { m.command = 512; }},
                                             {"result", [](CommandAck& m) { m.result = 4; }},
                                             {"progress", [](CommandAck& m) { m.progress = 50; }},
                                             {"result_param2", [](CommandAck& m) { m.result_param2 = -2; }},
                                             {"target_system", [](CommandAck& m) { m.target_system = 9; }},
                                             {"target_component", [](CommandAck& m) { m.target_component = 8; }}});
  using Info = GimbalDeviceInformation;
  expect_offsets<Info>("GIMBAL_DEVICE_INFORMATION",
                       {{"time_boot_ms", [](Info& m) { m.time_boot_ms = 0x11223344; }},
                        {"vendor_name", [](Info& m) { m.vendor_name.fill('v'); }},
                        {"model_name", [](Info& m) { m.model_name.fill('m'); }},
                        {"custom_name", [](Info& m) { m.custom_name.fill('c'); }},
                        {"firmware_version", [](Info& m) { m.firmware_version = 0x01020304; }},
                        {"hardware_version", [](Info& m) { m.hardware_version = 0x05060708; }},
                        {"uid", [](Info& m) { m.uid = 0x0102030405060708ull; }},
                        {"cap_flags", [](Info& m) { m.cap_flags = 0x0102; }},
                        {"custom_cap_flags", [](Info& m) { m.custom_cap_flags = 0x0304; }},
                        {"roll_min", [](Info& m) { m.roll_min = -1.f; }},
                        {"roll_max", [](Info& m) { m.roll_max = 1.f; }},
                        {"pitch_min", [](Info& m) { m.pitch_min = -2.f; }},
                        {"pitch_max", [](Info& m) { m.pitch_max = 2.f; }},
                        {"yaw_min", [](Info& m) { m.yaw_min = -3.f; }},
                        {"yaw_max", [](Info& m) { m.yaw_max = 3.f; }},
                        {"gimbal_device_id", [](Info& m) { m.gimbal_device_id = 1; }},
                        {"cap_flags2", [](Info& m) { m.cap_flags2 = 0x01020304; }}});
  using Set = GimbalDeviceSetAttitude;
  expect_offsets<Set>("GIMBAL_DEVICE_SET_ATTITUDE",
                      {{"target_system", [](Set& m) { m.target_system = 1; }},
                       {"target_component", [](Set& m) { m.target_component = 154; }},
                       {"flags", [](Set& m) { m.flags = 0x0102; }},
                       {"q",
                        [](Set& m) {
                          m.q = {1.f, 2.f, 3.f, 4.f};
                        }},
                       {"angular_velocity_x", [](Set& m) { m.angular_velocity_x = 1.f; }},
                       {"angular_velocity_y", [](Set& m) { m.angular_velocity_y = 2.f; }},
                       {"angular_velocity_z", [](Set& m) { m.angular_velocity_z = 3.f; }}});
  using Status = GimbalDeviceAttitudeStatus;
  expect_offsets<Status>("GIMBAL_DEVICE_ATTITUDE_STATUS",
                         {{"target_system", [](Status& m) { m.target_system = 1; }},
                          {"target_component", [](Status& m) { m.target_component = 191; }},
                          {"time_boot_ms", [](Status& m) { m.time_boot_ms = 1234; }},
                          {"flags", [](Status& m) { m.flags = 0x0102; }},
                          {"q",
                           [](Status& m) {
                             m.q = {1.f, 2.f, 3.f, 4.f};
                           }},
                          {"angular_velocity_x", [](Status& m) { m.angular_velocity_x = 1.f; }},
                          {"angular_velocity_y", [](Status& m) { m.angular_velocity_y = 2.f; }},
                          {"angular_velocity_z", [](Status& m) { m.angular_velocity_z = 3.f; }},
                          {"failure_flags", [](Status& m) { m.failure_flags = 0x01020304; }},
                          {"delta_yaw", [](Status& m) { m.delta_yaw = 0.5f; }},
                          {"delta_yaw_velocity", [](Status& m) { m.delta_yaw_velocity = 0.25f; }},
                          {"gimbal_device_id", [](Status& m) { m.gimbal_device_id = 2; }}});
}

std::vector<std::uint8_t> hex(const std::string& s) {
  std::vector<std::uint8_t> out;
  for (std::size_t i = 0; i + 1 < s.size();) {
    if (s[i] == ' ') {
      ++i;
      continue;
    }
    out.push_back(static_cast<std::uint8_t>(std::stoul(s.substr(i, 2), nullptr, 16)));
    i += 2;
  }
  return out;
}

TEST(MavlinkFrames, PublishedMavlink1HeartbeatChecksTheCrcAndCrcExtra) {
  // A MAVLink 1 HEARTBEAT captured from an ArduPilot vehicle and printed byte by byte in
  // brucebotstudio.com/single-post/2015/10/17/mavlink: seq 0x4E, system 1, component 1,
  // quadrotor (2), ArduPilotMega (3), base_mode 0x51, MAV_STATE_ACTIVE, version 3.
  const auto f = hex("FE 09 4E 01 01 00 00 00 00 00 02 03 51 04 03 1C 7F");
  std::uint16_t crc = crc16(std::span(f).subspan(1, 5 + 9));
  crc = crc16(find(0)->crc_extra, crc);
  EXPECT_EQ(crc, 0x7F1C);
  // The parser skips it whole (MAVLink 1) and reports no frame.
  Parser p;
  int frames = 0;
  p.feed(f, [&](const Frame&) { ++frames; });
  EXPECT_EQ(frames, 0);
  EXPECT_EQ(p.counts().mavlink1, 1u);
  EXPECT_EQ(p.counts().skipped_bytes, 0u);
}

// node-mavlink 2.3.0 (tests/mavlink/gimbal_peer.js golden): the same heartbeat as a MAVLink 2 frame,
// seq 0x4E, system 1, component 1: its payload is 9 bytes (the last is non-zero, nothing cut).
TEST(MavlinkFrames, KnownMavlink2HeartbeatFrame) {
  Heartbeat hb;
  hb.type = 2;
  hb.autopilot = 3;
  hb.base_mode = 0x51;
  hb.custom_mode = 0;
  hb.system_status = 4;
  hb.mavlink_version = 3;
  Sender s{1, 1, 0x4E};
  std::array<std::uint8_t, kMaxFrame> out{};
  const std::size_t n = encode_message(s, hb, out);
  ASSERT_EQ(n, 21u);
  // Header + payload as the serialization guide lays them out; the checksum is CRC-16/MCRF4XX
  // over bytes 1..18 then CRC_EXTRA 50, as node-mavlink computes it (golden from peer.mjs).
  const auto want = hex("FD 09 00 00 4E 01 01 00 00 00 00 00 00 00 02 03 51 04 03");
  EXPECT_TRUE(std::equal(want.begin(), want.end(), out.begin()));
  std::uint16_t crc = crc16(std::span(out).subspan(1, 18));
  crc = crc16(50, crc);
  EXPECT_EQ(out[19], crc & 0xFF);
  EXPECT_EQ(out[20], crc >> 8);
  EXPECT_EQ(s.seq, 0x4F);
}

TEST(MavlinkFrames, TrailingZerosAreCutOnSendAndRestoredOnReceive) {
  GimbalDeviceSetAttitude m;
  m.target_system = 1;
  m.target_component = 154;
  m.flags = set_attitude_flags(YawFrame::kVehicle);
  m.q = {1.f, 0.f, 0.f, 0.f};
  Sender s;
  std::array<std::uint8_t, kMaxFrame> out{};
  const std::size_t n = encode_message(s, m, out);
  EXPECT_EQ(out[1], 32);  // the last byte (target_component) is not zero: nothing cut
  EXPECT_EQ(n, 44u);
  // Zero target ids at the end: cut back to the flags' low byte (44 = 0x002C at offset 28).
  m.target_system = 0;
  m.target_component = 0;
  const std::size_t n2 = encode_message(s, m, out);
  EXPECT_EQ(out[1], 29);
  EXPECT_EQ(n2, 41u);
  Parser p;
  std::vector<GimbalDeviceSetAttitude> got;
  p.feed(std::span(out.data(), n2), [&](const Frame& f) { got.push_back(unpack_set_attitude(f)); });
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].flags, m.flags);
  EXPECT_EQ(got[0].q[0], 1.f);
  EXPECT_EQ(got[0].target_component, 0);
  // An all-zero payload keeps one byte (as MAVLink's C library sends it).
  CommandAck ack{};
  const std::size_t n3 = encode_message(s, ack, out);
  EXPECT_EQ(out[1], 1);
  EXPECT_EQ(n3, 13u);
  // Extensions of a short sender (an older gimbal without cap_flags2) read as zero.
  GimbalDeviceInformation info;
  set_text(info.vendor_name, "qservo");
  info.cap_flags = cap_flags::kHasPitchAxis;
  info.roll_min = -0.5f;
  const std::size_t n4 = encode_message(s, info, out);
  EXPECT_EQ(out[1], 54);  // up to the vendor name's last letter (48 + 6): the rest is zero
  std::vector<GimbalDeviceInformation> infos;
  Parser p2;
  p2.feed(std::span(out.data(), n4), [&](const Frame& f) { infos.push_back(unpack_information(f)); });
  ASSERT_EQ(infos.size(), 1u);
  EXPECT_EQ(text(infos[0].vendor_name), "qservo");
  EXPECT_EQ(infos[0].cap_flags2, 0u);
  EXPECT_EQ(infos[0].caps(), cap_flags::kHasPitchAxis);
  EXPECT_EQ(infos[0].roll_min, -0.5f);
}

// Random messages of every kind survive pack, frame, parse and unpack bit for bit.
TEST(MavlinkFrames, RoundTripsEveryMessageWithRandomFields) {
  const unsigned seed = std::random_device{}();
  std::printf("seed %u (rerun: set it in the test to replay)\n", seed);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  auto b = [&] { return static_cast<std::uint8_t>(byte(rng)); };
  auto f = [&] { return std::uniform_real_distribution<float>(-10.f, 10.f)(rng); };
  Sender s{7, 191, 250};
  for (int trial = 0; trial < 200; ++trial) {
    SCOPED_TRACE(trial);
    std::array<std::uint8_t, kMaxFrame> out{};
    Parser p;
    GimbalDeviceAttitudeStatus st;
    st.target_system = b();
    st.target_component = b() & 1 ? 0 : b();
    st.time_boot_ms = static_cast<std::uint32_t>(rng());
    st.flags = static_cast<std::uint16_t>(rng());
    st.q = {f(), f(), f(), f()};
    st.angular_velocity_x = f();
    st.angular_velocity_y = f();
    st.angular_velocity_z = f();
    st.failure_flags = static_cast<std::uint32_t>(rng());
    st.delta_yaw = trial % 3 ? 0.f : f();
    st.delta_yaw_velocity = trial % 2 ? 0.f : f();
    st.gimbal_device_id = trial % 4 ? 0 : b();
    const std::size_t n = encode_message(s, st, out);
    std::vector<GimbalDeviceAttitudeStatus> got;
    p.feed(std::span(out.data(), n), [&](const Frame& fr) {
      EXPECT_EQ(fr.sysid, 7);
      EXPECT_EQ(fr.compid, 191);
      got.push_back(unpack_attitude_status(fr));
    });
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0].target_system, st.target_system);
    EXPECT_EQ(got[0].target_component, st.target_component);
    EXPECT_EQ(got[0].time_boot_ms, st.time_boot_ms);
    EXPECT_EQ(got[0].flags, st.flags);
    EXPECT_EQ(got[0].q, st.q);
    EXPECT_EQ(got[0].angular_velocity_x, st.angular_velocity_x);
    EXPECT_EQ(got[0].failure_flags, st.failure_flags);
    EXPECT_EQ(got[0].delta_yaw, st.delta_yaw);
    EXPECT_EQ(got[0].delta_yaw_velocity, st.delta_yaw_velocity);
    EXPECT_EQ(got[0].gimbal_device_id, st.gimbal_device_id);

    CommandLong c;
    c.target_system = b();
    c.target_component = b();
    c.command = static_cast<std::uint16_t>(rng());
    c.confirmation = trial % 2 ? 0 : b();
    for (float& v : c.param) v = f();
    const std::size_t n2 = encode_message(s, c, out);
    std::vector<CommandLong> cs;
    p.feed(std::span(out.data(), n2), [&](const Frame& fr) { cs.push_back(unpack_command_long(fr)); });
    ASSERT_EQ(cs.size(), 1u);
    EXPECT_EQ(cs[0].command, c.command);
    EXPECT_EQ(cs[0].param, c.param);
    EXPECT_EQ(cs[0].confirmation, c.confirmation);
    EXPECT_EQ(cs[0].target_component, c.target_component);
  }
}

std::vector<std::uint8_t> frame_of(const GimbalDeviceAttitudeStatus& m, std::uint8_t seq = 0) {
  Sender s{1, 154, seq};
  std::array<std::uint8_t, kMaxFrame> out{};
  const std::size_t n = encode_message(s, m, out);
  return {out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n)};
}

TEST(MavlinkParser, ResynchronisesAfterGarbageBadChecksumsAndFalseStarts) {
  GimbalDeviceAttitudeStatus a;
  a.time_boot_ms = 1;
  a.q = {1.f, 0.f, 0.f, 0.f};
  GimbalDeviceAttitudeStatus b2 = a;
  b2.time_boot_ms = 2;
  std::vector<std::uint8_t> wire = {0x00, 0x13, 0xFD, 0x05};  // garbage with a false start
  auto fa = frame_of(a, 1);
  auto bad = fa;
  bad[12] ^= 0x40;  // corrupted payload: checksum fails
  wire.insert(wire.end(), bad.begin(), bad.end());
  wire.insert(wire.end(), fa.begin(), fa.end());
  auto fb = frame_of(b2, 2);
  wire.push_back(0xFD);  // a false start right before the frame
  wire.insert(wire.end(), fb.begin(), fb.end());

  // Every chunking of the same bytes gives the same frames.
  for (std::size_t chunk : {std::size_t{1}, std::size_t{3}, std::size_t{7}, std::size_t{64}, wire.size()}) {
    SCOPED_TRACE(chunk);
    Parser p;
    std::vector<std::uint32_t> times;
    for (std::size_t i = 0; i < wire.size(); i += chunk)
      p.feed(std::span(wire).subspan(i, std::min(chunk, wire.size() - i)),
             [&](const Frame& f) { times.push_back(unpack_attitude_status(f).time_boot_ms); });
    EXPECT_EQ(times, (std::vector<std::uint32_t>{1, 2}));
    EXPECT_GE(p.counts().bad_checksum, 1u);
  }
}

TEST(MavlinkParser, RejectsSignedUnknownAndBadFlagFrames) {
  GimbalDeviceAttitudeStatus a;
  a.time_boot_ms = 7;
  auto good = frame_of(a);
  // Signed: the incompat flag set, the checksum recomputed, 13 signature bytes appended.
  auto sig = good;
  sig[2] = kIflagSigned;
  {
    const std::size_t len = sig[1];
    std::uint16_t crc = crc16(std::span(sig).subspan(1, 9 + len));
    crc = crc16(137, crc);
    sig[10 + len] = static_cast<std::uint8_t>(crc);
    sig[11 + len] = static_cast<std::uint8_t>(crc >> 8);
    sig.insert(sig.end(), 13, 0xAB);
  }
  auto unknown = good;
  unknown[7] = 0x22;  // msgid 0x22 + ...: not one of ours
  auto flags = good;
  flags[2] = 0x02;
  std::vector<std::uint8_t> wire;
  for (const auto* f : {&sig, &unknown, &flags, &good}) wire.insert(wire.end(), f->begin(), f->end());
  Parser p;
  int frames = 0;
  p.feed(wire, [&](const Frame& f) {
    ++frames;
    EXPECT_EQ(unpack_attitude_status(f).time_boot_ms, 7u);
  });
  EXPECT_EQ(frames, 1);
  EXPECT_EQ(p.counts().signed_frames, 1u);
  EXPECT_GE(p.counts().unknown, 1u);
  EXPECT_GE(p.counts().bad_flags, 1u);
}

TEST(MavlinkParser, RandomBytesNeverYieldAFrameAndNeverStopParsing) {
  const unsigned seed = std::random_device{}();
  std::printf("seed %u\n", seed);
  std::mt19937 rng(seed);
  Parser p;
  int frames = 0;
  std::vector<std::uint8_t> noise(20000);
  for (auto& v : noise) v = static_cast<std::uint8_t>(rng() % 4 == 0 ? 0xFD : rng());
  p.feed(noise, [&](const Frame&) { ++frames; });
  EXPECT_LE(frames, 1);  // a 16-bit checksum may pass by chance, rarely
  GimbalDeviceAttitudeStatus a;
  a.time_boot_ms = 99;
  const auto good = frame_of(a);
  // Whatever the noise left buffered, a few good frames are found again within two frames.
  std::vector<std::uint32_t> got;
  // (A false start in the noise may claim up to 280 bytes before it fails: six frames are more.)
  for (int i = 0; i < 6; ++i)
    p.feed(good, [&](const Frame& f) { got.push_back(unpack_attitude_status(f).time_boot_ms); });
  EXPECT_GE(got.size(), 4u);
}

// ---- FLU <-> FRD ----

DeviceModel gimbal3() {
  DeviceModel m;
  m.name = "gimbal3";
  m.kinematics = Kinematics::kGimbal3;
  auto axis = [](const char* name, Vec3 a, double lo, double hi) {
    AxisSpec s;
    s.name = name;
    s.axis = a;
    s.min_rad = lo * kRadPerDeg;
    s.max_rad = hi * kRadPerDeg;
    s.max_vel_rad_s = 2.0;
    s.max_acc_rad_s2 = 10.0;
    return s;
  };
  m.axes = {axis("yaw", Vec3::UnitZ(), -170, 170), axis("roll", Vec3::UnitX(), -45, 45),
            axis("pitch", Vec3::UnitY(), -100, 120)};
  return *validate(m);
}

TEST(MavlinkFrames, CameraPointingUpIsPositiveMavlinkPitch) {
  auto chain = KinematicChain::build(gimbal3());
  ASSERT_TRUE(chain);
  JointVector j = JointVector::Zero(3);
  j[2] = -30.0 * kRadPerDeg;  // qservo pitch -30°: the camera points 30° up
  const Quat q_flu = chain->forward(j);
  EXPECT_GT(chain->boresight(j).z(), 0.4);  // up in FLU
  const Quat q_frd = flu_to_frd(q_flu);
  const Vec3 rpy = frd_euler_rpy(q_frd);
  EXPECT_NEAR(rpy.y(), 30.0 * kRadPerDeg, 1e-12);  // MAVLink pitch +30°: up
  EXPECT_NEAR(rpy.x(), 0.0, 1e-12);
  EXPECT_NEAR(rpy.z(), 0.0, 1e-12);
  // The boresight in FRD has a negative z (z is down).
  EXPECT_LT(rotate(q_frd, Vec3::UnitX()).z(), -0.4);

  // Yaw left in qservo (positive about z up) is negative MAVLink yaw (positive to the right);
  // roll keeps its sign (the x axes agree).
  j = JointVector::Zero(3);
  j[0] = 20.0 * kRadPerDeg;
  EXPECT_NEAR(frd_euler_rpy(flu_to_frd(chain->forward(j))).z(), -20.0 * kRadPerDeg, 1e-12);
  j = JointVector::Zero(3);
  j[1] = 10.0 * kRadPerDeg;
  EXPECT_NEAR(frd_euler_rpy(flu_to_frd(chain->forward(j))).x(), 10.0 * kRadPerDeg, 1e-12);

  // An angular velocity pitching the camera up (qservo -y) is +y in FRD ("positive: pitching up").
  const Vec3 w = chain->angular_velocity(JointVector::Zero(3), (JointVector(3) << 0, 0, -0.5).finished());
  EXPECT_NEAR(flu_to_frd(w).y(), 0.5, 1e-12);
}

TEST(MavlinkFrames, ConversionIsItsOwnInverseAndARotationConjugate) {
  const unsigned seed = std::random_device{}();
  std::printf("seed %u\n", seed);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n;
  const Quat half_x(0.0, 1.0, 0.0, 0.0);  // the half turn about x relating FLU and FRD
  for (int i = 0; i < 100; ++i) {
    const Quat q = Quat(n(rng), n(rng), n(rng), n(rng)).normalized();
    EXPECT_NEAR(angle_between(frd_to_flu(flu_to_frd(q)), q), 0.0, 1e-12);
    EXPECT_NEAR(angle_between(flu_to_frd(q), half_x * q * half_x.conjugate()), 0.0, 1e-12);
    const Vec3 v(n(rng), n(rng), n(rng));
    EXPECT_LT((flu_to_frd(v) - rotate(half_x, v)).norm(), 1e-12);
  }
}

TEST(MavlinkSettings, DefaultsAndIdChecks) {
  GimbalSettings s;
  EXPECT_EQ(s.target_system, 1);
  EXPECT_EQ(s.target_component, 154);
  EXPECT_EQ(s.system, 1);
  EXPECT_EQ(s.component, 191);
  EXPECT_EQ(s.yaw_frame, YawFrame::kVehicle);
  EXPECT_TRUE(validate(s));
  s.target_component = 0;
  EXPECT_EQ(validate(s).error().field, "target_component");
  s = {};
  s.component = 154;
  EXPECT_EQ(validate(s).error().field, "component");
  EXPECT_EQ(set_attitude_flags(YawFrame::kVehicle), 4 | 8 | 32);
  EXPECT_EQ(set_attitude_flags(YawFrame::kEarth), 4 | 8 | 64);
}

TEST(MavlinkSettings, SerialWireLimit) {
  // 115200 8N1: 11520 bytes/s, 21 of them the gimbal's heartbeat, 61 per status frame.
  EXPECT_NEAR(wire_limit_hz(115200), (11520.0 - 21.0) / 61.0, 1e-9);
  EXPECT_NEAR(cycle_bytes(100.0), 61.0 + 0.21, 1e-9);
}

}  // namespace
}  // namespace qservo
