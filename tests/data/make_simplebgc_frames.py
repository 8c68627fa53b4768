#!/usr/bin/env python3
"""Golden SimpleBGC v2 frames for tests/simplebgc/simplebgc_codec_test.cpp, computed independently
of the C++ codec: the CRC here is the textbook MSB-first CRC-16 (polynomial 0x8005, initial 0)
fed with bit-reversed bytes, which is what "input reflected, output not reflected" means, so a
mistake in the codec's LSB-first loop would not be repeated here. Run it and paste the lines."""
import struct


def rev8(b):
    return int(f"{b:08b}"[::-1], 2)


def crc_msb_first(data, poly=0x8005):
    reg = 0
    for b in data:
        reg ^= b << 8
        for _ in range(8):
            reg = ((reg << 1) ^ poly) & 0xFFFF if reg & 0x8000 else (reg << 1) & 0xFFFF
    return reg


def crc(data):
    return crc_msb_first([rev8(b) for b in data])


def frame(cmd, payload):
    head = [cmd, len(payload), (cmd + len(payload)) & 0xFF]
    c = crc(head + list(payload))
    return bytes([0x24] + head + list(payload) + [c & 0xFF, c >> 8])


print("check 123456789:", hex(crc(b"123456789")))
print("GET_ANGLES request:", frame(73, b"").hex(" "))
print("MOTORS_ON:", frame(77, b"").hex(" "))
print("BOARD_INFO request (cfg 0):", frame(86, b"\0\0").hex(" "))
# Roll 0 at 0; pitch +10 deg at +5 deg/s (high resolution: 5000 x 0.001); yaw -30 deg at
# -100 deg/s (standard unit: -819 x 0.1220740379, too fast for the high-resolution int16).
payload = bytes([0x83, 0x83, 0x03]) + struct.pack(
    "<hhhhhh", 0, 0, 5000, round(10 * 16384 / 360), round(-100 / 0.1220740379), round(-30 * 16384 / 360))
print("CMD_CONTROL:", frame(67, payload).hex(" "))
