# The one number rule holds in jog: too (issue 12).
name: pan-tilt-with-spacemouse
kinematics: pan_tilt
axes:
  - {name: pan,  axis: [0, 0, 1], min_deg: -170, max_deg: 170, max_vel_dps: 120, max_acc_dps2: 400}
  - {name: tilt, axis: [0, 1, 0], min_deg: -90,  max_deg: 30,  max_vel_dps: 90,  max_acc_dps2: 300}
jog:
  deadband: 0x1
