# A spherical robot wrist, roll-pitch-roll (forearm roll, wrist pitch, tool flange roll).
# Frames: world x forward, y left, z up; the tool's approach axis (boresight) is body +x.
# Axis vectors are in the previous link's frame at zero joint angles.
# Angles in degrees, velocities in degrees per second, accelerations in degrees per second².
# Optional per axis: zero_offset_deg, the device angle at the model's zero (device = model +
# offset; limits are device angles), default 0; continuous: true for a slip ring (no travel
# limits, angles unwrap past ±180°). Consecutive axes must be perpendicular (the loader says
# which are not). Singularities and axis conventions: core/joints/include/qservo/joints/kinematics.hpp.
# Singular at pitch 0 (tool along the forearm, the home pose): roll1 and roll2 turn about one line.
name: robot-wrist
kinematics: wrist3
axes:
  - name: roll1
    axis: [1, 0, 0]             # forearm roll about the approach axis
    min_deg: -270
    max_deg: 270
    max_vel_dps: 200
    max_acc_dps2: 800
  - name: pitch
    axis: [0, 1, 0]
    min_deg: -120
    max_deg: 120
    max_vel_dps: 200
    max_acc_dps2: 800
  - name: roll2
    axis: [1, 0, 0]             # flange roll
    continuous: true
    max_vel_dps: 300
    max_acc_dps2: 1200
rate_hz: 200                    # the wire carries at most 233 Hz for 3 axes at 1 Mbaud (FC23 plus two 1.75 ms gaps)
transport:
  kind: modbus_rtu
  device: /tmp/qservo-wrist   # the pty link qservo-sim --pty creates, or e.g. /dev/ttyUSB0
  baud: 1000000
  parity: N
  data_bits: 8
  stop_bits: 1
  unit_id: 3
registers: generic
