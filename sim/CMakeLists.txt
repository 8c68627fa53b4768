# qservo::sim — the simulated servo device: dynamics, drive state machine, watchdog, fault
# injection, the in-process Device adapter, the register devices (the generic map, a line of
# CiA 402 drives) and the Modbus server (TCP, pty) with wire timing; the byte server (pty, UDP)
# in front of the byte protocols' devices.
find_package(Threads REQUIRED)
add_library(qservo_sim
  src/sim_params.cpp
  src/axis_dynamics.cpp
  src/drive.cpp
  src/fault_plan.cpp
  src/sim_device.cpp
  src/modbus_request.cpp
  src/generic_device.cpp
  src/cia402_line.cpp
  src/modbus_server.cpp
  src/pty.cpp
  src/byte_server.cpp
  src/pelco_d_head.cpp
  src/simplebgc_controller.cpp
)
add_library(qservo::sim ALIAS qservo_sim)
target_include_directories(qservo_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qservo_sim PUBLIC qservo::core PRIVATE PkgConfig::MODBUS spdlog::spdlog util Threads::Threads)
qservo_strict(qservo_sim)
# The MAVLink gimbal device (Gimbal Protocol v2), a ByteDevice for the ByteServer.
target_sources(qservo_sim PRIVATE src/mavlink_gimbal.cpp)
