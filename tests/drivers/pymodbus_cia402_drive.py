#!/usr/bin/python3
"""Independent CiA 402 servo drives behind one Modbus TCP endpoint (Debian's python3-pymodbus).

A gateway with one single-axis drive per unit id, written from the CiA 402 profile
(IEC 61800-7-201) and docs/devices/cia402.md, not from qservo's code,
so the driver is checked against something qservo's simulator did not shape. Run it with
Debian's /usr/bin/python3:

  pymodbus_cia402_drive.py --port PORT --units 1,2,3 [--counts-per-deg C] [--max-vel-dps V]
                           [--objects JSON] [--word-order high_first|low_first]
                           [--start-deg A,B,..] [--not-ready-s S]
                           [--fault-unit U --fault-at S [--fault-code 0x2310]]
                           [--log FILE] [--no-fc23]

It binds 127.0.0.1 only (PORT 0 picks a free port) and prints `listening on 127.0.0.1:PORT`
once it accepts connections. A unit id not in --units gets no reply, as from a gateway whose
drive is missing; the client times out.

Each drive maps its whole dictionary onto holding registers (FC03/06/16/23; FC04 reads the
same): every object at its index by default (controlword 0x6040 = 24640 ...), moved by
--objects, a JSON object with the names of qservo's cia402::ObjectMap, e.g.
'{"velocity_offset": 24700}' or '{"interpolation_period": null}' to leave one out. Int32
objects take two registers, high word first unless --word-order low_first. Registers between
objects read 0 and take writes (objects the model ignores). A write that touches a read-only
object (statusword, error_code, modes display, position and velocity actual) is refused as a
whole with exception 2, illegal data address, on FC06, FC16 and FC23 alike.

The state machine (power drive system FSA), advanced on each controlword write; commands from
bits 7, 3..0: shutdown x110, switch on 0111, switch on + enable operation 1111 (transitions 3
then 4), disable voltage xx0x, quick stop x01x, disable operation 0111, enable operation 1111,
fault reset a rising edge of bit 7 (while bit 7 stays high no other command is decoded):
  not ready to switch on --1 (after --not-ready-s)--> switch on disabled
  switch on disabled --2 shutdown--> ready to switch on --3 switch on--> switched on
  switched on --4 enable operation--> operation enabled; back: 5 disable operation,
  6 and 8 shutdown, 7 9 10 and 12 disable voltage, 7 and 10 quick stop;
  operation enabled --11 quick stop--> quick stop active, which ramps to rest and then
  goes to switch on disabled by itself (quick stop option code 2; no transition 16);
  any state --13 fault--> fault reaction active: ramps to rest --14--> fault;
  fault --15 fault reset--> switch on disabled, error_code 0.
Commands a state has no transition for are ignored (a real drive does the same).
Statusword: the state's pattern (masks 0x4F/0x6F), bit 4 voltage enabled (the simulated bus
is always powered), bit 5 quick stop = 1 unless quick stop is active, bit 9 remote, bit 10
target reached (operation enabled: |target - actual| within the window; else at rest), bit 12
in operation enabled with mode 8 once the drive follows the target.

Motion: modes_of_operation is mirrored by its display at once. Only in operation enabled
with display 8 (cyclic synchronous position) does the axis follow target_position, at up to
--max-vel-dps (a rate limit, no lag otherwise); elsewhere it holds. On transition 4 the drive
keeps its position and follows target_position from the first write of it after the enable
(the host sets target := actual first; a stale target at the enable is logged). Quick stop
and the fault reaction ramp down at --decel-dps2. velocity_offset and interpolation_period are
stored only. Position and velocity actual are int32 counts and counts/s (the velocity is the
position's change over the last 10 ms). The model runs in 1 ms steps, caught up lazily from
the monotonic clock on each request, so a quiet gateway costs nothing.

--fault-unit U --fault-at S: S seconds after start, unit U enters fault reaction active with
error_code --fault-code (default 0x2310, continuous over-current), once.
--log FILE: one line per controlword write, `T unit=U controlword=0xVVVV FROM->TO` (T seconds
since start, when the write arrived), and `T unit=U event=...` lines (T the model's 1 ms step)
for the enable (with `stale_target` when the target was not the actual position), the
injected fault and the automatic transitions; flushed per line. An event line is written when
its unit is next asked (the model is lazy), so across units the file is ordered by the
controlword lines, not by the events' times.
--no-fc23 removes function 23 (answered with exception 1, illegal function).
tests/drivers/pymodbus_cia402_selfcheck.py checks all of this by hand-written requests.
"""
import argparse
import asyncio
import collections
import json
import logging
import signal
import sys
import time

