# qservo::drivers — adapters from core's ports to real hardware: the Modbus device (libmodbus,
# TCP and RTU) and the timing it derives from the period and the wire; the byte wire (serial or
# UDP) of the self-framing protocols; HID jog devices (hidapi).
add_library(qservo_drivers src/link_timing.cpp src/modbus_link.cpp src/modbus_device.cpp src/cia402_device.cpp src/hid_jog.cpp
                           src/byte_link.cpp src/pelco_d_device.cpp src/simplebgc_device.cpp)
add_library(qservo::drivers ALIAS qservo_drivers)
target_include_directories(qservo_drivers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qservo_drivers PUBLIC qservo::device qservo::protocol qservo::jog
                                     PRIVATE PkgConfig::MODBUS PkgConfig::HIDAPI)
qservo_strict(qservo_drivers)
# MAVLink gimbal devices (Gimbal Protocol v2) over a ByteLink (UDP or serial).
target_sources(qservo_drivers PRIVATE src/mavlink_gimbal_device.cpp src/mavlink_gimbal_open.cpp)
# Its FK, Jacobian and IK (the setpoint as an attitude, the status back as joints).
target_link_libraries(qservo_drivers PUBLIC qservo::joints)
