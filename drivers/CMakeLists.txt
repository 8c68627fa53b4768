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