try:
    from pymodbus.datastore import ModbusServerContext
    from pymodbus.pdu import ModbusExceptions
    from pymodbus.register_read_message import ReadWriteMultipleRegistersRequest
    from pymodbus.server import StartAsyncTcpServer
except ImportError as missing:  # name the Debian packages, not a traceback
    sys.exit(f"pymodbus_cia402_drive: cannot import {missing.name}: install the Debian packages python3-pymodbus, "
             "python3-serial and python3-serial-asyncio (bash .ci/deps does)")

# Objects: name -> (default address = the object's index, registers, writable, required).
OBJECTS = {
    "controlword": (0x6040, 1, True, True),
    "statusword": (0x6041, 1, False, True),
    "error_code": (0x603F, 1, False, True),
    "modes_of_operation": (0x6060, 1, True, True),
    "modes_of_operation_display": (0x6061, 1, False, True),
    "position_actual": (0x6064, 2, False, True),
    "velocity_actual": (0x606C, 2, False, False),
    "target_position": (0x607A, 2, True, True),
    "velocity_offset": (0x60B1, 2, True, False),
    "interpolation_period": (0x60C2, 1, True, False),  # 0x60C2:1, the period's value
}

# States of the power drive system FSA, each with its statusword pattern (bits 6, 5, 3..0).
NOT_READY = "not_ready_to_switch_on"
SWITCH_ON_DISABLED = "switch_on_disabled"
READY = "ready_to_switch_on"
SWITCHED_ON = "switched_on"
OPERATION_ENABLED = "operation_enabled"
QUICK_STOP_ACTIVE = "quick_stop_active"
FAULT_REACTION = "fault_reaction_active"
FAULT = "fault"
PATTERN = {
    NOT_READY: 0x0000,           # x0xx 0000 under 0x4F
    SWITCH_ON_DISABLED: 0x0040,  # x1xx 0000 under 0x4F
    READY: 0x0021,               # x01x 0001 under 0x6F
    SWITCHED_ON: 0x0023,         # x01x 0011
    OPERATION_ENABLED: 0x0027,   # x01x 0111
    QUICK_STOP_ACTIVE: 0x0007,   # x00x 0111
    FAULT_REACTION: 0x000F,      # x0xx 1111 under 0x4F
    FAULT: 0x0008,               # x0xx 1000 under 0x4F
}
SW_VOLTAGE_ENABLED, SW_QUICK_STOP, SW_REMOTE, SW_TARGET_REACHED, SW_FOLLOWING = 1 << 4, 1 << 5, 1 << 9, 1 << 10, 1 << 12
CW_FAULT_RESET = 1 << 7

# Controlword commands (bits 7, 3..0).
SHUTDOWN, SWITCH_ON, ENABLE_OPERATION, DISABLE_VOLTAGE, QUICK_STOP = "shutdown", "switch_on", "enable", "disable_voltage", "quick_stop"

