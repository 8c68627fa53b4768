#!/usr/bin/python3
"""An independent Modbus TCP drive for the device conformance suite (Debian's python3-pymodbus).

It implements the register map `generic` (docs/reference/generic-register-map.md) from the spec, with its own drive
model, so the suite checks qservo's driver against something that is not qservo's simulator.
Run with Debian's /usr/bin/python3:

  pymodbus_drive.py --port PORT --axes N [--min-deg A,B,..] [--max-deg A,B,..]
                    [--max-vel-dps V] [--map-version V] [--report-axes N]
                    [--word-order high_first|low_first] [--no-fc23]

Binds 127.0.0.1 only (PORT 0 picks a free port) and prints `listening on 127.0.0.1:PORT`
once it accepts connections. Unit id 1.

The drive: a rate-limited follower (each axis moves towards its target at up to
--max-vel-dps), advanced lazily on every request from the monotonic clock.
  - enable (control bit0) needs a rising edge; clearing it switches off at once;
  - fault reset (bit1) rising edge clears a latched fault and leaves the drive disabled;
  - quick stop (bit2, level) holds position, status bit5;
  - a target beyond a travel limit while enabled latches fault 3 (status bit3);
  - the watchdog (register 64, ms, 0 = off) latches fault 1 (status bit2) when the heartbeat
    has not changed for longer than watchdog_ms since the later of its last change, the
    enable, and the last write of register 64 (arming starts a fresh window);
  - positions and velocities are reported as int32 millidegrees (per second), rounded.
--report-axes and --map-version make it lie about itself, for the map-check cases;
--no-fc23 removes function 23, so the drive answers it with exception 1 (illegal function).
"""
import argparse
import asyncio
import sys
import time

from pymodbus.datastore import ModbusServerContext, ModbusSlaveContext
from pymodbus.datastore.store import BaseModbusDataBlock
from pymodbus.server import StartAsyncTcpServer

# The generic map, version 1 (docs/reference/generic-register-map.md).
CONTROL, HEARTBEAT, TARGET_POS, TARGET_VEL = 0, 1, 2, 4
STATUS, FAULT_CODE, ECHO, AXIS_COUNT, ACTUAL_POS, ACTUAL_VEL = 32, 33, 34, 35, 36, 38
STRIDE, WATCHDOG, MAP_VERSION = 4, 64, 65
ENABLE, RESET, QUICK_STOP = 1, 2, 4
S_ENABLED, S_FAULT, S_WATCHDOG, S_LIMIT, S_MOVING, S_QUICK_STOP = 1, 2, 4, 8, 16, 32
F_NONE, F_WATCHDOG, F_LIMIT = 0, 1, 3
UNIT = 1


