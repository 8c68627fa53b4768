# The CiA 402 rows' base (bad_inputs.tsv): a good three-drive wrist on one RTU line, which each
# row breaks in one place with sed. The line numbers in the rows' messages are this file's.
kinematics: wrist3
axes:
  - {name: a1, axis: [1, 0, 0], min_deg: -270, max_deg: 270, max_vel_dps: 120, max_acc_dps2: 400,
     unit_id: 1, counts_per_deg: 364.0888889}
  - {name: a2, axis: [0, 1, 0], min_deg: -100, max_deg: 100, max_vel_dps: 90, max_acc_dps2: 300,
     unit_id: 2, counts_per_deg: 364.0888889}
  - {name: a3, axis: [1, 0, 0], min_deg: -270, max_deg: 270, max_vel_dps: 120, max_acc_dps2: 400,
     unit_id: 3, counts_per_deg: 364.0888889}
rate_hz: 45
transport:
  kind: modbus_rtu
  device: /dev/ttyUSB0
  baud: 115200
registers:
  profile: cia402
  mode: csp
  objects:
    statusword: 8193
    position_actual: 8194
    velocity_actual: 8196
    target_position: 8208
    velocity_offset: 8210