# (state, command) -> next state; a pair that is absent is ignored. Switch on in ready to
# switch on with bit 3 set is "switch on + enable operation", transitions 3 + 4.
TRANSITIONS = {
    (SWITCH_ON_DISABLED, SHUTDOWN): READY,                # 2
    (READY, SWITCH_ON): SWITCHED_ON,                      # 3
    (READY, ENABLE_OPERATION): OPERATION_ENABLED,         # 3 + 4
    (READY, DISABLE_VOLTAGE): SWITCH_ON_DISABLED,         # 7
    (READY, QUICK_STOP): SWITCH_ON_DISABLED,              # 7
    (SWITCHED_ON, ENABLE_OPERATION): OPERATION_ENABLED,   # 4
    (SWITCHED_ON, SHUTDOWN): READY,                       # 6
    (SWITCHED_ON, DISABLE_VOLTAGE): SWITCH_ON_DISABLED,   # 10
    (SWITCHED_ON, QUICK_STOP): SWITCH_ON_DISABLED,        # 10
    (OPERATION_ENABLED, SWITCH_ON): SWITCHED_ON,          # 5 (disable operation)
    (OPERATION_ENABLED, SHUTDOWN): READY,                 # 8
    (OPERATION_ENABLED, DISABLE_VOLTAGE): SWITCH_ON_DISABLED,  # 9
    (OPERATION_ENABLED, QUICK_STOP): QUICK_STOP_ACTIVE,   # 11
    (QUICK_STOP_ACTIVE, DISABLE_VOLTAGE): SWITCH_ON_DISABLED,  # 12
}

CSP = 8
STEP_S = 0.001        # the model's time step [s]
VEL_WINDOW = 10       # steps over which velocity actual is measured (10 ms)
AT_REST_CPS = 1e-6    # below this a ramp has ended [counts/s]


def command(cw):
    """The command coded in controlword bits 7, 3..0, or None (bit 7 high: only its edge counts)."""
    if cw & CW_FAULT_RESET:
        return None
    if not cw & 0x2:
        return DISABLE_VOLTAGE  # 0xxx xx0x
    if not cw & 0x4:
        return QUICK_STOP       # 0xxx x01x
    if not cw & 0x1:
        return SHUTDOWN         # 0xxx x110
    return ENABLE_OPERATION if cw & 0x8 else SWITCH_ON  # 0xxx 1111 / 0xxx 0111


class Log:
    """The request log: one flushed line per entry, times from the common start."""

    def __init__(self, path, t0):
        self.file = open(path, "w", encoding="utf-8") if path else None
        self.t0 = t0

    def line(self, t, unit, text):
        if self.file:
            self.file.write(f"{t - self.t0:.6f} unit={unit} {text}\n")
            self.file.flush()


