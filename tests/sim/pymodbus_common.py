"""What the pymodbus peers of qservo-sim share (Debian's python3-pymodbus).

The import, which names the Debian packages to install instead of ending in a traceback; the
generic map's registers and status bits (docs/reference/generic-register-map.md, map `generic` version 1); connecting;
requests that must succeed; and the findings a peer prints, one line each, with its verdict.
The peers run as /usr/bin/python3 tests/sim/PEER.py, so this file is found next to them.
"""
import os
import sys

try:
    from pymodbus.client import ModbusSerialClient, ModbusTcpClient
    from pymodbus.framer.rtu_framer import ModbusRtuFramer
except ImportError as missing:  # name the Debian packages, not a traceback
    peer = os.path.splitext(os.path.basename(sys.argv[0]))[0]
    sys.exit(f"{peer}: cannot import {missing.name}: install the Debian packages python3-pymodbus, "
             "python3-serial and python3-serial-asyncio (bash .ci/deps does)")

UNIT = 1
# Registers of the generic map (axis 0; axis i adds 4 i).
CONTROL, HEARTBEAT, TARGETS = 0, 1, 2
STATUS, FAULT_CODE, ACTUAL = 32, 33, 36
WATCHDOG = 64
# Status bits.
ENABLED, FAULT, WATCHDOG_BIT, MOVING = 1 << 0, 1 << 1, 1 << 2, 1 << 4


def connect_tcp(host, port):
    """A connected Modbus TCP client, or None."""
    client = ModbusTcpClient(host, port=int(port), timeout=2)
    return client if client.connect() else None


def connect_rtu(device, baud):
    """A connected Modbus RTU client at 8N1, or None."""
    client = ModbusSerialClient(device, framer=ModbusRtuFramer, baudrate=int(baud), bytesize=8, parity="N",
                                stopbits=1, timeout=2)
    return client if client.connect() else None


def ok(result, what):
    """The result of a request that must succeed; raises naming the request otherwise."""
    if result is None or result.isError():
        raise RuntimeError(f"{what} failed: {result}")
    return result


class Findings:
    """Prints one line per finding and counts the failed checks."""

    def __init__(self):
        self.failures = 0

    def fail(self, what):
        print("FAIL: " + what)
        self.failures += 1

    def expect(self, cond, what):
        if cond:
            print("ok: " + what)
        else:
            self.fail(what)

    def finish(self, client):
        """Disables the drive, closes the client, prints the verdict; the exit code."""
        ok(client.write_register(CONTROL, 0, slave=UNIT), "FC06 disable")
        client.close()
        print("PASS" if self.failures == 0 else f"{self.failures} check(s) failed")
        return 0 if self.failures == 0 else 1
