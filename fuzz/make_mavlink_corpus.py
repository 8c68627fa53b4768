#!/usr/bin/env python3
"""Writes the seed corpora of the MAVLink gimbal fuzz targets (fuzz/corpus/mavlink_status: what
a gimbal sends to qservod's driver; fuzz/corpus/mavlink_command: what a manager sends to
qservo-sim's gimbal). Each seed's first byte is the target's chunking (for the command target,
bit 6 a continuous yaw and bit 7 a drive fault at (byte & 0x3F) ms); the rest is what the wire
carries. The frames are built here, independently of qservo's codec: MAVLink 2 framing, the
CRC-16/MCRF4XX with each message's CRC_EXTRA (common.xml, minimal.xml), payload fields in wire
order (by element size, largest first, then the extensions), trailing zeros cut."""
import math
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))

# msgid: (CRC_EXTRA, struct format of the payload in wire order, extensions included)
MESSAGES = {
    0: (50, "<IBBBBB"),  # HEARTBEAT: custom_mode, type, autopilot, base_mode, system_status, mavlink_version
    76: (152, "<7fHBBB"),  # COMMAND_LONG: param1..7, command, target_system, target_component, confirmation
    77: (143, "<HBBiBB"),  # COMMAND_ACK: command, result; progress, result_param2, target_system, target_component
    # GIMBAL_DEVICE_INFORMATION: uid, time_boot_ms, firmware, hardware, roll/pitch/yaw min/max,
    # cap_flags, custom_cap_flags, vendor, model, custom names; gimbal_device_id, cap_flags2
    283: (74, "<QIII6fHH32s32s32sBI"),
    284: (99, "<4f3fHBB"),  # GIMBAL_DEVICE_SET_ATTITUDE: q, angular velocity, flags, targets
    # GIMBAL_DEVICE_ATTITUDE_STATUS: time_boot_ms, q, angular velocity, failure_flags, flags,
    # targets; delta_yaw, delta_yaw_velocity, gimbal_device_id
    285: (137, "<I4f3fIHBBffB"),
}


def x25(data, crc=0xFFFF):
    for b in data:
        t = b ^ (crc & 0xFF)
        t = (t ^ (t << 4)) & 0xFF
        crc = ((crc >> 8) ^ (t << 8) ^ (t << 3) ^ (t >> 4)) & 0xFFFF
    return crc


class Sender:
    def __init__(self, sysid, compid):
        self.sysid, self.compid, self.seq = sysid, compid, 0

    def frame(self, msgid, *fields, truncate=True, extra=None):
        crc_extra, fmt = MESSAGES[msgid]
        payload = struct.pack(fmt, *fields)
        if truncate:
            payload = payload.rstrip(b"\0") or payload[:1]
        head = bytes([len(payload), 0, 0, self.seq, self.sysid, self.compid]) + struct.pack("<I", msgid)[:3]
        self.seq = (self.seq + 1) & 0xFF
        crc = x25(bytes([extra if extra is not None else crc_extra]), x25(head + payload))
        return b"\xfd" + head + payload + struct.pack("<H", crc)


def quat(roll, pitch, yaw):
    """MAVLink's Tait-Bryan angles [deg] (yaw, pitch, roll, intrinsic) as q (w, x, y, z)."""
    r, p, y = (math.radians(a) / 2 for a in (roll, pitch, yaw))
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy)