class Drive:
    """One single-axis drive: its dictionary, state machine and axis, advanced in 1 ms steps."""

    def __init__(self, unit, objects, args, t0, log, start_counts):
        self.unit = unit
        self.objects = objects  # name -> address
        self.high_first = args.word_order == "high_first"
        self.vmax = abs(args.max_vel_dps * args.counts_per_deg)  # [counts/s]
        self.decel = abs(args.decel_dps2 * args.counts_per_deg)  # [counts/s^2]
        self.window = max(1.0, abs(args.target_window_deg * args.counts_per_deg))  # [counts]
        self.log = log
        self.t = t0  # the model's time, a whole number of steps after t0
        self.ready_at = t0 + args.not_ready_s
        self.fault_at = t0 + args.fault_at if args.fault_unit == unit else None
        self.fault_code = args.fault_code
        self.state = NOT_READY if args.not_ready_s > 0 else SWITCH_ON_DISABLED
        self.error_code = 0
        self.regs = {}  # written registers by address
        self.controlword = 0
        self.display = 0
        self.pos = float(start_counts)  # [counts]
        self.ramp_vel = 0.0  # [counts/s] during quick stop and fault reaction
        self.following = False  # operation enabled and target written since the enable
        self.history = collections.deque([self.pos] * (VEL_WINDOW + 1), maxlen=VEL_WINDOW + 1)
        # Registers by address: which object (name, word) each belongs to.
        self.owner = {}
        for name, a in objects.items():
            for k in range(OBJECTS[name][1]):
                self.owner[a + k] = (name, k)

    # ---- the dictionary ----
    def int32(self, name):
        a = self.objects[name]
        first, second = self.regs.get(a, 0), self.regs.get(a + 1, 0)
        hi, lo = (first, second) if self.high_first else (second, first)
        u = (hi << 16) | lo
        return u - (1 << 32) if u & 0x80000000 else u

    def words(self, v):
        u = int(v) & 0xFFFFFFFF
        hi, lo = u >> 16, u & 0xFFFF
        return (hi, lo) if self.high_first else (lo, hi)

    def writable(self, address, count):
        return all(a not in self.owner or OBJECTS[self.owner[a][0]][2] for a in range(address, address + count))

    def velocity(self):
        return (self.history[-1] - self.history[0]) / (VEL_WINDOW * STEP_S)

    def read(self, address):
        name, k = self.owner.get(address, (None, 0))
        if name == "statusword":
            return self.statusword()
        if name == "error_code":
            return self.error_code
        if name == "modes_of_operation_display":
            return self.display
        if name == "position_actual":
            return self.words(round(self.pos))[k]
        if name == "velocity_actual":
            return self.words(round(self.velocity()))[k]
        return self.regs.get(address, 0) if name else 0

    def write(self, address, values):
        self.advance()
        touched = {self.owner[a][0] for a in range(address, address + len(values)) if a in self.owner}
        for a, v in zip(range(address, address + len(values)), values):
            if a in self.owner:
                self.regs[a] = v
        if "modes_of_operation" in touched:
            self.display = self.regs[self.objects["modes_of_operation"]]
        if "controlword" in touched:
            self.on_controlword(self.regs[self.objects["controlword"]])
        if "target_position" in touched and self.state == OPERATION_ENABLED:
            self.following = True  # also when this very write enables

    # ---- the state machine ----
    def on_controlword(self, cw):
        before, edge = self.state, cw & CW_FAULT_RESET and not self.controlword & CW_FAULT_RESET
        self.controlword = cw
        if edge and self.state == FAULT:
            self.error_code = 0
            self.enter(SWITCH_ON_DISABLED)  # 15
        else:
            to = TRANSITIONS.get((self.state, command(cw)))
            if to:
                self.enter(to)
        self.log.line(time.monotonic(), self.unit, f"controlword=0x{cw:04X} {before}->{self.state}")

    def enter(self, to):
        if to == OPERATION_ENABLED and self.state != OPERATION_ENABLED:
            self.following = False  # keep the position until the host writes a target
            target = self.int32("target_position")
            note = "" if abs(target - self.pos) <= self.window else " stale_target"
            self.log.line(self.t, self.unit, f"event=enable actual={round(self.pos)} target={target}{note}")
        if to in (QUICK_STOP_ACTIVE, FAULT_REACTION):
            self.ramp_vel = self.velocity()
        self.state = to

    def statusword(self):
        s = PATTERN[self.state] | SW_REMOTE | SW_VOLTAGE_ENABLED
        if self.state not in (QUICK_STOP_ACTIVE, NOT_READY):
            s |= SW_QUICK_STOP
        follows = self.state == OPERATION_ENABLED and self.display == CSP and self.following
        if follows:
            s |= SW_FOLLOWING
            if abs(self.int32("target_position") - self.pos) <= self.window:
                s |= SW_TARGET_REACHED
        elif self.state not in (QUICK_STOP_ACTIVE, FAULT_REACTION) or abs(self.ramp_vel) < AT_REST_CPS:
            s |= SW_TARGET_REACHED
        return s

    # ---- the axis ----
    def step(self):
        """One time step of STEP_S ending at self.t."""
        if self.state == NOT_READY and self.t >= self.ready_at:
            self.state = SWITCH_ON_DISABLED  # 1
            self.log.line(self.t, self.unit, f"event=ready {NOT_READY}->{SWITCH_ON_DISABLED}")
        if self.fault_at is not None and self.t >= self.fault_at:
            self.fault_at = None
            self.error_code = self.fault_code
            before = self.state
            self.enter(FAULT_REACTION)  # 13
            self.log.line(self.t, self.unit, f"event=fault error_code=0x{self.fault_code:04X} {before}->{self.state}")
        if self.state == OPERATION_ENABLED and self.display == CSP and self.following:
            err = self.int32("target_position") - self.pos
            self.pos += max(-self.vmax * STEP_S, min(self.vmax * STEP_S, err))
        elif self.state in (QUICK_STOP_ACTIVE, FAULT_REACTION):
            dv = self.decel * STEP_S
            v = self.ramp_vel
            v = v - dv if v > dv else v + dv if v < -dv else 0.0
            self.pos += 0.5 * (self.ramp_vel + v) * STEP_S
            self.ramp_vel = v
            if v == 0.0:
                before = self.state
                self.state = SWITCH_ON_DISABLED if self.state == QUICK_STOP_ACTIVE else FAULT  # 12 / 14
                self.log.line(self.t, self.unit, f"event=at_rest {before}->{self.state}")
        self.history.append(self.pos)

    def at_rest(self):
        """Nothing would move or change if time went on (until the next timed event)."""
        if self.state in (QUICK_STOP_ACTIVE, FAULT_REACTION) or self.history[0] != self.history[-1]:
            return False
        return not (self.state == OPERATION_ENABLED and self.display == CSP and self.following
                    and self.int32("target_position") != self.pos)

    def advance(self):
        now = time.monotonic()
        while self.t + STEP_S <= now:
            if self.at_rest():  # skip the quiet time, but not past a timed event
                events = [e for e in (self.fault_at, self.ready_at if self.state == NOT_READY else None) if e]
                until = min([now] + events) - STEP_S
                if until > self.t:
                    self.t += (until - self.t) // STEP_S * STEP_S
            self.t += STEP_S
            self.step()


