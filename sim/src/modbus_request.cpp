#include "qservo/sim/modbus_request.hpp"

#include <algorithm>

namespace qservo::sim {
namespace {

std::uint16_t word(std::span<const std::uint8_t> p, std::size_t at) {
  return static_cast<std::uint16_t>((p[at] << 8) | p[at + 1]);
}

ParsedRequest bad_value(std::uint8_t fc) {
  ParsedRequest r;
  r.request.function = fc;
  r.error = ModbusException::kIllegalDataValue;
  return r;
}

}  // namespace

ParsedRequest parse_request(std::span<const std::uint8_t> pdu) noexcept {
  ParsedRequest out;
  if (pdu.empty()) return bad_value(0);
  const std::uint8_t fc = pdu[0];
  out.request.function = fc;
  switch (static_cast<FunctionCode>(fc)) {
    case FunctionCode::kReadHolding:
    case FunctionCode::kReadInput: {
      if (pdu.size() != 5) return bad_value(fc);
      const std::uint16_t n = word(pdu, 3);
      if (n < 1 || n > codec::kMaxReadRegisters) return bad_value(fc);
      out.request.read = {word(pdu, 1), n};
      return out;
    }
    case FunctionCode::kWriteSingle:
      if (pdu.size() != 5) return bad_value(fc);
      out.request.write = {word(pdu, 1), 1};
      out.request.values = pdu.subspan(3, 2);
      return out;
    case FunctionCode::kWriteMultiple: {
      if (pdu.size() < 6) return bad_value(fc);
      const std::uint16_t n = word(pdu, 3);
      const std::uint8_t bytes = pdu[5];
      if (n < 1 || n > codec::kMaxWriteRegisters || bytes != 2 * n || pdu.size() != 6u + bytes) return bad_value(fc);
      out.request.write = {word(pdu, 1), n};
      out.request.values = pdu.subspan(6, bytes);
      return out;
    }
    case FunctionCode::kReadWrite: {
      if (pdu.size() < 10) return bad_value(fc);
      const std::uint16_t nr = word(pdu, 3);
      const std::uint16_t nw = word(pdu, 7);
      const std::uint8_t bytes = pdu[9];
      if (nr < 1 || nr > codec::kMaxReadRegisters || nw < 1 || nw > codec::kMaxFc23WriteRegisters || bytes != 2 * nw ||
          pdu.size() != 10u + bytes)
        return bad_value(fc);
      out.request.read = {word(pdu, 1), nr};
      out.request.write = {word(pdu, 5), nw};
      out.request.values = pdu.subspan(10, bytes);
      return out;
    }
  }
  out.error = ModbusException::kIllegalFunction;
  return out;
}

int implied_pdu_size(std::span<const std::uint8_t> p) noexcept {
  if (p.empty()) return -1;
  switch (static_cast<FunctionCode>(p[0])) {
    case FunctionCode::kReadHolding:
    case FunctionCode::kReadInput:
    case FunctionCode::kWriteSingle: return 5;
    case FunctionCode::kWriteMultiple: return p.size() < 6 ? -1 : 6 + p[5];
    case FunctionCode::kReadWrite: return p.size() < 10 ? -1 : 10 + p[9];
  }
  return 0;
}

TcpFrame frame_tcp(std::span<const std::uint8_t> s) noexcept {
  TcpFrame f;
  const auto malformed = [&f](const char* why) {
    f.status = FrameStatus::kMalformed;
    f.why = why;
    return f;
  };
  if (s.size() >= 2) f.transaction = word(s, 0);
  if (s.size() >= 4 && word(s, 2) != 0) return malformed("protocol id is not 0 (Modbus)");
  if (s.size() < 6) return f;
  const std::size_t length = word(s, 4);
  if (length < 2) return malformed("length field below 2 (a unit id and a function code)");
  if (length > kMaxPduBytes + 1) return malformed("length field above 254 (a PDU is at most 253 bytes)");
  const std::size_t pdu_size = length - 1;
  const std::size_t have = s.size() < kMbapBytes ? 0 : std::min(s.size() - kMbapBytes, pdu_size);
  const int implied = implied_pdu_size(s.subspan(std::min(s.size(), kMbapBytes), have));
  if (implied > 0 && static_cast<std::size_t>(implied) != pdu_size)
    return malformed("length field disagrees with the size the PDU gives itself");
  if (s.size() < kMbapBytes + pdu_size) return f;
  if (implied < 0) return malformed("length field too short for the PDU's own header");
  f.status = FrameStatus::kFrame;
  f.size = kMbapBytes + pdu_size;
  f.unit = s[kMbapBytes - 1];
  return f;
}

std::uint16_t crc16(std::span<const std::uint8_t> bytes) noexcept {
  std::uint16_t crc = 0xFFFF;
  for (const std::uint8_t b : bytes) {
    crc ^= b;
    for (int k = 0; k < 8; ++k) crc = (crc & 1u) ? static_cast<std::uint16_t>((crc >> 1) ^ 0xA001u) : crc >> 1;
  }
  return crc;
}

RtuFrame frame_rtu(std::span<const std::uint8_t> b, bool silent) noexcept {
  RtuFrame f;
  const auto discard = [&f, &b](const char* why) {
    f.status = RtuStatus::kDiscard;
    f.size = b.size();
    f.why = why;
    return f;
  };
  const auto wait_or = [&](const char* why) { return silent ? discard(why) : f; };
  if (b.size() < 2) return wait_or("a frame shorter than 4 bytes");
  const int implied = implied_pdu_size(b.subspan(1));
  if (implied < 0) return wait_or("a frame torn before its byte count");
  // An unserved function: its frame is whatever came before the silence.
  const std::size_t size = implied == 0 ? (silent ? b.size() : 0) : 1 + static_cast<std::size_t>(implied) + 2;
  if (size == 0) return f;
  if (size > kRtuMaxFrameBytes) return discard("a frame longer than 256 bytes");
  if (size < kRtuMinFrameBytes) return discard("a frame shorter than 4 bytes");
  if (b.size() < size) return wait_or("a frame torn before its end");
  const std::uint16_t crc = crc16(b.first(size - 2));
  if (b[size - 2] != (crc & 0xFF) || b[size - 1] != (crc >> 8)) return discard("a bad CRC");
  f.status = RtuStatus::kFrame;
  f.size = size;
  f.unit = b[0];
  return f;
}

std::size_t render_reply(const ModbusRequest& r, std::span<const std::uint16_t> values,
                         std::span<std::uint8_t> out) noexcept {
  const auto put16 = [&out](std::size_t at, std::uint16_t v) {
    out[at] = static_cast<std::uint8_t>(v >> 8);
    out[at + 1] = static_cast<std::uint8_t>(v & 0xFF);
  };
  switch (static_cast<FunctionCode>(r.function)) {
    case FunctionCode::kReadHolding:
    case FunctionCode::kReadInput:
    case FunctionCode::kReadWrite: {
      const std::size_t n = r.read.count;
      if (values.size() < n || out.size() < 2 + 2 * n) return 0;
      out[0] = r.function;
      out[1] = static_cast<std::uint8_t>(2 * n);
      for (std::size_t i = 0; i < n; ++i) put16(2 + 2 * i, values[i]);
      return 2 + 2 * n;
    }
    case FunctionCode::kWriteSingle:
    case FunctionCode::kWriteMultiple:
      if (out.size() < 5) return 0;
      out[0] = r.function;
      put16(1, r.write.start);
      // FC06 echoes the value written, FC16 the quantity.
      put16(3, r.function == static_cast<std::uint8_t>(FunctionCode::kWriteSingle) ? r.value(0) : r.write.count);
      return 5;
  }
  return 0;
}

std::size_t render_exception(std::uint8_t function, ModbusException ex, std::span<std::uint8_t> out) noexcept {
  if (out.size() < 2) return 0;
  out[0] = static_cast<std::uint8_t>(function | 0x80);
  out[1] = static_cast<std::uint8_t>(ex);
  return 2;
}

std::size_t wrap_tcp(std::uint16_t transaction, std::uint8_t unit, std::span<const std::uint8_t> pdu,
                     std::span<std::uint8_t> out) noexcept {
  const std::size_t n = kMbapBytes + pdu.size();
  if (pdu.empty() || pdu.size() > kMaxPduBytes || out.size() < n) return 0;
  const std::size_t length = pdu.size() + 1;
  out[0] = static_cast<std::uint8_t>(transaction >> 8);
  out[1] = static_cast<std::uint8_t>(transaction & 0xFF);
  out[2] = 0;
  out[3] = 0;
  out[4] = static_cast<std::uint8_t>(length >> 8);
  out[5] = static_cast<std::uint8_t>(length & 0xFF);
  out[6] = unit;
  std::copy(pdu.begin(), pdu.end(), out.begin() + kMbapBytes);
  return n;
}

std::size_t wrap_rtu(std::uint8_t unit, std::span<const std::uint8_t> pdu, std::span<std::uint8_t> out) noexcept {
  const std::size_t n = 1 + pdu.size() + 2;
  if (pdu.empty() || n > kRtuMaxFrameBytes || out.size() < n) return 0;
  out[0] = unit;
  std::copy(pdu.begin(), pdu.end(), out.begin() + 1);
  const std::uint16_t crc = crc16(out.first(n - 2));
  out[n - 2] = static_cast<std::uint8_t>(crc & 0xFF);
  out[n - 1] = static_cast<std::uint8_t>(crc >> 8);
  return n;
}

RegisterAccess::RegisterAccess(const RegisterMap& m, std::size_t axes) : control_(m.control) {
  std::vector<std::pair<std::uint32_t, Kind>> regs;
  const auto one = [&](std::uint32_t a, Kind k) { regs.emplace_back(a, k); };
  const auto two = [&](std::uint32_t a, Kind k) {
    one(a, k);
    one(a + 1, k);
  };
  one(m.control, Kind::kReadWrite);
  one(m.heartbeat, Kind::kReadWrite);
  one(m.watchdog_ms, Kind::kReadWrite);
  one(m.status, Kind::kReadOnly);
  one(m.fault_code, Kind::kReadOnly);
  one(m.heartbeat_echo, Kind::kReadOnly);
  one(m.axis_count, Kind::kReadOnly);
  one(m.map_version, Kind::kReadOnly);
  for (std::size_t i = 0; i < axes; ++i) {
    const std::uint32_t s = static_cast<std::uint32_t>(m.axis_stride) * static_cast<std::uint32_t>(i);
    two(m.target_pos + s, Kind::kReadWrite);
    two(m.target_vel + s, Kind::kReadWrite);
    two(m.actual_pos + s, Kind::kReadOnly);
    two(m.actual_vel + s, Kind::kReadOnly);
  }
  std::uint32_t top = 0;
  for (const auto& r : regs) top = std::max(top, r.first + 1);
  kind_.assign(top, Kind::kNone);
  // Gaps inside the cycle blocks (an inline map with a wide axis stride) must not break the
  // one-FC23 cycle: they read as 0, and writes to the command block's gaps are ignored.
  const codec::Block cmd = codec::command_block(m, axes);
  const codec::Block fb = codec::feedback_block(m, axes);
  for (std::uint32_t a = cmd.start; a < cmd.end(); ++a) kind_[a] = Kind::kReadWrite;
  for (std::uint32_t a = fb.start; a < fb.end(); ++a) kind_[a] = Kind::kReadOnly;
  for (const auto& r : regs) kind_[r.first] = r.second;
}

bool RegisterAccess::all(const codec::Block& b, bool need_write, bool input_only) const noexcept {
  if (b.end() > kind_.size()) return false;
  for (std::uint32_t a = b.start; a < b.end(); ++a) {
    const Kind k = kind_[a];
    if (k == Kind::kNone) return false;
    if (need_write && k != Kind::kReadWrite) return false;
    if (input_only && k != Kind::kReadOnly) return false;
  }
  return true;
}

ModbusException RegisterAccess::check(const ModbusRequest& r) const noexcept {
  const bool reads = r.read.count > 0;
  const bool writes = r.write.count > 0;
  const bool input = r.function == static_cast<std::uint8_t>(FunctionCode::kReadInput);
  if (reads && !all(r.read, false, input)) return ModbusException::kIllegalDataAddress;
  if (writes && !all(r.write, true, false)) return ModbusException::kIllegalDataAddress;
  if (writes && r.write.contains(control_)) {
    const std::uint16_t v = r.value(control_ - r.write.start);
    if ((v & ~kControlMask) != 0) return ModbusException::kIllegalDataValue;
  }
  return ModbusException::kNone;
}

}  // namespace qservo::sim
