# The three-axis camera gimbal of gimbal3.yaml on a SimpleBGC controller (BaseCam serial API v2,
# docs/devices/simplebgc.md), over its UART or USB port at 115200 8N1.
# Frames: world x forward, y left, z up; axis vectors in the previous link's frame at zero
# joint angles; the boresight is body +x. Angles in degrees, velocities in degrees per second,
# accelerations in degrees per second². qservo's joint convention: positive pitch points the
# camera down.
# Differences from gimbal3.yaml: the yaw has travel limits (a SimpleBGC angle holds ±720°, so
# qservo refuses a continuous yaw for this kind), and the rate is 100 Hz, under the wire limit
# of 142 Hz at 115200 baud (each cycle CMD_CONTROL, its confirmation, CMD_GET_ANGLES and its
# reply: 58 bytes, 5.0 ms, plus 1 ms turnaround per request).
name: camera-gimbal-simplebgc
kinematics: gimbal3
axes:
  - name: yaw
    axis: [0, 0, 1]             # world z
    min_deg: -170               # no slip ring: a bounded pan
    max_deg: 170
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
rate_hz: 100
transport:
  kind: simplebgc
  device: /dev/ttyUSB0          # the controller's UART through a 3.3 V USB adapter, or its USB port (/dev/ttyACM0)
  baud: 115200
# Controller axis -> joint, and controller angle = sign × joint angle. BaseCam's pitch counts
# up as positive on most boards, the opposite of qservo's (down positive): check with
# `qservo probe` by tilting the camera up by hand (docs/devices/simplebgc.md), then set the signs.
simplebgc:
  roll: roll
  pitch: pitch
  yaw: yaw
  signs: {roll: 1, pitch: 1, yaw: 1}