class DriveContext:
    """The slave context pymodbus hands each request of one unit (holding and input registers)."""

    def __init__(self, drive):
        self.drive = drive

    def validate(self, fc, address, count=1):
        if fc not in (3, 4, 6, 16, 23) or address < 0 or address + count > 0x10000:
            return False  # no coils or discrete inputs
        # FC23's write range is checked by Fc23Request before this (pymodbus validates both
        # ranges with the same function code, so they cannot be told apart here).
        return self.drive.writable(address, count) if fc in (6, 16) else True

    def getValues(self, fc, address, count=1):
        self.drive.advance()
        return [self.drive.read(a) for a in range(address, address + count)]

    def setValues(self, fc, address, values):
        if fc in (6, 16, 23):
            self.drive.write(address, list(values))

    def reset(self):
        pass


class Fc23Request(ReadWriteMultipleRegistersRequest):
    """FC23 that refuses a write range touching a read-only object, like FC06 and FC16."""

    def execute(self, context):
        if (1 <= self.write_count <= 0x79 and hasattr(context, "drive")
                and not context.drive.writable(self.write_address, self.write_count)):
            return self.doException(ModbusExceptions.IllegalAddress)
        return super().execute(context)


def parse_objects(text):
    objects = {name: spec[0] for name, spec in OBJECTS.items()}
    if text:
        try:
            overrides = json.loads(text)
        except json.JSONDecodeError as e:
            raise SystemExit(f"--objects: not JSON: {e}")
        if not isinstance(overrides, dict):
            raise SystemExit("--objects: expected a JSON object of name: address")
        for name, a in overrides.items():
            if name not in OBJECTS:
                raise SystemExit(f"--objects: unknown object '{name}' (known: {', '.join(OBJECTS)})")
            if a is None:
                if OBJECTS[name][3]:
                    raise SystemExit(f"--objects: {name} cannot be left out")
                del objects[name]
            elif not isinstance(a, int) or isinstance(a, bool) or not 0 <= a <= 0x10000 - OBJECTS[name][1]:
                raise SystemExit(f"--objects: {name}: {a!r} is not a register address")
            else:
                objects[name] = a
    used = {}
    for name, a in objects.items():
        for r in range(a, a + OBJECTS[name][1]):
            if r in used:
                raise SystemExit(f"--objects: {name} and {used[r]} share register {r}")
            used[r] = name
    return objects


