#!/usr/bin/python3
"""An independent Modbus master (Debian's python3-pymodbus) driving qservo-sim.

Run with Debian's /usr/bin/python3. Usage:
  pymodbus_peer.py tcp HOST PORT AXES
  pymodbus_peer.py rtu DEVICE BAUD AXES

Turns the watchdog off, writes one target per axis (FC16), enables (FC06), then polls
status and positions with FC03, FC04 and FC23 until the axes settle, and checks an exception
reply. Prints one line per finding; exits 0 when every check passed, 1 otherwise.
"""
import sys
import time

sys.dont_write_bytecode = True  # the module next to this one: write no cache into the source tree
from pymodbus_common import (ACTUAL, CONTROL, ENABLED, FAULT, MOVING, STATUS, TARGETS, UNIT, WATCHDOG, Findings,
                             connect_rtu, connect_tcp, ok)


def words(v):
    """int32 -> two registers, high word first (the generic map)."""
    u = v & 0xFFFFFFFF
    return [u >> 16, u & 0xFFFF]


def int32(hi, lo):
    u = (hi << 16) | lo
    return u - (1 << 32) if u & 0x80000000 else u


def main():
    kind, where, arg, axes = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
    client = connect_tcp(where, arg) if kind == "tcp" else connect_rtu(where, arg)
    if client is None:
        print("cannot connect")
        return 1
    targets = [12345 * (i + 1) * (-1) ** i for i in range(axes)]  # mdeg: 12.345°, -24.69°, 37.035°
    ok(client.write_register(WATCHDOG, 0, slave=UNIT), "FC06 watchdog_ms")
    block = []
    for t in targets:
        block += words(t) + words(0)
    ok(client.write_registers(TARGETS, block, slave=UNIT), "FC16 targets")
    ok(client.write_register(CONTROL, 1, slave=UNIT), "FC06 control")

    deadline = time.monotonic() + 10.0
    status = 0
    while time.monotonic() < deadline:
        r = ok(client.read_holding_registers(STATUS, 4, slave=UNIT), "FC03 status")
        status = r.registers[0]
        if status & ENABLED and not status & MOVING:
            break
        time.sleep(0.05)
    findings = Findings()
    print(f"status 0x{status:04x} fault {r.registers[1]} axes {r.registers[3]}")
    if not status & ENABLED or status & FAULT or r.registers[3] != axes:
        findings.fail("not enabled, faulted or wrong axis count")

    fc03 = ok(client.read_holding_registers(ACTUAL, 4 * axes, slave=UNIT), "FC03 positions").registers
    fc04 = ok(client.read_input_registers(ACTUAL, 4 * axes, slave=UNIT), "FC04 positions").registers
    fc23 = ok(client.readwrite_registers(read_address=STATUS, read_count=4 + 4 * axes, write_address=CONTROL,
                                         write_registers=[1, 77], unit=UNIT), "FC23").registers
    for i, t in enumerate(targets):
        p03 = int32(fc03[4 * i], fc03[4 * i + 1])
        p04 = int32(fc04[4 * i], fc04[4 * i + 1])
        p23 = int32(fc23[4 + 4 * i], fc23[5 + 4 * i])
        print(f"axis {i}: target {t} mdeg, FC03 {p03}, FC04 {p04}, FC23 {p23}")
        if max(abs(p03 - t), abs(p04 - t), abs(p23 - t)) > 10:
            findings.fail(f"axis {i} is not within 0.01 deg of its target")
    if fc23[2] != 77:
        findings.fail(f"FC23 echoed heartbeat {fc23[2]}, expected the 77 it carried")

    bad = client.read_holding_registers(20, 2, slave=UNIT)  # between the blocks: not a register
    if not bad.isError() or getattr(bad, "exception_code", None) != 2:
        findings.fail(f"reading an unmapped register gave {bad}, expected exception 2")
    else:
        print("unmapped read: exception 2")
    return findings.finish(client)


if __name__ == "__main__":
    sys.exit(main())
