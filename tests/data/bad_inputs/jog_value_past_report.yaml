# A gamepad axis whose 16-bit value would end past the 64-byte report (issue 12): refused at
# load, so the decoder never reads beyond a report.
name: pan-tilt-with-pad
kinematics: pan_tilt
axes:
  - {name: pan,  axis: [0, 0, 1], min_deg: -170, max_deg: 170, max_vel_dps: 120, max_acc_dps2: 400}
  - {name: tilt, axis: [0, 1, 0], min_deg: -90,  max_deg: 30,  max_vel_dps: 90,  max_acc_dps2: 300}
jog:
  device: 045e:028e
  gamepad:
    axes:
      - {report: 1, offset: 63, bits: 16, signed: true, axis: rz}
