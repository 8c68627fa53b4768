# A Pelco-D pan-tilt head on RS-485 (docs/devices/pelco_d.md): absolute pan and tilt positions each
# cycle, a position query for feedback, at the rate the line carries.
# Frames: world x forward, y left, z up; the boresight is body +x. Angles in degrees,
# velocities in degrees per second, accelerations in degrees per second².
# Serve it with the simulator: qservo-sim --device config/devices/pan_tilt_pelco_d.yaml
# --pty /tmp/ttyPELCO, and point transport.device at /tmp/ttyPELCO.
name: pelco-d-pan-tilt
kinematics: pan_tilt            # pan about world z, then tilt about the panned y
axes:                           # chain order, base first
  - name: pan
    axis: [0, 0, 1]             # world z: positive pan turns left (counter-clockwise from above)
    min_deg: -170
    max_deg: 170
    max_vel_dps: 60             # the head's positioning speed on this axis, at most pelco_d.max_speed_dps
    max_acc_dps2: 240
  - name: tilt
    axis: [0, 1, 0]             # panned y: positive tilt points the boresight down
    min_deg: -60                # 60° up
    max_deg: 30                 # 30° down
    max_vel_dps: 40
    max_acc_dps2: 160
# The wire limit at 9600 8N1: set pan + set tilt + one query + its answer = 28 bytes = 29.2 ms,
# + 4 ms turnaround = 33.2 ms, 30.1 Hz; 20 Hz leaves a third of the line free.
rate_hz: 20
transport:
  kind: pelco_d
  device: /dev/ttyUSB0          # the RS-485 adapter
  baud: 9600                    # the head's DIP switches or menu: 2400, 4800 or 9600
  address: 1                    # the head's address, 1..255
pelco_d:
  pan_positive: right           # the head's pan value grows turning right (clockwise from above)
  tilt_positive: up             # the head's tilt value grows pointing up
  zero_pan_deg: 0               # the head's pan value at joint pan 0
  zero_tilt_deg: 0              # the head's tilt value at joint tilt 0 (level)
  max_speed_dps: 100            # the head's own top positioning speed
