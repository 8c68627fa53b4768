#!/usr/bin/python3
"""Checks pymodbus_cia402_drive.py by hand-written requests (Debian's python3-pymodbus).

  /usr/bin/python3 tests/drivers/pymodbus_cia402_selfcheck.py

Starts the drive twice (three units with a fault on unit 3 at 3 s; then two units with a
moved object map, low word first and a not-ready time) and checks, one line per finding:
each unit's state machine walks shutdown, switch on, enable operation on its own; targets
move the position at the rate limit only in operation enabled with mode 8; read-only objects
refuse writes on FC06, FC16 and FC23; FC23 reaches each unit (`unit=`, its quirk); quick stop,
the injected fault and its reset; an unknown unit gets no reply; SIGTERM exits cleanly; the
request log holds every unit's controlword writes in order. Exit 0 when all pass. About 5 s.
"""
import os
import re
import signal
import subprocess
import sys
import tempfile
import time

from pymodbus.client import ModbusTcpClient

DRIVE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "pymodbus_cia402_drive.py")
CPD = 364.0888889
CW, SW, EC, MODE, DISP, POS, VEL, TGT = 24640, 24641, 24639, 24672, 24673, 24676, 24684, 24698
failures = 0


def expect(cond, what):
    global failures
    print(("ok: " if cond else "FAIL: ") + what)
    failures += 0 if cond else 1