def write(target, name, data):
    d = os.path.join(HERE, "corpus", target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


NAN = float("nan")
RAD = math.pi / 180
CAPS = 4 | 16 | 32 | 128 | 256 | 1024

# ---- What a gimbal (system 1, component 154) sends to the manager (1, 191).
g = Sender(1, 154)
hb = g.frame(0, 0, 26, 8, 0, 4, 3)
ack_info = g.frame(77, 512, 0, 0, 0, 1, 191)
ack_interval = g.frame(77, 511, 0, 0, 0, 1, 191)
ack_denied = g.frame(77, 511, 2, 0, 0, 1, 191)
limits = [-45 * RAD, 45 * RAD, -90 * RAD, 45 * RAD, -170 * RAD, 170 * RAD]
info = g.frame(283, 0x71736572766F, 1200, 1, 1, *limits, CAPS, 0, b"qservo", b"qservo-sim gimbal", b"fuzz",
               0, CAPS)
info_nan = g.frame(283, 7, 1, 0x01000203, 2, NAN, NAN, -90 * RAD, 45 * RAD, NAN, NAN, CAPS | 2048, 0,
                   b"V" * 32, b"M" * 32, b"", 1, 0)


def status(roll, pitch, yaw, w=(0.0, 0.0, 0.0), failure=0, t=1300):
    return g.frame(285, t, *quat(roll, pitch, yaw), *w, failure, 4 | 8 | 32, 1, 191, NAN, NAN, 0)


st = status(0, 15, 30, (0.0, 0.1, -0.2))
write("mavlink_status", "heartbeat", b"\x07" + hb)
write("mavlink_status", "connect", b"\x7f" + hb + ack_info + info + ack_interval + st)
write("mavlink_status", "information_nan_limits", b"\x10" + info_nan)
write("mavlink_status", "status_stream", b"\x3c" + b"".join(status(0, -k, 2 * k, t=1300 + 10 * k) for k in range(6)))
write("mavlink_status", "status_failure", b"\x05" + status(5, 0, 0, failure=32 | 2) + status(0, 0, 0, failure=8 | 512))
write("mavlink_status", "status_nan_q", b"\x01" + g.frame(285, 1, NAN, NAN, NAN, NAN, NAN, NAN, NAN, 0, 0, 1, 191,
                                                          NAN, NAN, 0))
write("mavlink_status", "status_zero_q", b"\x20" + g.frame(285, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 191, 0, 0, 0))
write("mavlink_status", "status_untruncated", b"\x31" + g.frame(285, 9, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
                                                                truncate=False))
write("mavlink_status", "ack_denied", b"\x02" + ack_denied)
bad = bytearray(st)
bad[-1] ^= 0x40
write("mavlink_status", "bad_crc_then_good", b"\x09" + bytes(bad) + st)
write("mavlink_status", "wrong_crc_extra", b"\x0b" + g.frame(285, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0, 1, 191, 0, 0, 0,
                                                             extra=0) + hb)
mav1 = b"\xfe\x09\x00\x01\x9a\x00" + bytes(9) + b"\x00\x00"
write("mavlink_status", "mavlink1_then_good", b"\x04" + mav1 + hb)
signed = bytearray(hb)
signed[2] = 0x01
write("mavlink_status", "signed_then_good", b"\x06" + bytes(signed) + bytes(13) + st)
flags = bytearray(hb)
flags[2] = 0x02
write("mavlink_status", "unknown_incompat_flag", b"\x03" + bytes(flags) + hb)
unknown = b"\xfd\x03\x00\x00\x00\x01\x9a\x21\x00\x00\x01\x02\x03\x55\xaa"  # msgid 33, not the gimbal's
write("mavlink_status", "unknown_message_then_good", b"\x08" + unknown + st)
write("mavlink_status", "garbage_between", b"\x02" + b"\x00\xfd\xfd\x01" + hb + b"\xfd\xff" + st)
write("mavlink_status", "empty_payload", b"\x01" + b"\xfd\x00\x00\x00\x05\x01\x9a\x00\x00\x00" +
      struct.pack("<H", x25(bytes([50]), x25(b"\x00\x00\x00\x05\x01\x9a\x00\x00\x00"))))

# ---- What a manager (1, 191) sends to the gimbal (1, 154).
m = Sender(1, 191)
mhb = m.frame(0, 0, 18, 8, 0, 3, 3)
req_info = m.frame(76, 283, 0, 0, 0, 0, 0, 0, 512, 1, 154, 0)
req_status = m.frame(76, 285, 0, 0, 0, 0, 0, 0, 512, 1, 154, 0)
interval = m.frame(76, 285, 4000, 0, 0, 0, 0, 0, 511, 1, 154, 0)


def setpoint(roll, pitch, yaw, w=(0.0, 0.0, 0.0), target=(1, 154)):
    return m.frame(284, *quat(roll, pitch, yaw), *w, 4 | 8 | 32, *target)


write("mavlink_command", "connect_and_follow", b"\x1f" + mhb + req_info + interval +
      b"".join(setpoint(0, k, -k, (0.0, 0.2, -0.2)) for k in range(8)))
write("mavlink_command", "connect_continuous_yaw", b"\x5f" + mhb + req_info + interval +
      b"".join(setpoint(0, 0, 30 * k) for k in range(7)))
write("mavlink_command", "request_status", b"\x03" + mhb + req_status)
write("mavlink_command", "interval_off_and_default", b"\x0a" + interval +
      m.frame(76, 285, -1, 0, 0, 0, 0, 0, 511, 1, 154, 0) + m.frame(76, 285, 0, 0, 0, 0, 0, 0, 511, 0, 0, 0))
write("mavlink_command", "interval_bad", b"\x01" + m.frame(76, 285, NAN, 0, 0, 0, 0, 0, 511, 1, 154, 0) +
      m.frame(76, 285, -5, 0, 0, 0, 0, 0, 511, 1, 154, 0) + m.frame(76, 285, 1e30, 0, 0, 0, 0, 0, 511, 1, 154, 0))
write("mavlink_command", "unknown_commands", b"\x02" + m.frame(76, 0, 0, 0, 0, 0, 0, 0, 1000, 1, 154, 0) +
      m.frame(76, 9999, 0, 0, 0, 0, 0, 0, 512, 1, 154, 0))
write("mavlink_command", "not_for_us", b"\x04" + m.frame(76, 283, 0, 0, 0, 0, 0, 0, 512, 2, 154, 0) +
      setpoint(0, 40, 0, target=(1, 155)))
write("mavlink_command", "nan_setpoint", b"\x05" + mhb + m.frame(284, NAN, NAN, NAN, NAN, 0, 0, 0, 44, 1, 154) +
      m.frame(284, 1, 0, 0, 0, NAN, NAN, NAN, 44, 1, 154))
write("mavlink_command", "huge_rates", b"\x06" + mhb + setpoint(0, 80, 0, (1e30, -1e30, 3e38)))
write("mavlink_command", "beyond_travel", b"\x07" + mhb + setpoint(80, -89, 179) + setpoint(0, 89.9, -179))
write("mavlink_command", "fault_then_follow", b"\x85" + mhb + b"".join(setpoint(0, 2 * k, 0) for k in range(10)))
bad = bytearray(req_info)
bad[-2] ^= 0x01
write("mavlink_command", "bad_crc_then_good", b"\x08" + bytes(bad) + req_info)
write("mavlink_command", "signed_request", b"\x09" + req_info[:2] + b"\x01" + req_info[3:] + bytes(13) + mhb)
