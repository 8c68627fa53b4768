#!/usr/bin/python3
"""Arming the watchdog of qservo-sim from an independent master (Debian's python3-pymodbus).

Run with Debian's /usr/bin/python3. Usage: pymodbus_watchdog.py HOST PORT

A drive commissioned by hand: watchdog off, enable, a second with no heartbeat, then the host
arms the watchdog (200 ms). Arming must start a fresh window: the drive stays enabled, stays
enabled while heartbeats flow, and trips fault 1 only once they stop for longer than the
window. Changing watchdog_ms (to 300 ms) also starts a fresh window. Prints one line per
finding; exits 0 when every check passed, 1 otherwise.
"""
import sys
import time

sys.dont_write_bytecode = True  # the module next to this one: write no cache into the source tree
from pymodbus_common import (CONTROL, ENABLED, FAULT, HEARTBEAT, STATUS, UNIT, WATCHDOG, WATCHDOG_BIT, Findings,
                             connect_tcp, ok)


def status(client):
    r = ok(client.read_holding_registers(STATUS, 2, slave=UNIT), "FC03 status").registers
    return r[0], r[1]


def main():
    client = connect_tcp(sys.argv[1], sys.argv[2])
    if client is None:
        print("cannot connect")
        return 1
    findings = Findings()
    expect = findings.expect

    ok(client.write_register(WATCHDOG, 0, slave=UNIT), "FC06 watchdog_ms = 0")
    ok(client.write_register(CONTROL, 1, slave=UNIT), "FC06 enable")
    time.sleep(1.0)  # no heartbeat for a second: harmless while the watchdog is off
    ok(client.write_register(WATCHDOG, 200, slave=UNIT), "FC06 watchdog_ms = 200")
    s, f = status(client)
    expect(s & (FAULT | WATCHDOG_BIT) == 0 and s & ENABLED, f"enabled right after arming (status 0x{s:04x}, fault {f})")

    heartbeat = 0
    end = time.monotonic() + 0.5
    while time.monotonic() < end:
        heartbeat += 1
        ok(client.write_register(HEARTBEAT, heartbeat, slave=UNIT), "FC06 heartbeat")
        time.sleep(0.02)
    s, f = status(client)
    expect(s & (FAULT | WATCHDOG_BIT) == 0 and s & ENABLED, f"enabled while heartbeats flow (status 0x{s:04x})")

    # Changing the window (heartbeats stopped just now) starts a fresh one as well.
    ok(client.write_register(WATCHDOG, 300, slave=UNIT), "FC06 watchdog_ms = 300")
    s, f = status(client)
    expect(s & (FAULT | WATCHDOG_BIT) == 0, f"no trip right after changing the window (status 0x{s:04x})")

    deadline = time.monotonic() + 5.0  # generous: the machine stalls; the trip itself is certain
    while time.monotonic() < deadline:
        s, f = status(client)
        if s & WATCHDOG_BIT:
            break
        time.sleep(0.02)
    expect(s & (FAULT | WATCHDOG_BIT) == FAULT | WATCHDOG_BIT and f == 1,
           f"trips fault 1 once heartbeats stop (status 0x{s:04x}, fault {f})")
    return findings.finish(client)


if __name__ == "__main__":
    sys.exit(main())