def start(*extra):
    p = subprocess.Popen(["/usr/bin/python3", DRIVE, "--port", "0", *extra], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    line = p.stdout.readline()
    m = re.search(r"127\.0\.0\.1:(\d+)", line)
    if not m:
        sys.exit(f"the drive did not start: {line!r} {p.stderr.read()!r}")
    c = ModbusTcpClient("127.0.0.1", port=int(m.group(1)), timeout=1)
    if not c.connect():
        sys.exit("cannot connect")
    return p, c


def stop(p, c):
    c.close()
    p.send_signal(signal.SIGTERM)
    rc = p.wait(5)
    err = p.stderr.read()
    expect(rc == 0 and err == "", f"SIGTERM: exit {rc}, stderr {err!r}")


class Unit:
    def __init__(self, c, u, high_first=True, sw=SW, pos=POS, vel=VEL):
        self.c, self.u, self.high_first, self.sw_a, self.pos_a, self.vel_a = c, u, high_first, sw, pos, vel

    def rd(self, a, n=1):
        r = self.c.read_holding_registers(a, n, slave=self.u)
        if r.isError():
            raise RuntimeError(f"FC03 unit {self.u} at {a}: {r}")
        return r.registers

    def i32(self, a):
        first, second = self.rd(a, 2)
        hi, lo = (first, second) if self.high_first else (second, first)
        v = (hi << 16) | lo
        return v - (1 << 32) if v & 0x80000000 else v

    def w32(self, v):
        v &= 0xFFFFFFFF
        return [v >> 16, v & 0xFFFF] if self.high_first else [v & 0xFFFF, v >> 16]

    def sw(self):
        return self.rd(self.sw_a)[0]

    def pos(self):
        return self.i32(self.pos_a)

    def vel(self):
        return self.i32(self.vel_a)

    def cw(self, v):
        r = self.c.write_register(CW, v, slave=self.u)
        if r.isError():
            raise RuntimeError(f"FC06 controlword unit {self.u}: {r}")

    def target(self, counts):
        r = self.c.write_registers(TGT, self.w32(counts), slave=self.u)
        if r.isError():
            raise RuntimeError(f"FC16 target unit {self.u}: {r}")

    def enable(self):
        """The host's enable: mode 8 read back, target := actual, then 0x06, 0x07, 0x0F confirmed."""
        self.c.write_register(MODE, 8, slave=self.u)
        expect(self.rd(DISP)[0] == 8, f"unit {self.u}: mode display 8")
        self.target(self.pos())
        for v, mask, want in ((0x06, 0x6F, 0x21), (0x07, 0x6F, 0x23), (0x0F, 0x6F, 0x27)):
            self.cw(v)
            s = self.sw()
            expect(s & mask == want, f"unit {self.u}: controlword 0x{v:02X} -> statusword 0x{s:04X}")


def main_gateway(log):
    p, c = start("--units", "1,2,3", "--fault-unit", "3", "--fault-at", "3", "--log", log, "--start-deg", "10,-20,30")
    u1, u2, u3 = (Unit(c, u) for u in (1, 2, 3))
    for u, deg in ((u1, 10), (u2, -20), (u3, 30)):
        s = u.sw()
        expect(s & 0x4F == 0x40 and s & 0x10, f"unit {u.u}: switch on disabled, voltage enabled (0x{s:04X})")
        expect(u.pos() == round(deg * CPD), f"unit {u.u}: starts at {deg} deg")
    u2.cw(0x07)
    expect(u2.sw() & 0x4F == 0x40, "switch on from switch on disabled is ignored")
    u1.enable()
    expect(u2.sw() & 0x4F == 0x40 and u2.rd(DISP)[0] == 0, "unit 2 untouched by unit 1's enable")
    s = u1.sw()
    expect(s & 0x0400 and not s & 0x1000, f"enabled: bit 10 set, bit 12 clear until a target is written (0x{s:04X})")
    u1.target(u1.pos())
    expect(u1.sw() & 0x1000, "bit 12 (drive follows the target) once one is written")

    p0 = u1.pos()
    goal = p0 + round(36 * CPD)  # 50 ms at 720 deg/s
    u1.target(goal)
    time.sleep(0.025)
    v, mid = u1.vel(), u1.pos()
    expect(abs(v - 720 * CPD) < 0.02 * 720 * CPD, f"velocity actual {v} counts/s at the rate limit")
    expect(p0 < mid < goal and not u1.sw() & 0x0400, f"moving ({mid}), bit 10 clear")
    time.sleep(0.06)
    expect(u1.pos() == goal and u1.vel() == 0 and u1.sw() & 0x0400, "at the target, at rest, bit 10 set")
    c.write_register(MODE, 1, slave=1)
    u1.target(goal + 1000)
    time.sleep(0.02)
    expect(u1.pos() == goal, "mode 1: the axis holds")
    c.write_register(MODE, 8, slave=1)
    time.sleep(0.02)
    expect(u1.pos() == goal + 1000, "mode 8 again: it follows")

    r = c.write_register(SW, 5, slave=1)
    expect(r.isError() and r.exception_code == 2, f"FC06 to the statusword: {r}")
    r = c.write_registers(POS - 1, [0, 0, 0], slave=1)
    expect(r.isError() and r.exception_code == 2, f"FC16 over position actual: {r}")
    r = c.readwrite_registers(read_address=SW, read_count=1, write_address=POS, write_registers=[0, 0], unit=1)
    expect(r.isError() and r.exception_code == 2, f"FC23 writing position actual: {r}")
    expect(u1.pos() == goal + 1000, "the refused writes changed nothing")
    expect(u1.rd(24650, 3) == [0, 0, 0] and not c.write_register(24650, 7, slave=1).isError(),
           "registers between objects read 0 and take writes")
    r = c.readwrite_registers(read_address=SW, read_count=VEL + 2 - SW, write_address=TGT, write_registers=u1.w32(goal),
                              unit=1)
    expect(not r.isError() and len(r.registers) == 45 and r.registers[0] & 0x6F == 0x27, "FC23 process image, unit 1")
    r = c.readwrite_registers(read_address=SW, read_count=1, write_address=TGT, write_registers=[0, 0], unit=2)
    expect(not r.isError() and r.registers[0] & 0x4F == 0x40, "FC23 with unit=2 reaches unit 2")

    u1.target(goal + round(90 * CPD))
    time.sleep(0.03)
    u1.cw(0x02)
    s = u1.sw()
    expect(s & 0x6F == 0x07 and not s & 0x20, f"quick stop active, bit 5 clear (0x{s:04X})")
    time.sleep(0.35)
    s = u1.sw()
    expect(s & 0x4F == 0x40 and s & 0x20 and u1.vel() == 0, f"quick stop ramped to rest, switch on disabled (0x{s:04X})")

    u2.enable()
    u3.enable()
    u3.target(u3.pos() - round(3000 * CPD))  # still moving at 3 s
    deadline = time.monotonic() + 4
    while not u3.sw() & 0x08 and time.monotonic() < deadline:
        time.sleep(0.005)
    s = u3.sw()
    expect(s & 0x4F == 0x0F and u3.rd(EC)[0] == 0x2310, f"unit 3: fault reaction active, error code 0x2310 (0x{s:04X})")
    time.sleep(0.4)
    expect(u3.sw() & 0x4F == 0x08 and u3.vel() == 0, "unit 3: fault, at rest")
    expect(u2.sw() & 0x6F == 0x27, "unit 2 still operation enabled")
    u3.cw(0x0F)
    expect(u3.sw() & 0x4F == 0x08, "enable operation ignored in fault")
    u3.cw(0x00)
    u3.cw(0x80)
    expect(u3.sw() & 0x4F == 0x40 and u3.rd(EC)[0] == 0, "fault reset (bit 7 rising): switch on disabled, error code 0")
    u3.cw(0x86)
    expect(u3.sw() & 0x4F == 0x40, "bit 7 held high: shutdown not decoded")
    u3.cw(0x06)
    u3.cw(0x0F)
    expect(u3.sw() & 0x6F == 0x27, "ready to switch on + 0x0F: transitions 3 + 4")
    u2.cw(0x07)
    expect(u2.sw() & 0x6F == 0x23, "transition 5 (disable operation)")
    u2.cw(0x0F)
    u2.cw(0x06)
    expect(u2.sw() & 0x6F == 0x21, "transition 8 (shutdown)")
    u2.cw(0x00)
    expect(u2.sw() & 0x4F == 0x40, "transition 7 (disable voltage)")
    r = c.read_holding_registers(SW, 1, slave=9)
    expect(r.isError(), f"unit 9 is not served: {type(r).__name__}")
    stop(p, c)

    text = open(log, encoding="utf-8").read()
    seq = {u: [int(v, 16) for v in re.findall(rf"unit={u} controlword=0x([0-9A-F]{{4}})", text)] for u in (1, 2, 3)}
    expect(seq[1][:3] == [0x06, 0x07, 0x0F], f"log: unit 1 enabled in order {seq[1][:3]}")
    expect(seq[2][1:4] == [0x06, 0x07, 0x0F], f"log: unit 2 enabled in order {seq[2][1:4]}")
    expect("unit=3 event=fault error_code=0x2310" in text, "log: unit 3's fault")


def main_moved_map():
    objects = '{"statusword": 100, "position_actual": 101, "velocity_actual": 103, "interpolation_period": null}'
    p, c = start("--units", "5,7", "--objects", objects, "--word-order", "low_first", "--not-ready-s", "0.5")
    u5 = Unit(c, 5, high_first=False, sw=100, pos=101, vel=103)
    s = u5.sw()
    expect(s & 0x4F == 0x00, f"not ready to switch on at first (0x{s:04X})")
    u5.cw(0x06)
    expect(u5.sw() & 0x4F == 0x00, "shutdown ignored while not ready")
    time.sleep(0.55)
    expect(u5.sw() & 0x4F == 0x40, "then switch on disabled by itself")
    u5.enable()
    u5.target(-1000)
    time.sleep(0.05)
    expect(u5.pos() == -1000 and u5.rd(101, 2) == [0xFC18, 0xFFFF], "low word first: -1000 as FC18 FFFF")
    expect(u5.rd(SW)[0] == 0, "the default statusword address is a gap now")
    stop(p, c)


def main():
    with tempfile.TemporaryDirectory() as d:
        main_gateway(os.path.join(d, "requests.log"))
    main_moved_map()
    print("PASS" if failures == 0 else f"{failures} check(s) failed")
    return 0 if failures == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
