# A reference figure of docs/reference/interpolation.md: the six keys of Dam, Koch & Lillholm
# (1998), mildly uneven spacing: classic Squad jumps 0.44 rad/s at keys.
# Orientations: intrinsic ZYX Euler angles [yaw, pitch, roll] in radians, R = Rz(yaw) Ry(pitch) Rx(roll).
# Times in seconds from program start.
name: dam6-mild
method: squad
keyframes:
  - {t: 0, euler_rad: {seq: ZYX, angles: [0.0, 0.0, 0.0]}}
  - {t: 0.8, euler_rad: {seq: ZYX, angles: [0.2, 0.1, 0.8]}}
  - {t: 1.8, euler_rad: {seq: ZYX, angles: [0.1, 0.9, 1.2]}}
  - {t: 3, euler_rad: {seq: ZYX, angles: [1.0, 1.3, 0.1]}}
  - {t: 4.2, euler_rad: {seq: ZYX, angles: [1.6, 0.3, -0.7]}}
  - {t: 5, euler_rad: {seq: ZYX, angles: [2.0, -0.5, -0.2]}}