def int_list(text, what):
    try:
        return [int(v, 0) for v in text.split(",")]
    except ValueError:
        raise SystemExit(f"{what}: expected comma-separated integers, got '{text}'")


async def run(args, objects):
    t0 = time.monotonic()
    log = Log(args.log, t0)
    start = args.start_deg or [0.0] * len(args.units)
    slaves = {u: DriveContext(Drive(u, objects, args, t0, log, round(d * args.counts_per_deg)))
              for u, d in zip(args.units, start)}
    context = ModbusServerContext(slaves=slaves, single=False)
    server = await StartAsyncTcpServer(context=context, address=("127.0.0.1", args.port), defer_start=True,
                                       allow_reuse_address=True)
    lookup = getattr(server.decoder, "_ServerDecoder__lookup")
    if args.no_fc23:
        lookup.pop(23, None)  # unknown functions are answered with exception 1
    else:
        lookup[23] = Fc23Request
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGTERM, signal.SIGINT):
        loop.add_signal_handler(sig, stop.set)
    task = asyncio.create_task(server.serve_forever())
    await server.serving
    port = server.server.sockets[0].getsockname()[1]
    print(f"listening on 127.0.0.1:{port} units {','.join(map(str, args.units))}", flush=True)
    await stop.wait()
    await server.server_close()
    task.cancel()
    try:
        await task
    except asyncio.CancelledError:
        pass


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--port", type=int, default=0)
    p.add_argument("--units", required=True, help="comma-separated unit ids, one drive each")
    p.add_argument("--counts-per-deg", type=float, default=364.0888889)
    p.add_argument("--max-vel-dps", type=float, default=720.0)
    p.add_argument("--decel-dps2", type=float, default=3600.0, help="quick stop and fault reaction ramp")
    p.add_argument("--target-window-deg", type=float, default=0.05, help="status bit 10's position window")
    p.add_argument("--objects")
    p.add_argument("--word-order", choices=["high_first", "low_first"], default="high_first")
    p.add_argument("--start-deg", help="initial positions, one per unit")
    p.add_argument("--not-ready-s", type=float, default=0.0, help="time in not ready to switch on after start")
    p.add_argument("--fault-unit", type=int)
    p.add_argument("--fault-at", type=float)
    p.add_argument("--fault-code", type=lambda s: int(s, 0), default=0x2310)
    p.add_argument("--log")
    p.add_argument("--no-fc23", action="store_true")
    p.add_argument("--verbose", action="store_true", help="pymodbus's own log on stderr")
    args = p.parse_args()
    args.units = int_list(args.units, "--units")
    if len(set(args.units)) != len(args.units) or not all(1 <= u <= 247 for u in args.units):
        raise SystemExit("--units: distinct unit ids in 1..247")
    if args.counts_per_deg == 0 or args.max_vel_dps <= 0 or args.decel_dps2 <= 0:
        raise SystemExit("--counts-per-deg must be nonzero, --max-vel-dps and --decel-dps2 positive")
    if (args.fault_unit is None) != (args.fault_at is None):
        raise SystemExit("--fault-unit and --fault-at go together")
    if args.fault_unit is not None and args.fault_unit not in args.units:
        raise SystemExit(f"--fault-unit {args.fault_unit} is not one of --units")
    if args.start_deg is not None:
        try:
            args.start_deg = [float(v) for v in args.start_deg.split(",")]
        except ValueError:
            raise SystemExit(f"--start-deg: expected comma-separated numbers, got '{args.start_deg}'")
        if len(args.start_deg) != len(args.units):
            raise SystemExit(f"--start-deg: one value per unit ({len(args.units)})")
    objects = parse_objects(args.objects)
    logging.getLogger("pymodbus").setLevel(logging.DEBUG if args.verbose else logging.CRITICAL)
    if args.verbose:
        logging.basicConfig(stream=sys.stderr)
    try:
        asyncio.run(run(args, objects))
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
