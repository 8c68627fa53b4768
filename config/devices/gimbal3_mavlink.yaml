# The three-axis camera gimbal of gimbal3.yaml as a MAVLink gimbal device (Gimbal Protocol v2:
# Gremsy, STorM32 with MAVLink firmware and others; docs/devices/mavlink_gimbal.md). qservod is the
# gimbal's manager: it sends HEARTBEAT, asks for GIMBAL_DEVICE_INFORMATION and refuses this file
# when its travel exceeds the limits the gimbal reports, then sends GIMBAL_DEVICE_SET_ATTITUDE
# every cycle and reads GIMBAL_DEVICE_ATTITUDE_STATUS back.
# Frames: world x forward, y left, z up; axis vectors in the previous link's frame at zero joint
# angles; the boresight is body +x. Angles in degrees, velocities in degrees per second,
# accelerations in degrees per second². qservo's joint convention: positive pitch points the
# camera down (MAVLink's pitch is positive up: the driver converts, you do not).
# Differences from gimbal3.yaml: the yaw has travel limits (a gimbal without the "infinite yaw"
# capability refuses a continuous one; if `qservo probe` lists it, `continuous: true` may
# replace min_deg/max_deg), and the pitch travel is the common -45° (up) .. 90° (straight down),
# MAVLink's -90..45. Check each range against the limits `qservo probe` prints and narrow it
# here if the gimbal reports less: qservo refuses a file that asks for more.
name: camera-gimbal-mavlink
kinematics: gimbal3
axes:
  - name: yaw
    axis: [0, 0, 1]             # world z; positive turns left (MAVLink yaw: positive right)
    min_deg: -170
    max_deg: 170
    max_vel_dps: 180
    max_acc_dps2: 720
  - name: roll
    axis: [1, 0, 0]             # yawed x (the boresight at zero pitch); positive rolls right
    min_deg: -45
    max_deg: 45
    max_vel_dps: 120
    max_acc_dps2: 600
  - name: pitch
    axis: [0, 1, 0]             # rolled y: positive pitch points the camera down
    min_deg: -45                # 45° up
    max_deg: 90                 # straight down
    max_vel_dps: 150
    max_acc_dps2: 600
# One SET_ATTITUDE out and one ATTITUDE_STATUS back per cycle. Over UDP any rate the gimbal
# keeps up with (most accept 50 to 100 Hz); over a serial port the loader refuses a rate above
# the wire limit (188 Hz at 115200 baud, 94 Hz at 57600).
rate_hz: 100
transport:
  kind: mavlink_gimbal
  udp: "127.0.0.1:14560"        # the gimbal's IP address and MAVLink UDP port (qservo-sim: --listen udp:127.0.0.1:14560)
  # Over a serial port (the gimbal's 3.3 V UART, e.g. its COM or TELEM port through a 3.3 V USB adapter)
  # instead of udp:
  #   device: /dev/ttyUSB0
  #   baud: 115200              # the gimbal's port setting (115200 is the common default)
# Who is who on the MAVLink network (ids 1..255; 0 is broadcast and refused).
mavlink:
  target_system: 1              # the gimbal's system id: the vehicle's (the autopilot's SYSID_THISMAV), 1 on a bench
  target_component: 154         # the gimbal's component id: MAV_COMP_ID_GIMBAL (154); a second gimbal is 171..175
  system: 1                     # qservod's system id: the same system as the gimbal
  component: 191                # qservod's component id: MAV_COMP_ID_ONBOARD_COMPUTER (191); not the gimbal's own
  yaw_frame: vehicle            # vehicle: yaw relative to the vehicle's (the rig's) heading; earth: relative to
                                #   North (only if the gimbal reports "yaw in earth frame" in qservo probe)
