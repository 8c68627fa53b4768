# A bench pan-tilt head (two servo axes, cable-wrapped pan).
# Frames: world x forward, y left, z up. Each axis vector is in the previous link's frame at
# zero joint angles (the base axis in the world frame). The boresight is body +x.
# Angles in degrees, velocities in degrees per second, accelerations in degrees per second².
# Optional per axis: zero_offset_deg, the device angle at the model's zero (device = model +
# offset; limits are device angles), default 0; continuous: true for a slip ring (no travel
# limits, angles unwrap past ±180°). Consecutive axes must be perpendicular (the loader says
# which are not). Singularities and axis conventions: core/joints/include/qservo/joints/kinematics.hpp.
# Singular at the zenith (and nadir): pan is undefined there; the planner holds or rate-limits it.
name: bench-pan-tilt
kinematics: pan_tilt            # pan about world z, then tilt about the panned y
axes:                           # chain order, base first
  - name: pan
    axis: [0, 0, 1]             # world z
    min_deg: -170               # cable wrap: travel limits in device angles
    max_deg: 170
    max_vel_dps: 120
    max_acc_dps2: 400
  - name: tilt
    axis: [0, 1, 0]             # panned y: positive tilt points the boresight down
    min_deg: -90                # looking straight up
    max_deg: 30                 # 30° below the horizon
    max_vel_dps: 90
    max_acc_dps2: 300
rate_hz: 100                    # control rate [Hz]
transport:
  kind: modbus_tcp              # modbus_tcp | modbus_rtu | sim
  host: 127.0.0.1
  port: 1502
  unit_id: 1
registers: generic              # the built-in map of docs/reference/device-file.md
