#!/usr/bin/env python3
"""Writes the seed corpora of the SimpleBGC fuzz targets (fuzz/corpus/simplebgc_reply and
fuzz/corpus/simplebgc_request). Each seed's first byte is the target's chunking (and, for the
request target, bit 7 a drive fault at (byte & 0x3F) ms); the rest is what the wire carries."""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))


def rev8(b):
    return int(f"{b:08b}"[::-1], 2)


def crc(data):
    reg = 0
    for b in data:
        reg ^= rev8(b) << 8
        for _ in range(8):
            reg = ((reg << 1) ^ 0x8005) & 0xFFFF if reg & 0x8000 else (reg << 1) & 0xFFFF
    return reg


def frame(cmd, payload=b""):
    head = bytes([cmd, len(payload), (cmd + len(payload)) & 0xFF])
    c = crc(head + payload)
    return b"$" + head + payload + bytes([c & 0xFF, c >> 8])


def write(target, name, data):
    d = os.path.join(HERE, "corpus", target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


angles = frame(73, struct.pack("<9h", 10, 20, 30, -910, -900, 40, 32767, -32768, 0))
confirm = frame(67, bytes([67]))
error = frame(255, bytes([67, 10, 0, 0, 0, 0]))
board = frame(86, bytes([30]) + struct.pack("<HBHBIH", 2730, 0x1C, 0, 0, 0, 0) + bytes(5))
write("simplebgc_reply", "angles", b"\x07" + angles)
write("simplebgc_reply", "confirm_then_angles", b"\x40" + confirm + angles)
write("simplebgc_reply", "error_short", b"\x01" + frame(255, bytes([67, 8])))
write("simplebgc_reply", "error_full", b"\x03" + error)
write("simplebgc_reply", "board_info", b"\x05" + board)
write("simplebgc_reply", "garbage_between", b"\x02" + b"\x00$\x24\xff" + confirm + b"$$$" + angles)
bad = bytearray(angles)
bad[-1] ^= 1
write("simplebgc_reply", "bad_crc_then_good", b"\x09" + bytes(bad) + angles)
write("simplebgc_reply", "bad_header", b"\x04" + b"$\x49\x12\x00" + angles)
write("simplebgc_reply", "max_payload", b"\x3f" + frame(200, bytes(range(255))))
write("simplebgc_reply", "confirm_data2", b"\x01" + frame(67, bytes([77, 0x34, 0x12])))

ctrl = frame(67, bytes([0x83, 0x83, 0x03]) + struct.pack("<6h", 0, 0, 5000, 455, -819, -1365))
write("simplebgc_request", "board_info", b"\x05" + frame(86, b"\0\0"))
write("simplebgc_request", "motors_on_control_angles", b"\x1f" + frame(77) + ctrl + frame(73))
write("simplebgc_request", "motors_off", b"\x02" + frame(77) + frame(109, b"\0") + frame(73))
write("simplebgc_request", "fault_then_control", b"\x82" + frame(77) + ctrl * 4 + frame(73))
write("simplebgc_request", "unknown_and_config", b"\x07" + frame(200) + frame(90, bytes(41)))
write("simplebgc_request", "wrong_sizes", b"\x03" + frame(67, b"\x03") + frame(73, b"\x01") + frame(109, b"\x01\x02"))
bad = bytearray(ctrl)
bad[-2] ^= 0x10
write("simplebgc_request", "bad_crc", b"\x01" + frame(77) + bytes(bad) + frame(73))
write("simplebgc_request", "mode_angle", b"\x10" + frame(77) + frame(67, bytes([2, 2, 2]) + bytes(12)))