class Drive:
    """The drive's state, advanced to the monotonic clock on demand."""

    def __init__(self, args):
        self.n = args.axes
        self.lo = [v / 1000.0 for v in args.min_mdeg]
        self.hi = [v / 1000.0 for v in args.max_mdeg]
        self.vmax = args.max_vel_dps
        self.high_first = args.word_order == "high_first"
        self.map_version = args.map_version
        self.report_axes = args.report_axes if args.report_axes is not None else self.n
        self.pos = [0.0] * self.n  # [deg]
        self.vel = [0.0] * self.n  # [deg/s]
        self.target = [0.0] * self.n
        self.control = 0
        self.heartbeat = 0
        self.watchdog_ms = 200
        self.enabled = False
        self.quick_stop = False
        self.fault = F_NONE
        now = time.monotonic()
        self.t = now
        self.window_start = now  # later of heartbeat change, enable and watchdog write
        self.regs = {}  # written registers (host -> device) by address

    def advance(self):
        now = time.monotonic()
        dt = now - self.t
        self.t = now
        if self.enabled and self.fault == F_NONE and self.watchdog_ms > 0:
            if now - self.window_start > self.watchdog_ms / 1000.0:
                self.fault = F_WATCHDOG
        following = self.enabled and self.fault == F_NONE and not self.quick_stop
        for i in range(self.n):
            if following and dt > 0:
                step = max(-self.vmax * dt, min(self.vmax * dt, self.target[i] - self.pos[i]))
                self.pos[i] += step
                self.vel[i] = step / dt
            else:
                self.vel[i] = 0.0

    def int32(self, a):
        first, second = self.regs.get(a, 0), self.regs.get(a + 1, 0)
        hi, lo = (first, second) if self.high_first else (second, first)
        u = (hi << 16) | lo
        return u - (1 << 32) if u & 0x80000000 else u

    def words(self, v):
        u = int(v) & 0xFFFFFFFF
        hi, lo = u >> 16, u & 0xFFFF
        return [hi, lo] if self.high_first else [lo, hi]

    def write(self, address, values):
        self.advance()
        touched = range(address, address + len(values))
        for a, v in zip(touched, values):
            self.regs[a] = v
        if WATCHDOG in touched:
            self.watchdog_ms = self.regs[WATCHDOG]
            self.window_start = self.t
        if HEARTBEAT in touched and self.regs[HEARTBEAT] != self.heartbeat:
            self.heartbeat = self.regs[HEARTBEAT]
            self.window_start = self.t
        for i in range(self.n):
            if TARGET_POS + STRIDE * i in touched:
                self.target[i] = self.int32(TARGET_POS + STRIDE * i) / 1000.0
        if CONTROL in touched:
            self.apply_control(self.regs[CONTROL])
        if self.enabled and self.fault == F_NONE:
            for i in range(self.n):
                if not self.lo[i] <= self.target[i] <= self.hi[i]:
                    self.fault = F_LIMIT

    def apply_control(self, c):
        before, self.control = self.control, c
        if not c & ENABLE:
            self.enabled = False
        if c & RESET and not before & RESET and self.fault != F_NONE:
            self.fault = F_NONE
            self.enabled = False
        if c & ENABLE and not before & ENABLE and self.fault == F_NONE and not self.enabled:
            self.enabled = True
            self.window_start = self.t
            self.target = list(self.pos)  # no jump towards a stale target
            for i in range(self.n):  # unless this very write carries one
                if TARGET_POS + STRIDE * i in self.regs:
                    self.target[i] = self.int32(TARGET_POS + STRIDE * i) / 1000.0
        self.quick_stop = bool(c & QUICK_STOP) and self.enabled

    def status(self):
        s = 0
        operating = self.enabled and self.fault == F_NONE
        if operating:
            s |= S_ENABLED
        if self.quick_stop and operating:
            s |= S_QUICK_STOP
        if self.fault != F_NONE:
            s |= S_FAULT
        if self.fault == F_WATCHDOG:
            s |= S_WATCHDOG
        if self.fault == F_LIMIT:
            s |= S_LIMIT
        if any(abs(v) > 0.01 for v in self.vel) or (
                operating and not self.quick_stop and any(abs(t - p) > 0.001 for t, p in zip(self.target, self.pos))):
            s |= S_MOVING
        return s

    def read(self, address):
        if address == STATUS:
            return self.status()
        if address == FAULT_CODE:
            return self.fault
        if address == ECHO:
            return self.heartbeat
        if address == AXIS_COUNT:
            return self.report_axes
        if address == MAP_VERSION:
            return self.map_version
        if address == WATCHDOG:
            return self.watchdog_ms
        for i in range(self.n):
            for base, values in ((ACTUAL_POS, self.pos), (ACTUAL_VEL, self.vel)):
                a = base + STRIDE * i
                if a <= address <= a + 1:
                    return self.words(round(values[i] * 1000.0))[address - a]
        return self.regs.get(address, 0)

    def mapped(self, address, count):
        block_w = range(0, TARGET_VEL + STRIDE * (self.n - 1) + 2)
        block_r = range(STATUS, ACTUAL_VEL + STRIDE * (self.n - 1) + 2)
        return all(a in block_w or a in block_r or a in (WATCHDOG, MAP_VERSION)
                   for a in range(address, address + count))


class Block(BaseModbusDataBlock):
    """Holding (or input) registers backed by the drive."""

    def __init__(self, drive, writable):
        self.drive = drive
        self.writable = writable
        self.address = 0
        self.default_value = 0
        self.values = {}

    def validate(self, address, count=1):
        return count >= 1 and self.drive.mapped(address, count)

    def getValues(self, address, count=1):
        self.drive.advance()
        return [self.drive.read(a) for a in range(address, address + count)]

    def setValues(self, address, values):
        if self.writable:
            self.drive.write(address, list(values))


def mdeg_list(text, n, default):
    if text is None:
        return [default] * n
    values = [round(float(v) * 1000.0) for v in text.split(",")]
    if len(values) != n:
        raise SystemExit(f"expected {n} comma-separated values, got '{text}'")
    return values


async def run(args):
    drive = Drive(args)
    store = ModbusSlaveContext(hr=Block(drive, True), ir=Block(drive, False), zero_mode=True)
    context = ModbusServerContext(slaves={UNIT: store}, single=False)
    server = await StartAsyncTcpServer(context=context, address=("127.0.0.1", args.port), defer_start=True,
                                       allow_reuse_address=True)
    if args.no_fc23:
        # A drive without FC23: the decoder no longer knows function 23, so the server answers
        # it with exception 1 like any unknown function.
        getattr(server.decoder, "_ServerDecoder__lookup").pop(23, None)
    task = asyncio.create_task(server.serve_forever())
    await server.serving
    port = server.server.sockets[0].getsockname()[1]
    print(f"listening on 127.0.0.1:{port}", flush=True)
    await task


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--port", type=int, default=0)
    p.add_argument("--axes", type=int, required=True)
    p.add_argument("--min-deg")
    p.add_argument("--max-deg")
    p.add_argument("--max-vel-dps", type=float, default=360.0)
    p.add_argument("--map-version", type=int, default=1)
    p.add_argument("--report-axes", type=int)
    p.add_argument("--word-order", choices=["high_first", "low_first"], default="high_first")
    p.add_argument("--no-fc23", action="store_true")
    args = p.parse_args()
    if not 1 <= args.axes <= 7:
        raise SystemExit("--axes: 1..7 for the generic map")
    args.min_mdeg = mdeg_list(args.min_deg, args.axes, -180000)
    args.max_mdeg = mdeg_list(args.max_deg, args.axes, 180000)
    try:
        asyncio.run(run(args))
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
