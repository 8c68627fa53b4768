# A robot wrist, yaw-pitch-roll, with one CiA 402 servo drive per axis on one RS-485
# line (Modbus RTU): each drive has its own unit id and runs in cyclic synchronous position.
# Frames: world x forward, y left, z up; the tool's approach axis (boresight) is body +x.
# Axis vectors are in the previous link's frame at zero joint angles.
# Angles in degrees, velocities in degrees per second, accelerations in degrees per second².
# Optional per axis: zero_offset_deg, the device angle at the model's zero (device = model +
# offset; limits are device angles), default 0. Device angle = drive counts / counts_per_deg.
# Singular at pitch ±90° (the tool along the yaw axis): a1 and a3 then turn about one line. A
# roll-pitch-roll wrist (wrist3.yaml) is singular at its home pose instead, which camera-style
# programs such as demo.yaml start from: near it the setpoints lag the path by a few tenths of
# a degree whatever the drive (the planner's limit, not the wire's).
# The same drives behind a Modbus TCP gateway (or qservo-sim): wrist3_cia402_tcp.yaml.
name: cia402-wrist
kinematics: wrist3
axes:
  - name: a1
    axis: [0, 0, 1]             # base yaw about world z
    min_deg: -170
    max_deg: 170
    max_vel_dps: 120
    max_acc_dps2: 400
    unit_id: 1                  # the drive's Modbus unit id, 1..247, its own on the line
    counts_per_deg: 364.0888889 # encoder increments per degree of the joint: 131072 (17 bit) / 360; negative reverses
    # velocity_counts_per_dps: 364.0888889  # velocity units per deg/s; default counts_per_deg (counts/s)
  - name: a2
    axis: [0, 1, 0]             # wrist pitch
    min_deg: -100
    max_deg: 100
    max_vel_dps: 90
    max_acc_dps2: 300
    unit_id: 2
    counts_per_deg: 364.0888889
  - name: a3
    axis: [1, 0, 0]             # tool flange roll about the approach axis
    min_deg: -170
    max_deg: 170
    max_vel_dps: 120
    max_acc_dps2: 400
    unit_id: 3
    counts_per_deg: 364.0888889
# Each cycle is one FC23 per drive (21 bytes out, 15 back, 6.6 ms with the two 1.75 ms gaps),
# so three drives at 115200 8N1 carry at most 50.3 Hz; 40 Hz leaves a fifth of the line for a
# request made again and for the latency of the host and its USB adapter.
rate_hz: 40                     # control rate [Hz]; the loader refuses one above the wire limit
transport:
  kind: modbus_rtu              # the cia402 profile needs modbus_rtu or modbus_tcp
  device: /dev/ttyUSB0          # the serial port of the RS-485 adapter
  baud: 115200                  # [bit/s], a standard rate; every drive on the line set to it
  parity: N                     # N, E or O
  data_bits: 8                  # 7 or 8
  stop_bits: 1                  # 1 or 2
  rs485: false                  # true: the kernel's RS-485 mode (TIOCSRS485) for UARTs that need it
                                # (no unit_id here: each axis has its own)
registers:
  profile: cia402               # one CiA 402 drive per axis (docs/reference/device-file.md)
  mode: csp                     # cyclic synchronous position (mode 8), the only mode qservo drives
  word_order: high_first        # 32-bit objects: high_first | low_first (your drive's manual says)
  fc23: true                    # the drives answer FC23; false: each cycle is FC16 then FC03
  state_timeout_ms: 500         # each enable step's confirmation by the statusword [ms], 1..10000
  # Holding-register address (0-based) of each object. Your drive's Modbus table (its manual)
  # says where each object is; absent objects sit at their own index (0x6040 -> 24640). This
  # drive maps the dictionary one to one and mirrors the cyclic objects in a "process image"
  # block, so each cycle writes one block and reads one block: one FC23 per drive.
  objects:
    controlword: 24640          # 0x6040, uint16
    error_code: 24639           # 0x603F, uint16, read when the drive faults
    modes_of_operation: 24672   # 0x6060, int8 in one register
    modes_of_operation_display: 24673  # 0x6061, read back after writing the mode
    interpolation_period: 24770 # 0x60C2:1, the cycle period [ms] written at configure
    statusword: 8193            # process image, read block: 0x6041, uint16
    position_actual: 8194       # 0x6064, int32 counts (registers 8194..8195)
    velocity_actual: 8196       # 0x606C, int32 counts/s (8196..8197)
    target_position: 8208       # process image, write block: 0x607A, int32 counts (8208..8209)
    velocity_offset: 8210       # 0x60B1, int32 counts/s (8210..8211): feedforward, next to target_position
