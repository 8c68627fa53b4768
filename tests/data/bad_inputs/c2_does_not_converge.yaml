# A turn of ~140° in 1 ms, then two 1000 s intervals: the C2 rate iteration does not converge
# (the solver says so, and the command exits 1: the work failed, the file is well formed).
keyframes:
  - {t: 0, euler_deg: {seq: ZYX, angles: [-29.5, -32.3, -81.4]}}
  - {t: 0.001, euler_deg: {seq: ZYX, angles: [9.4, -62.5, 148.4]}}
  - {t: 1000.001, euler_deg: {seq: ZYX, angles: [101.9, 13.0, -17.3]}}
  - {t: 2000.001, euler_deg: {seq: ZYX, angles: [-7.3, 73.5, 153.1]}}
