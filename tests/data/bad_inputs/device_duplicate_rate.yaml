# A three-axis camera gimbal in the common yaw-roll-pitch order (yaw motor at the handle,
# then roll, then pitch nearest the camera).
# Frames: world x forward, y left, z up; axis vectors in the previous link's frame at zero
# joint angles. The boresight (optical axis) is body +x.
# Angles in degrees, velocities in degrees per second, accelerations in degrees per second².
# Optional per axis: zero_offset_deg, the device angle at the model's zero (device = model +
# offset; limits are device angles), default 0; continuous: true for a slip ring (no travel
# limits, angles unwrap past ±180°). Consecutive axes must be perpendicular (the loader says
# which are not). Singularities and axis conventions: core/joints/include/qservo/joints/kinematics.hpp.
# Gimbal lock of yaw-roll-pitch is at roll ±90°, outside the roll travel: none within reach.
name: camera-gimbal
kinematics: gimbal3
axes:
  - name: yaw
    axis: [0, 0, 1]             # world z
    continuous: true            # slip ring: turns without end
    max_vel_dps: 180
    max_acc_dps2: 720
  - name: roll
    axis: [1, 0, 0]             # yawed x (the boresight at zero pitch)
    min_deg: -45
    max_deg: 45
    max_vel_dps: 120
    max_acc_dps2: 600
  - name: pitch
    axis: [0, 1, 0]             # rolled y: positive pitch points the camera down
    min_deg: -100               # past straight up
    max_deg: 120                # past straight down
    max_vel_dps: 150
    max_acc_dps2: 600
rate_hz: 250
rate_hz: 10
transport:
  kind: modbus_tcp
  host: 127.0.0.1
  port: 1502
  unit_id: 1
registers: generic
