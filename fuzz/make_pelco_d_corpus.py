#!/usr/bin/env python3
"""Writes the seed corpora of the Pelco-D fuzz targets (fuzz/corpus/pelco_d_reply and
fuzz/corpus/pelco_d_request). Each seed's first byte is the target's case byte (see the top of
pelco_d_reply_fuzz.cpp and pelco_d_request_fuzz.cpp: chunking, address, head settings,
faults); the rest is what the RS-485 line carries."""
import os

HERE = os.path.dirname(os.path.abspath(__file__))

SET_PAN, SET_TILT = 0x4B, 0x4D
QUERY_PAN, QUERY_TILT = 0x51, 0x53
PAN_ANSWER, TILT_ANSWER = 0x59, 0x5B


def frame(address, cmd1, cmd2, value=0):
    """FF addr cmd1 cmd2 data1 data2 sum, the 16-bit value high byte first."""
    body = bytes([address, cmd1, cmd2, (value >> 8) & 0xFF, value & 0xFF])
    return b"\xff" + body + bytes([sum(body) & 0xFF])


def general(address, alarm=0):
    """The 4-byte general response FF addr alarm sum, as the codec reads it (sum = addr + alarm)."""
    return bytes([0xFF, address, alarm, (address + alarm) & 0xFF])


def write(target, name, data):
    d = os.path.join(HERE, "corpus", target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


# ---- pelco_d_reply: what the host reads. Case byte: bits 0..4 chunking, 5..7 settings. ----
pan = frame(1, 0, PAN_ANSWER, 35000)
tilt = frame(1, 0, TILT_ANSWER, 1234)
write("pelco_d_reply", "pan_answer", b"\x06" + pan)
write("pelco_d_reply", "tilt_answer_split", b"\x00" + tilt)
write("pelco_d_reply", "both_answers_left_down", b"\x7f" + pan + tilt)
write("pelco_d_reply", "general_then_answer", b"\x02" + general(1) + pan)
write("pelco_d_reply", "general_alarm_then_answer", b"\x03" + general(1, 0x58) + tilt)
# Address 0x59: a position answer whose first four bytes also pass as a general response.
write("pelco_d_reply", "ambiguous_prefix", b"\x01" + frame(0x59, 0, PAN_ANSWER, 0) + frame(0x59, 0, TILT_ANSWER, 9000))
write("pelco_d_reply", "garbage_between", b"\x04" + b"\x00\xff\x12" + pan + b"\xff\xff" + tilt)
bad = bytearray(pan)
bad[-1] ^= 0x01
write("pelco_d_reply", "bad_sum_then_good", b"\x05" + bytes(bad) + tilt)
write("pelco_d_reply", "out_of_range_value", b"\x86" + frame(1, 0, PAN_ANSWER, 36000) + frame(1, 0, TILT_ANSWER, 0xFFFF))
write("pelco_d_reply", "other_address_and_echo", b"\x07" + frame(2, 0, PAN_ANSWER, 100) + frame(1, 0, QUERY_PAN) + pan)
write("pelco_d_reply", "sync_in_data", b"\x08" + frame(1, 0, PAN_ANSWER, 0x00FF) + frame(0xFF, 0, TILT_ANSWER, 0x23FF))
write("pelco_d_reply", "zoom_answer", b"\x09" + frame(1, 0, 0x5D, 0x1234) + pan)

# ---- pelco_d_request: what the head reads. Case byte: bits 0..3 chunking, bit 4 address 255,
# bit 5 left/down settings, bit 6 drive fault at 5 ms, bit 7 frozen feedback at 3 ms. ----
cycle = frame(1, 0, SET_PAN, 34000) + frame(1, 0, SET_TILT, 500) + frame(1, 0, QUERY_PAN)
write("pelco_d_request", "cycle", b"\x0f" + cycle + frame(1, 0, QUERY_TILT))
write("pelco_d_request", "cycles_split", b"\x02" + cycle * 3 + frame(1, 0, QUERY_TILT))
write("pelco_d_request", "queries_only", b"\x06" + frame(1, 0, QUERY_PAN) + frame(1, 0, QUERY_TILT))
write("pelco_d_request", "address_255", b"\x1f" + frame(255, 0, SET_PAN, 18000) + frame(255, 0, QUERY_PAN))
write("pelco_d_request", "other_address", b"\x0a" + frame(2, 0, SET_PAN, 9000) + frame(2, 0, QUERY_PAN) + frame(1, 0, QUERY_TILT))
write("pelco_d_request", "left_down_zeros", b"\x2c" + frame(1, 0, SET_PAN, 100) + frame(1, 0, SET_TILT, 35500) + frame(1, 0, QUERY_TILT))
write("pelco_d_request", "beyond_travel", b"\x0d" + frame(1, 0, SET_PAN, 18000) + frame(1, 0, SET_TILT, 27000) + frame(1, 0, QUERY_PAN))
write("pelco_d_request", "out_of_range_value", b"\x03" + frame(1, 0, SET_PAN, 36000) + frame(1, 0, SET_TILT, 0xFFFF) + frame(1, 0, QUERY_PAN))
write("pelco_d_request", "standard_commands", b"\x05" + frame(1, 0, 0x02, 0x3F00) + frame(1, 0, 0x00) + frame(1, 0x88, 0x00) + frame(1, 0, 0x07, 0x22))
write("pelco_d_request", "fault_then_move", b"\x41" + frame(1, 0, SET_PAN, 1000) * 8 + frame(1, 0, QUERY_PAN))
write("pelco_d_request", "frozen_feedback", b"\x81" + frame(1, 0, SET_PAN, 1000) * 4 + frame(1, 0, QUERY_PAN) * 2)
bad = bytearray(frame(1, 0, SET_PAN, 1000))
bad[4] ^= 0x10
write("pelco_d_request", "bad_sum", b"\x04" + bytes(bad) + frame(1, 0, QUERY_PAN))
write("pelco_d_request", "garbage_and_syncs", b"\x07" + b"\xff\xff\x00\x01" + cycle + b"\xff")
